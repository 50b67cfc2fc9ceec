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

}  // namespace

torch::Tensor broadcastAddRelu(const torch::Tensor& perRow, const torch::Tensor& perFrame) {
  TRJ_ASSERT(perRow.dim() == 2 && perFrame.dim() == 2 && perRow.size(1) == perFrame.size(1),
             "broadcastAddRelu: expects (R, h) and (n, h)");
  if (perRow.scalar_type() != torch::kFloat || perFrame.scalar_type() != torch::kFloat || !perRow.device().is_cpu() ||
      !perFrame.device().is_cpu())
    return torch::relu(perRow.unsqueeze(0) + perFrame.unsqueeze(1));
  return BroadcastAddReluFunction::apply(perRow, perFrame);
}

}  // namespace trj
