// The fused kernels (nn/fused.hpp) against the plain LibTorch expressions they
// replace: the first layer's broadcast add and ReLU (the same forward bits) and the
// block-by-block MLP (values within rounding), gradients within rounding, at one and
// two threads, for contiguous and strided inputs.
#include <gtest/gtest.h>

#include <cmath>

#include <ATen/Parallel.h>

#include "trj/nn/fused.hpp"
#include "trj/nn/layers.hpp"

using namespace trj;

namespace {

struct Threads {
  int saved = at::get_num_threads();
  explicit Threads(int n) { at::set_num_threads(n); }
  ~Threads() { at::set_num_threads(saved); }
};

double relativeMax(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>() / std::max(1e-30, b.abs().max().item<double>());
}

}  // namespace

TEST(BroadcastAddRelu, ForwardBitsAndGradientsMatchThePlainExpression) {
  torch::manual_seed(3);
  for (int threads : {1, 2}) {
    Threads guard(threads);
    // Shapes: an odd row count so the per-thread blocks are uneven; widths not a
    // multiple of the vector length.
    for (auto [n, R, h] : {std::tuple<int64_t, int64_t, int64_t>{1, 1, 1}, {5, 37, 13}, {32, 301, 64}}) {
      SCOPED_TRACE(testing::Message() << threads << " threads, n=" << n << " R=" << R << " h=" << h);
      torch::Tensor a = torch::randn({R, h}).requires_grad_(), b = torch::randn({n, h}).requires_grad_();
      torch::Tensor upstream = torch::randn({n, R, h});

      torch::Tensor fused = broadcastAddRelu(a, b);
      ASSERT_EQ(fused.sizes(), (std::vector<int64_t>{n, R, h}));
      torch::Tensor plain = torch::relu(a.unsqueeze(0) + b.unsqueeze(1));
      EXPECT_TRUE(torch::equal(fused, plain));
      // Some of every larger case is clipped (else the mask would go untested).
      if (n * R * h > 100) EXPECT_GT((plain == 0).sum().item<int64_t>(), 0);

      auto gf = torch::autograd::grad({fused}, {a, b}, {upstream});
      auto gp = torch::autograd::grad({plain}, {a, b}, {upstream});
      EXPECT_LT(relativeMax(gf[0], gp[0]), 1e-6);
      EXPECT_LT(relativeMax(gf[1], gp[1]), 1e-6);
    }
  }
}

TEST(BroadcastAddRelu, StridedInputsOneSidedGradientsAndNoGrad) {
  torch::manual_seed(4);
  torch::Tensor wide = torch::randn({6, 20});
  torch::Tensor b = wide.narrow(1, 3, 8);  // rows with a stride of 20
  torch::Tensor a = torch::randn({9, 8}).requires_grad_();
  torch::Tensor out = broadcastAddRelu(a, b);
  EXPECT_TRUE(torch::equal(out, torch::relu(a.unsqueeze(0) + b.unsqueeze(1))));
  torch::Tensor ga = torch::autograd::grad({out.sum()}, {a})[0];
  torch::Tensor expected = ((a.unsqueeze(0) + b.unsqueeze(1)) > 0).to(torch::kFloat).sum(0);
  EXPECT_LT(relativeMax(ga, expected), 1e-6);

  torch::NoGradGuard noGrad;
  torch::Tensor inference = broadcastAddRelu(a, b);
  EXPECT_FALSE(inference.requires_grad());
  EXPECT_TRUE(torch::equal(inference, out.detach()));
}

TEST(BroadcastAddRelu, OtherDtypesUseThePlainExpression) {
  torch::Tensor a = torch::randn({4, 3}, torch::kDouble), b = torch::randn({2, 3}, torch::kDouble);
  EXPECT_TRUE(torch::equal(broadcastAddRelu(a, b), torch::relu(a.unsqueeze(0) + b.unsqueeze(1))));
}

TEST(BroadcastAddRelu, MlpFromActivatedEqualsFromFirst) {
  torch::manual_seed(5);
  Mlp mlp(std::vector<int64_t>{7, 16, 16, 9});
  torch::Tensor a = torch::randn({11, 16}), b = torch::randn({3, 16});
  torch::Tensor viaFused = mlp->forwardFromActivated(broadcastAddRelu(a, b));
  torch::Tensor viaPlain = mlp->forwardFromFirst(a.unsqueeze(0) + b.unsqueeze(1));
  EXPECT_TRUE(torch::equal(viaFused, viaPlain));
}

namespace {

// The layer-by-layer expression broadcastMlp replaces.
torch::Tensor plainMlp(const torch::Tensor& a, const torch::Tensor& b, const std::vector<torch::Tensor>& layers,
                       bool reluAtEnd) {
  torch::Tensor x = torch::relu(a.unsqueeze(0) + b.unsqueeze(1));
  for (size_t i = 0; i < layers.size(); i += 2) {
    x = torch::matmul(x, layers[i].t()) + layers[i + 1];
    if (i + 2 < layers.size() || reluAtEnd) x = torch::relu(x);
  }
  return x;
}

std::vector<torch::Tensor> randomLayers(const std::vector<int64_t>& widths) {
  std::vector<torch::Tensor> layers;
  for (size_t i = 0; i + 1 < widths.size(); ++i) {
    layers.push_back((torch::randn({widths[i + 1], widths[i]}) / std::sqrt(double(widths[i]))).requires_grad_());
    layers.push_back((0.1 * torch::randn({widths[i + 1]})).requires_grad_());
  }
  return layers;
}

}  // namespace

TEST(BroadcastMlp, ValuesAndEveryGradientMatchTheLayerByLayerExpression) {
  torch::manual_seed(6);
  for (int threads : {1, 2}) {
    Threads guard(threads);
    // Row counts below, at and across the block size (uneven last blocks and thread
    // shares), one to four layers, with and without a ReLU at the end.
    struct Case {
      int64_t n, R;
      std::vector<int64_t> widths;  // {h, out_1, ...}
      bool reluAtEnd;
    };
    for (const Case& c : {Case{1, 1, {3, 2}, false}, Case{3, 37, {13, 7, 9}, false},
                          Case{4, kMlpBlockRows + 1, {64, 32, 16, 9}, false},
                          Case{2, 2 * kMlpBlockRows + 77, {24, 40, 8, 12, 3}, true}}) {
      SCOPED_TRACE(testing::Message() << threads << " threads, n=" << c.n << " R=" << c.R << " layers="
                                      << c.widths.size() - 1 << " reluAtEnd=" << c.reluAtEnd);
      const int64_t h = c.widths[0];
      torch::Tensor a = torch::randn({c.R, h}).requires_grad_(), b = torch::randn({c.n, h}).requires_grad_();
      std::vector<torch::Tensor> layers = randomLayers(c.widths);
      torch::Tensor fused = broadcastMlp(a, b, layers, c.reluAtEnd);
      torch::Tensor plain = plainMlp(a, b, layers, c.reluAtEnd);
      ASSERT_EQ(fused.sizes(), plain.sizes());
      EXPECT_LT(relativeMax(fused, plain), 1e-6);
      torch::Tensor upstream = torch::randn(plain.sizes());
      std::vector<torch::Tensor> inputs{a, b};
      inputs.insert(inputs.end(), layers.begin(), layers.end());
      auto gf = torch::autograd::grad({fused}, inputs, {upstream});
      auto gp = torch::autograd::grad({plain}, inputs, {upstream});
      for (size_t i = 0; i < inputs.size(); ++i) {
        SCOPED_TRACE(testing::Message() << "gradient " << i);
        ASSERT_TRUE(gf[i].defined());
        EXPECT_GT(gp[i].abs().max().item<double>(), 0.0);  // every gradient is exercised
        EXPECT_LT(relativeMax(gf[i], gp[i]), 1e-5);
      }
    }
  }
}

TEST(BroadcastMlp, FrozenLayersAndInputsWithoutGradientsAndNoGrad) {
  torch::manual_seed(7);
  torch::Tensor a = torch::randn({300, 16}), b = torch::randn({5, 16}).requires_grad_();
  std::vector<torch::Tensor> layers = randomLayers({16, 8, 4});
  layers[0] = layers[0].detach();  // a frozen first weight: no gradient asked for it
  torch::Tensor fused = broadcastMlp(a, b, layers, false);
  torch::Tensor plain = plainMlp(a, b, layers, false);
  auto gf = torch::autograd::grad({fused.sum()}, {b, layers[1], layers[3]});
  auto gp = torch::autograd::grad({plain.sum()}, {b, layers[1], layers[3]});
  for (size_t i = 0; i < gf.size(); ++i) EXPECT_LT(relativeMax(gf[i], gp[i]), 1e-5);

  // With no graph the values are the same bits as with one.
  torch::NoGradGuard noGrad;
  torch::Tensor inference = broadcastMlp(a, b, layers, false);
  EXPECT_FALSE(inference.requires_grad());
  EXPECT_TRUE(torch::equal(inference, fused.detach()));
}

TEST(BroadcastMlp, AGivenThreadCountGivesTheSameBitsEveryTime) {
  torch::manual_seed(8);
  Threads guard(2);
  torch::Tensor a = torch::randn({1500, 32}).requires_grad_(), b = torch::randn({6, 32}).requires_grad_();
  std::vector<torch::Tensor> layers = randomLayers({32, 24, 9});
  std::vector<torch::Tensor> inputs{a, b, layers[0], layers[2]};
  auto once = [&] {
    torch::Tensor y = broadcastMlp(a, b, layers, false);
    return torch::autograd::grad({(y * y).sum()}, inputs);
  };
  auto first = once(), second = once();
  for (size_t i = 0; i < first.size(); ++i) EXPECT_TRUE(torch::equal(first[i], second[i]));
}

TEST(BroadcastMlp, MlpFromBroadcastEqualsFromFirst) {
  torch::manual_seed(9);
  for (bool reluAtEnd : {false, true}) {
    Mlp mlp(std::vector<int64_t>{7, 16, 12, 9}, 1.0, reluAtEnd);
    torch::Tensor a = torch::randn({600, 16}), b = torch::randn({3, 16});
    torch::Tensor viaFused = mlp->forwardFromBroadcast(a, b);
    torch::Tensor viaPlain = mlp->forwardFromFirst(a.unsqueeze(0) + b.unsqueeze(1));
    EXPECT_LT(relativeMax(viaFused, viaPlain), 1e-6);
  }
  Mlp single(std::vector<int64_t>{5, 4});  // one layer: only the broadcast add and ReLU
  torch::Tensor a = torch::randn({6, 4}), b = torch::randn({2, 4});
  EXPECT_TRUE(torch::equal(single->forwardFromBroadcast(a, b), broadcastAddRelu(a, b)));
}
