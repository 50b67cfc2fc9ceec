// Fused kernels for the split first layer (docs/method.md section 8,
// docs/performance.md): one pass over the (frames, faces, width) activations where
// LibTorch's operators would make several.
#pragma once

#include <torch/torch.h>

#include <cstdint>

namespace trj {

/// relu(perRow[None] + perFrame[:, None]): perRow (R, h) float (faces or vertices,
/// the first layer's per-row part with its bias), perFrame (n, h) float (the
/// per-frame part) -> (n, R, h), contiguous. The same values as the plain
/// expression (one float addition and a max each). Differentiable in both inputs:
/// the backward reads the incoming gradient and the saved output once and writes
/// the two sums (over frames for perRow, over rows for perFrame) in the same pass,
/// instead of a ReLU backward that writes an (n, R, h) gradient and two reductions
/// over it, in less memory. The networks' split first layers now go through
/// broadcastMlp (below), which includes this step; this one serves MLPs of one layer.
/// The sums run in another order than LibTorch's reductions (rounding-level
/// differences; a given thread count always gives the same bits). Other dtypes fall
/// back to the plain expression.
torch::Tensor broadcastAddRelu(const torch::Tensor& perRow, const torch::Tensor& perFrame);

/// Rows per block of broadcastMlp: a block's activations at the release's widths
/// (512, 256, 128 floats a row) take 1.8 MB, so a block goes through every layer in
/// its core's cache (docs/performance.md: blocks of 256 to 2,048 rows ran alike).
constexpr int64_t kMlpBlockRows = 512;

/// An MLP's layers after its first, applied to relu(perRow[None] + perFrame[:, None]):
/// the same values as Mlp::forwardFromActivated(broadcastAddRelu(perRow, perFrame))
/// within rounding, faster and in less memory. perRow (R, h) float, perFrame (n, h)
/// float; layers = {W_1, b_1, ..., W_L, b_L}, W_i (out_i, in_i) with in_1 = h;
/// ReLU between the layers and, with reluAtEnd, after the last -> (n, R, out_L).
///
/// The n * R rows are cut into blocks of kMlpBlockRows rows of one frame, and each
/// thread takes whole blocks through every layer with single-threaded products,
/// instead of each layer going over all rows with both threads in one product: the
/// activations stay in the core's cache from one layer to the next and the threads
/// never wait for each other (on the 13,776-face mesh at release widths, 2 threads:
/// 200 GFLOP/s against 160-169 layer by layer, docs/performance.md). Differentiable
/// in every input: the graph keeps the hidden layers' outputs (not the first
/// layer's, which the backward pass recomputes from perRow and perFrame: an addition
/// per value, no product), and the backward pass goes block by block too, each
/// thread over its own share of the rows for all frames, with its own sums of the
/// weight gradients, added in thread order (a given thread count gives the same
/// bits). Other dtypes or devices fall back to the layer-by-layer expression.
torch::Tensor broadcastMlp(const torch::Tensor& perRow, const torch::Tensor& perFrame, torch::TensorList layers,
                           bool reluAtEnd);

}  // namespace trj
