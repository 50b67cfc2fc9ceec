// Batching for `trj train`: which sequences a run trains on, the order an epoch
// walks them in, and the window each optimizer step trains on. One step is one
// window (32 frames by default) of one sequence; a sequence's windows come one
// after another, so the state that crosses a boundary can be carried.
#pragma once

#include <cstdint>
#include <vector>

#include "trj/config/train_config.hpp"
#include "trj/io/dataset.hpp"
#include "trj/train/prepared_data.hpp"

namespace trj {

/// Dataset indices of the sequences `data` selects (split, categories, at most
/// max_sequences). Throws InputError naming the dataset when none is left.
std::vector<int> selectTrainingSequences(const Dataset& dataset, const DataConfig& data);

/// The order the sequences (0..count-1) are walked in during `epoch`: a permutation
/// derived from the seed and the epoch, so resuming needs no generator state for it.
std::vector<int> epochOrder(int count, int64_t seed, int epoch);

/// Optimizer steps in one pass over every sequence of `data`: a step per
/// `bpttWindows` windows of `window` frames of a sequence, and one for its remainder
/// (bpttWindows 1: the number of windows).
int64_t stepsPerEpoch(const PreparedData& data, int window, int bpttWindows = 1);

/// Where a lane of a run is in an epoch's data: the sequence (a position in the
/// epoch's order) and the window within it. Saved in checkpoints.
struct BatchCursor {
  int sequence = 0;    ///< position in epochOrder(...)
  int64_t window = 0;  ///< window index within the sequence
};

/// One step's window: frames [first, first + frames) of `sequence`.
struct Window {
  const PreparedSequence* sequence = nullptr;
  const MeshFeatures* mesh = nullptr;
  int64_t first = 0, frames = 0;
  bool startsSequence() const { return first == 0; }
  bool endsSequence() const { return first + frames >= sequence->frames(); }
};

/// The window at `cursor` (cursor.sequence < order.size()).
Window windowAt(const PreparedData& data, const std::vector<int>& order, const BatchCursor& cursor, int window);

/// Moves `cursor` past `w`: to the sequence's next window, or `stride` sequences on
/// (a lane of a batch of `stride` sequences: TrainConfig::batch_sequences).
void advance(BatchCursor& cursor, const Window& w, int stride = 1);

/// The windows the lane at `cursor` trains in its next optimizer step: at most
/// bpttWindows, to the end of its sequence; 0 once the cursor is past the order.
int windowsInStep(const PreparedData& data, const std::vector<int>& order, const BatchCursor& cursor, int window,
                  int bpttWindows);

/// Optimizer steps of an epoch walked in `order` by `lanes` lanes (lane j from
/// position j, in strides of `lanes`): the most any lane takes. lanes 1:
/// stepsPerEpoch.
int64_t stepsInEpoch(const PreparedData& data, const std::vector<int>& order, int window, int bpttWindows, int lanes);

}  // namespace trj
