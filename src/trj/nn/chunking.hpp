// Inference-time chunking shared by the networks: with no graph kept, an attention
// encoder over every face, or a per-frame MLP over a whole window, runs on
// slices so that peak memory stays a fraction of the full activations (while a
// graph is kept, the whole tensor goes through at once). Values are identical.
#pragma once

#include <torch/torch.h>

#include <algorithm>
#include <vector>

namespace trj::chunking {

/// Rows (frames x faces) per chunk of a per-frame MLP at inference where its input
/// is a whole (frames, faces, width) tensor (f_R with residual_frame_input "posing");
/// the split first layers go through nn/fused.hpp's broadcastMlp instead, which
/// needs no chunks. 8,192 rows of 512 floats take 16 MB: the broadcast-add, ReLU and
/// bias passes over a chunk stay in cache for the next layer's product.
constexpr int64_t kInferenceRows = 8192;
/// Faces per chunk of the attention encoders at inference: their keys and values
/// are (faces, frames, heads x head_dim), 113 MB each on a 13,776-face mesh.
constexpr int64_t kInferenceFaceChunk = 2048;

/// Frames per chunk when each frame has `elements` rows (faces or vertices).
inline int64_t framesPerChunk(int64_t elements) {
  return std::max<int64_t>(1, kInferenceRows / std::max<int64_t>(1, elements));
}

/// f(x) on the whole of `x` while a graph is kept, else on slices of `chunk` along
/// dimension `dim`, concatenated: the same values with a fraction of the memory.
template <typename Fn>
torch::Tensor chunked(const torch::Tensor& x, int64_t dim, int64_t chunk, const Fn& f) {
  if (torch::GradMode::is_enabled() || x.size(dim) <= chunk) return f(x);
  std::vector<torch::Tensor> parts;
  for (int64_t s = 0; s < x.size(dim); s += chunk) parts.push_back(f(x.narrow(dim, s, std::min(chunk, x.size(dim) - s))));
  return torch::cat(parts, dim);
}

}  // namespace trj::chunking
