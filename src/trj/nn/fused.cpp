#include "trj/nn/fused.hpp"

#include <ATen/Parallel.h>

#include <algorithm>

#include "trj/core/error.hpp"

namespace trj {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// out[i, :] = max(a[i % R, :] + b[i / R, :], 0) for rows i in [begin, end).
__attribute__((target_clones("avx2", "default"))) void addReluRows(const float* __restrict a,
                                                                    const float* __restrict b,
                                                                    float* __restrict out, int64_t begin,
                                                                    int64_t end, int64_t R, int64_t h) {
  for (int64_t i = begin; i < end; ++i) {
    const float* __restrict ar = a + (i % R) * h;
    const float* __restrict bt = b + (i / R) * h;
    float* __restrict o = out + i * h;
    for (int64_t j = 0; j < h; ++j) o[j] = std::max(ar[j] + bt[j], 0.0f);
  }
}

// out[t, r, :] = max(a[r, :] + b[t, :], 0) for t < n, r < R.
void forwardKernel(const float* a, const float* b, float* out, int64_t n, int64_t R, int64_t h) {
  at::parallel_for(0, n * R, 256, [&](int64_t begin, int64_t end) { addReluRows(a, b, out, begin, end, R, h); });
}

// One block's rows [r0, r1): their da rows, and their share of db (n, h). Both
// loads come before the select so that it vectorises: as a branch on the sign it
// mispredicted half the time and the pass ran 14 times slower than LibTorch's
// ReLU backward and reductions (measured on (32, 13,776, 512)). AVX2 where the CPU
// has it (no FMA: the same bits either way).
__attribute__((target_clones("avx2", "default"))) void accumulateRows(const float* __restrict grad,
                                                                       const float* __restrict out,
                                                                       float* __restrict da, float* __restrict db,
                                                                       int64_t r0, int64_t r1, int64_t n, int64_t R,
                                                                       int64_t h) {
  for (int64_t r = r0; r < r1; ++r) {
    float* __restrict dar = da + r * h;
    for (int64_t t = 0; t < n; ++t) {
      const float* __restrict g = grad + (t * R + r) * h;
      const float* __restrict o = out + (t * R + r) * h;
      float* __restrict dbt = db + t * h;
      for (int64_t j = 0; j < h; ++j) {
        const float gj = g[j], oj = o[j];
        const float v = oj > 0.0f ? gj : 0.0f;
        dar[j] += v;
        dbt[j] += v;
      }
    }
  }
}

// With g = grad where out > 0, else 0: da[r] = sum_t g[t, r], db[t] = sum_r g[t, r].
// The rows are cut into one block per thread (fixed by the thread count, not by the
// scheduling); each block sums its rows' share of db into its own partial, and the
// partials are added in block order, so a given thread count always gives the same
// bits.
void backwardKernel(const float* grad, const float* out, float* da, float* partials, int64_t blocks, int64_t n,
                    int64_t R, int64_t h) {
  at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
    for (int64_t blk = b0; blk < b1; ++blk)
      accumulateRows(grad, out, da, partials + blk * n * h, R * blk / blocks, R * (blk + 1) / blocks, n, R, h);
  });
}

struct BroadcastAddReluFunction : public torch::autograd::Function<BroadcastAddReluFunction> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& perRow, const torch::Tensor& perFrame) {
    const torch::Tensor a = perRow.contiguous(), b = perFrame.contiguous();
    const int64_t R = a.size(0), h = a.size(1), n = b.size(0);
    torch::Tensor out = torch::empty({n, R, h}, a.options());
    forwardKernel(a.data_ptr<float>(), b.data_ptr<float>(), out.data_ptr<float>(), n, R, h);
    ctx->save_for_backward({out});
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const torch::Tensor out = ctx->get_saved_variables()[0];
    const torch::Tensor grad = grads[0].contiguous();
    const int64_t n = out.size(0), R = out.size(1), h = out.size(2);
    const int64_t blocks = std::max<int64_t>(1, std::min<int64_t>(at::get_num_threads(), R));
    torch::Tensor da = torch::zeros({R, h}, out.options());
    torch::Tensor partials = torch::zeros({blocks, n, h}, out.options());
    backwardKernel(grad.data_ptr<float>(), out.data_ptr<float>(), da.data_ptr<float>(), partials.data_ptr<float>(),
                   blocks, n, R, h);
    torch::Tensor db = blocks == 1 ? partials[0] : partials.sum(0);
    return {ctx->needs_input_grad(0) ? da : torch::Tensor(), ctx->needs_input_grad(1) ? db : torch::Tensor()};
  }
};

// g[i] = 0 where a[i] <= 0 (ReLU's backward by its output), in place over count
// values. Both loads before the select, so that it vectorises (see accumulateRows).
__attribute__((target_clones("avx2", "default"))) void maskByPositive(float* __restrict g,
                                                                       const float* __restrict a, int64_t count) {
  for (int64_t i = 0; i < count; ++i) {
    const float gi = g[i], ai = a[i];
    g[i] = ai > 0.0f ? gi : 0.0f;
  }
}

// A block: rows [r0, r0 + m) of frame t, i.e. rows t * R + r0 ... of the (n * R, .)
// activations.
struct Block {
  int64_t t, r0, m;
};

// The layers of broadcastMlp, {W_1, b_1, ...} split, and the shapes of its inputs.
struct MlpShape {
  int64_t n, R, h;
  std::vector<torch::Tensor> W, b;  // W[j] (out_j, in_j), b[j] (out_j)
  bool reluAtEnd;
  MlpShape(const torch::Tensor& perRow, const torch::Tensor& perFrame, torch::TensorList layers, bool relu)
      : n(perFrame.size(0)), R(perRow.size(0)), h(perRow.size(1)), reluAtEnd(relu) {
    for (size_t i = 0; i < layers.size(); i += 2) W.push_back(layers[i]), b.push_back(layers[i + 1]);
  }
  size_t count() const { return W.size(); }
  int64_t width(size_t j) const { return W[j].size(0); }  // layer j's output width
  int64_t widest() const {
    int64_t w = h;
    for (size_t j = 0; j < count(); ++j) w = std::max(w, width(j));
    return w;
  }
  bool reluAfter(size_t j) const { return j + 1 < count() || reluAtEnd; }
};

// Rows [t * R + r0, + m) of an (n, R, w) tensor, as an (m, w) matrix.
torch::Tensor blockRows(const torch::Tensor& x, const MlpShape& s, const Block& blk) {
  return x.view({s.n * s.R, x.size(2)}).narrow(0, blk.t * s.R + blk.r0, blk.m);
}

// A contiguous (m, w) matrix at the start of a flat scratch buffer (>= m * w floats).
torch::Tensor scratch(torch::Tensor& flat, int64_t m, int64_t w) { return flat.narrow(0, 0, m * w).view({m, w}); }

// The block's first-layer activation relu(perRow[r0 + i] + perFrame[t]) into the
// flat buffer buf (>= m h floats).
torch::Tensor firstActivation(const float* a, const float* b, torch::Tensor& buf, const MlpShape& s,
                              const Block& blk) {
  torch::Tensor x = scratch(buf, blk.m, s.h);
  addReluRows(a + blk.r0 * s.h, b + blk.t * s.h, x.data_ptr<float>(), 0, blk.m, blk.m, s.h);
  return x;
}

struct BroadcastMlpFunction : public torch::autograd::Function<BroadcastMlpFunction> {
  // keep: the graph is kept (the hidden layers' outputs are saved for backward).
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& perRowIn, const torch::Tensor& perFrameIn,
                               torch::TensorList layers, bool reluAtEnd, bool keep) {
    const torch::Tensor perRow = perRowIn.contiguous(), perFrame = perFrameIn.contiguous();
    const MlpShape s(perRow, perFrame, layers, reluAtEnd);
    const size_t L = s.count();
    torch::Tensor out = torch::empty({s.n, s.R, s.width(L - 1)}, perRow.options());
    std::vector<torch::Tensor> hidden;  // layer j's output (n, R, out_j) for j < L - 1, when kept
    if (keep)
      for (size_t j = 0; j + 1 < L; ++j) hidden.push_back(torch::empty({s.n, s.R, s.width(j)}, perRow.options()));
    const int64_t perFrameBlocks = (s.R + kMlpBlockRows - 1) / kMlpBlockRows;
    const float *a = perRow.data_ptr<float>(), *b = perFrame.data_ptr<float>();
    at::parallel_for(0, s.n * perFrameBlocks, 1, [&](int64_t k0, int64_t k1) {
      // Grad mode is per thread and OpenMP's workers start with it on: off here, as
      // on the thread that runs a custom function's forward (and backward).
      torch::NoGradGuard noGrad;
      // This thread's buffers: the first layer's activation, and two for the hidden
      // layers when they are not kept.
      torch::Tensor first = torch::empty({kMlpBlockRows * s.h}, perRow.options());
      torch::Tensor ping[2];
      if (!keep)
        for (auto& p : ping) p = torch::empty({kMlpBlockRows * s.widest()}, perRow.options());
      for (int64_t k = k0; k < k1; ++k) {
        const int64_t r0 = (k % perFrameBlocks) * kMlpBlockRows;
        const Block blk{k / perFrameBlocks, r0, std::min(kMlpBlockRows, s.R - r0)};
        torch::Tensor x = firstActivation(a, b, first, s, blk);
        for (size_t j = 0; j < L; ++j) {
          torch::Tensor y = j + 1 == L ? blockRows(out, s, blk)
                            : keep     ? blockRows(hidden[j], s, blk)
                                       : scratch(ping[j % 2], blk.m, s.width(j));
          at::addmm_out(y, s.b[j], x, s.W[j].t());
          if (s.reluAfter(j)) y.relu_();
          x = y;
        }
      }
    });
    if (keep) {
      std::vector<torch::Tensor> saved{perRow, perFrame};
      for (const auto& x : hidden) saved.push_back(x);
      if (reluAtEnd) saved.push_back(out);
      for (size_t j = 0; j < L; ++j) saved.push_back(s.W[j]), saved.push_back(s.b[j]);
      ctx->save_for_backward(saved);
      ctx->saved_data["reluAtEnd"] = reluAtEnd;
      ctx->saved_data["layers"] = int64_t(L);
    }
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const variable_list saved = ctx->get_saved_variables();
    const bool reluAtEnd = ctx->saved_data["reluAtEnd"].toBool();
    const torch::Tensor &perRow = saved[0], &perFrame = saved[1];
    const size_t L = size_t(ctx->saved_data["layers"].toInt());  // saved: 2 inputs, L - 1 hidden, [out], 2 L parameters
    std::vector<torch::Tensor> act(L);  // act[j]: layer j's input for j >= 1, (n, R, in_j)
    for (size_t j = 1; j < L; ++j) act[j] = saved[2 + j - 1];
    const torch::Tensor out = reluAtEnd ? saved[2 + L - 1] : torch::Tensor();
    std::vector<torch::Tensor> layers(saved.end() - 2 * L, saved.end());
    const MlpShape s(perRow, perFrame, layers, reluAtEnd);
    const torch::Tensor grad = grads[0].contiguous();
    const int64_t outW = s.width(L - 1);
    // Which gradients are asked for: 0 perRow, 1 perFrame, 2 + 2 j W_j, 3 + 2 j b_j.
    std::vector<bool> needs(2 + 2 * L);
    for (size_t i = 0; i < needs.size(); ++i) needs[i] = ctx->needs_input_grad(i);

    // Each part k of the rows [R k / P, R (k + 1) / P), all frames, with its own sums.
    const int64_t P = std::max<int64_t>(1, std::min<int64_t>(at::get_num_threads(), s.R));
    std::vector<std::vector<torch::Tensor>> dW(P), db(P);
    std::vector<torch::Tensor> dFrame(P);
    const torch::Tensor dRow = torch::zeros({s.R, s.h}, perRow.options());
    for (int64_t k = 0; k < P; ++k) {
      for (size_t j = 0; j < L; ++j) dW[k].push_back(torch::zeros_like(s.W[j])), db[k].push_back(torch::zeros_like(s.b[j]));
      dFrame[k] = torch::zeros({s.n, s.h}, perRow.options());
    }
    const float *a = perRow.data_ptr<float>(), *b = perFrame.data_ptr<float>();
    at::parallel_for(0, P, 1, [&](int64_t p0, int64_t p1) {
      torch::NoGradGuard noGrad;  // as in forward
      torch::Tensor first = torch::empty({kMlpBlockRows * s.h}, perRow.options());
      torch::Tensor ping[2];
      for (auto& p : ping) p = torch::empty({kMlpBlockRows * s.widest()}, perRow.options());
      for (int64_t k = p0; k < p1; ++k) {
        const int64_t lo = s.R * k / P, hi = s.R * (k + 1) / P;
        for (int64_t t = 0; t < s.n; ++t)
          for (int64_t r0 = lo; r0 < hi; r0 += kMlpBlockRows) {
            const Block blk{t, r0, std::min(kMlpBlockRows, hi - r0)};
            const torch::Tensor x0 = firstActivation(a, b, first, s, blk);
            torch::Tensor g = blockRows(grad, s, blk);  // (m, out_L)
            int cur = 1;  // the scratch buffer g is not in
            if (reluAtEnd) {
              g = scratch(ping[0], blk.m, outW).copy_(g), cur = 0;
              maskByPositive(g.data_ptr<float>(), blockRows(out, s, blk).data_ptr<float>(), g.numel());
            }
            for (size_t jj = L; jj-- > 0;) {
              const torch::Tensor x = jj == 0 ? x0 : blockRows(act[jj], s, blk);  // (m, in_j)
              if (needs[2 + 2 * jj]) dW[k][jj].addmm_(g.t(), x);
              if (needs[3 + 2 * jj]) db[k][jj].add_(g.sum(0));
              if (jj == 0 && !needs[0] && !needs[1]) break;
              torch::Tensor gin = scratch(ping[1 - cur], blk.m, x.size(1));
              at::mm_out(gin, g, s.W[jj]);
              maskByPositive(gin.data_ptr<float>(), x.data_ptr<float>(), gin.numel());
              g = gin, cur = 1 - cur;
            }
            if (needs[0]) dRow.narrow(0, r0, blk.m).add_(g);
            if (needs[1]) dFrame[k][t].add_(g.sum(0));
          }
      }
    });
    variable_list result(2 + 2 * L + 2);  // the bools' entries stay undefined
    for (int64_t k = 1; k < P; ++k) {
      dFrame[0].add_(dFrame[k]);
      for (size_t j = 0; j < L; ++j) dW[0][j].add_(dW[k][j]), db[0][j].add_(db[k][j]);
    }
    if (needs[0]) result[0] = dRow;
    if (needs[1]) result[1] = dFrame[0];
    for (size_t j = 0; j < L; ++j) {
      if (needs[2 + 2 * j]) result[2 + 2 * j] = dW[0][j];
      if (needs[3 + 2 * j]) result[3 + 2 * j] = db[0][j];
    }
    return result;
  }
};

}  // namespace

torch::Tensor broadcastAddRelu(const torch::Tensor& perRow, const torch::Tensor& perFrame) {
  TRJ_ASSERT(perRow.dim() == 2 && perFrame.dim() == 2 && perRow.size(1) == perFrame.size(1),
             "broadcastAddRelu: expects (R, h) and (n, h)");
  if (perRow.scalar_type() != torch::kFloat || perFrame.scalar_type() != torch::kFloat || !perRow.device().is_cpu() ||
      !perFrame.device().is_cpu())
    return torch::relu(perRow.unsqueeze(0) + perFrame.unsqueeze(1));
  return BroadcastAddReluFunction::apply(perRow, perFrame);
}

torch::Tensor broadcastMlp(const torch::Tensor& perRow, const torch::Tensor& perFrame, torch::TensorList layers,
                           bool reluAtEnd) {
  TRJ_ASSERT(perRow.dim() == 2 && perFrame.dim() == 2 && perRow.size(1) == perFrame.size(1),
             "broadcastMlp: expects (R, h) and (n, h)");
  TRJ_ASSERT(!layers.empty() && layers.size() % 2 == 0, "broadcastMlp: expects weight and bias pairs");
  bool plain = perRow.scalar_type() != torch::kFloat || perFrame.scalar_type() != torch::kFloat ||
               !perRow.device().is_cpu() || !perFrame.device().is_cpu() || perRow.size(0) == 0 ||
               perFrame.size(0) == 0;
  bool needsGrad = perRow.requires_grad() || perFrame.requires_grad();
  for (const auto& x : layers) {
    plain = plain || x.scalar_type() != torch::kFloat || !x.device().is_cpu();
    needsGrad = needsGrad || x.requires_grad();
  }
  if (plain) {
    torch::Tensor x = torch::relu(perRow.unsqueeze(0) + perFrame.unsqueeze(1));
    for (size_t i = 0; i < layers.size(); i += 2) {
      x = torch::matmul(x, layers[i].t()) + layers[i + 1];
      if (i + 2 < layers.size() || reluAtEnd) x = torch::relu(x);
    }
    return x;
  }
  return BroadcastMlpFunction::apply(perRow, perFrame, layers, reluAtEnd, torch::GradMode::is_enabled() && needsGrad);
}

}  // namespace trj
