// The train config of the tests that train: networks small enough that a few
// steps take seconds on one core.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace trj::test {

/// A train config (as its JSON file holds it) for `method` ("trj", "njf",
/// "vertex_ode"), `steps` optimizer steps on windows of `window` frames: hidden
/// widths 32 for f_P and 16 for f_R and VertexODE, a 16-wide face MLP giving 8
/// features, 12 WKS eigenpairs sampled at 8 energies, no WKS cache. The dataset
/// is a placeholder for `trj experiment` to replace.
inline nlohmann::json tinyTrainJson(const std::string& method, int steps, int window) {
  return {{"data", {{"dataset", "replaced by the experiment"}}},
          {"model",
           {{"method", method},
            {"window", window},
            {"posing_hidden", {32}},
            {"residual_hidden", {16}},
            {"vertex_ode_hidden", {16}},
            {"features", {{"face_mlp", {16}}, {"face_out", 8}, {"wks_eigenpairs", 12}, {"wks_energies", 8}}}}},
          {"max_steps", steps},
          {"wks_cache", false}};
}

/// A make-dataset config (as its JSON file holds it): the built-in body at 500
/// faces, one training and one test body, `categories` of `frames` frames.
inline nlohmann::json tinyDatasetJson(const std::vector<std::string>& categories, int frames = 24) {
  return {{"source", "builtin"},
          {"builtin",
           {{"faces", 500}, {"train_subjects", 1}, {"test_subjects", 1}, {"frames", frames}, {"categories", categories}}}};
}

}  // namespace trj::test
