// Fused kernels for the split first layer (docs/method.md section 8,
// docs/performance.md): one pass over the (frames, faces, width) activations where
// LibTorch's operators would make several.
#pragma once

#include <torch/torch.h>

namespace trj {

/// relu(perRow[None] + perFrame[:, None]): perRow (R, h) float (faces or vertices,
/// the first layer's per-row part with its bias), perFrame (n, h) float (the
/// per-frame part) -> (n, R, h), contiguous. The same values as the plain
/// expression (one float addition and a max each). Differentiable in both inputs:
/// the backward reads the incoming gradient and the saved output once and writes
/// the two sums (over frames for perRow, over rows for perFrame) in the same pass,
/// instead of a ReLU backward that writes an (n, R, h) gradient and two reductions
/// over it: about as fast (the passes are not what limits a step here), and the
/// training step's peak memory on 13,776 faces drops by 0.87 GB (docs/performance.md).
/// The sums run in another order than LibTorch's reductions (rounding-level
/// differences; a given thread count always gives the same bits). Other dtypes fall
/// back to the plain expression.
torch::Tensor broadcastAddRelu(const torch::Tensor& perRow, const torch::Tensor& perFrame);

}  // namespace trj
