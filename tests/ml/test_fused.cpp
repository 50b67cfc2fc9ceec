// The fused first-layer kernel (nn/fused.hpp) against the plain LibTorch
// expression it replaces: the same forward bits, gradients within rounding, at one
// and two threads, for contiguous and strided inputs.
#include <gtest/gtest.h>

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
