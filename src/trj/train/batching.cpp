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
    n += ((s.frames() + window - 1) / window + bpttWindows - 1) / bpttWindows;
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

void advance(BatchCursor& cursor, const Window& w, int stride) {
  if (w.endsSequence()) {
    cursor.sequence += stride;
    cursor.window = 0;
  } else {
    ++cursor.window;
  }
}

namespace {

int64_t windowsOf(const PreparedSequence& s, int window) { return (s.frames() + window - 1) / window; }

}  // namespace

int windowsInStep(const PreparedData& data, const std::vector<int>& order, const BatchCursor& cursor, int window,
                  int bpttWindows) {
  if (cursor.sequence >= int(order.size())) return 0;
  const PreparedSequence& s = data.sequences[size_t(order[size_t(cursor.sequence)])];
  return int(std::min<int64_t>(bpttWindows, windowsOf(s, window) - cursor.window));
}

int64_t stepsInEpoch(const PreparedData& data, const std::vector<int>& order, int window, int bpttWindows, int lanes) {
  int64_t most = 0;
  for (int lane = 0; lane < lanes; ++lane) {
    int64_t n = 0;
    for (size_t i = size_t(lane); i < order.size(); i += size_t(lanes))
      n += (windowsOf(data.sequences[size_t(order[i])], window) + bpttWindows - 1) / bpttWindows;
    most = std::max(most, n);
  }
  return most;
}

}  // namespace trj
