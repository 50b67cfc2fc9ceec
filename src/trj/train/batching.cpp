#include "trj/train/batching.hpp"

#include <algorithm>
#include <numeric>
#include <random>

#include "trj/core/error.hpp"

namespace trj {

std::vector<int> selectTrainingSequences(const Dataset& dataset, const DataConfig& data) {
  std::vector<int> indices;
  for (int i : dataset.select(data.split)) {
    const auto& cats = data.categories;
    if (cats.empty() || std::find(cats.begin(), cats.end(), dataset.sequences[size_t(i)].category) != cats.end())
      indices.push_back(i);
  }
  if (data.max_sequences > 0 && int(indices.size()) > data.max_sequences) indices.resize(size_t(data.max_sequences));
  if (indices.empty())
    throw InputError(data.dataset, "no sequences in split '" + data.split + "' with the requested categories");
  return indices;
}

std::vector<int> epochOrder(int count, int64_t seed, int epoch) {
  std::vector<int> order(static_cast<size_t>(count));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(uint64_t(seed) * 1000003ull + uint64_t(epoch));
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

int64_t stepsPerEpoch(const PreparedData& data, int window, int bpttWindows) {
  int64_t n = 0;
  for (const auto& s : data.sequences) {
    const int64_t windows = (s.frames() + window - 1) / window;
    n += (windows + bpttWindows - 1) / bpttWindows;
  }
  return n;
}

Window windowAt(const PreparedData& data, const std::vector<int>& order, const BatchCursor& cursor, int window) {
  Window w;
  w.sequence = &data.sequences[size_t(order[size_t(cursor.sequence)])];
  w.mesh = &data.meshes[size_t(w.sequence->mesh)];
  w.first = cursor.window * window;
  w.frames = std::min<int64_t>(window, w.sequence->frames() - w.first);
  return w;
}

void advance(BatchCursor& cursor, const Window& w) {
  if (w.endsSequence()) {
    ++cursor.sequence;
    cursor.window = 0;
  } else {
    ++cursor.window;
  }
}

}  // namespace trj
