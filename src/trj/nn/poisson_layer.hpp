// The bridge from the geometry's PoissonSolver to LibTorch autograd: per-face
// Jacobians -> vertex positions, differentiable (docs/method.md section 2).
// This is the only place where the solver meets tensors.
#pragma once

#include <torch/torch.h>

#include <memory>

#include "trj/geometry/poisson.hpp"

namespace trj {

/// Solves the Poisson system for every frame: `J` is (T, F, 3, 3) or (F, 3, 3)
/// (float or double, any device-CPU layout; J[..., d, c] = dx_d/dp_c), the result
/// is (T, V, 3) or (V, 3) in J's dtype, each connected component centred (vertex
/// mean zero). The backward pass reuses the same factorisation (the adjoint solve),
/// and holds `solver` alive for as long as the graph exists. Solves run in double.
/// Throws RuntimeFailure on non-finite input; TRJ_ASSERT on shape mismatch.
torch::Tensor poissonSolve(const torch::Tensor& J, std::shared_ptr<const PoissonSolver> solver);

/// Adds to X (.., V, 3) the per-component translation that moves each component's
/// vertex mean to that of `reference` (.., V, 3): how the loss aligns a centred
/// solution with the ground truth, and how inference places it at the rest mesh.
torch::Tensor translateToReference(const torch::Tensor& X, const torch::Tensor& reference,
                                   const PoissonSolver& solver);

}  // namespace trj
