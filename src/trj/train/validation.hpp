// Validation during training (train.validation): the mean vertex loss of the
// model on held-out sequences, run as inference runs them.
#pragma once

#include "trj/nn/model.hpp"
#include "trj/train/prepared_data.hpp"

namespace trj {

/// Mean over `data`'s windows of L_vertex (m^2, as the training loss): each
/// sequence from its start, windows of `window` frames in order with the state
/// carried across them, the sequence's own betas, no gradient, the model in eval
/// mode (restored to training mode after). The default generator's state is
/// restored too, so a run with validation trains exactly as one without. 0 when `data` has no sequence.
double validationLoss(TrjModel& model, const PreparedData& data, int window);

/// The sums behind validationLoss over the sequences i with i mod parts == part (one
/// rank's share of a data-parallel job; the ranks' sums add up to one process's).
struct ValidationSums {
  double sum = 0;       ///< of the windows' L_vertex
  int64_t windows = 0;
};
ValidationSums validationSums(TrjModel& model, const PreparedData& data, int window, int part, int parts);

}  // namespace trj
