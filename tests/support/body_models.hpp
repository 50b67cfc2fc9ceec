// Random body models of any size for tests and benchmarks: only their sizes and
// structure matter, not their shapes.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "trj/body/body_model.hpp"

namespace trj::test {

/// A random model: V vertices, the given tree, S shape and D DMPL components.
inline BodyModel randomModel(int V, const std::vector<int>& parents, int S, int D, unsigned seed,
                             int weightsPerVertex = 0 /* 0 = dense */, bool zeroPosedirs = false) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-1, 1), pos(0.05, 1);
  const int J = int(parents.size());
  BodyModel m;
  m.skeleton.parents = parents;
  for (int j = 0; j < J; ++j) m.skeleton.names.push_back("joint" + std::to_string(j));
  m.v_template.resize(V, 3);
  for (int i = 0; i < V * 3; ++i) m.v_template.data()[i] = u(g);
  m.faces.resize(V - 2, 3);
  for (int f = 0; f < V - 2; ++f) m.faces.row(f) << f, f + 1, f + 2;
  m.shapedirs.resize(3 * V, S);
  for (int i = 0; i < 3 * V * S; ++i) m.shapedirs.data()[i] = 0.1 * u(g);
  m.posedirs = RowMatrixXd::Zero(3 * V, 9 * (J - 1));
  if (!zeroPosedirs)
    for (int i = 0; i < m.posedirs.size(); ++i) m.posedirs.data()[i] = 0.05 * u(g);
  m.J_regressor.resize(J, V);
  for (int j = 0; j < J; ++j) {
    for (int v = 0; v < V; ++v) m.J_regressor(j, v) = pos(g);
    m.J_regressor.row(j) /= m.J_regressor.row(j).sum();
  }
  m.weights = RowMatrixXd::Zero(V, J);
  for (int v = 0; v < V; ++v) {
    if (weightsPerVertex == 0) {
      for (int j = 0; j < J; ++j) m.weights(v, j) = (v + j) % 3 == 0 ? 0.0 : pos(g);
      if (m.weights.row(v).sum() == 0) m.weights(v, 0) = 1;
    } else {
      for (int k = 0; k < weightsPerVertex; ++k) m.weights(v, int(g() % unsigned(J))) += pos(g);
    }
    m.weights.row(v) /= m.weights.row(v).sum();
  }
  if (D > 0) {
    m.dmpl_eigvec.resize(3 * V, D);
    for (int i = 0; i < 3 * V * D; ++i) m.dmpl_eigvec.data()[i] = 0.02 * u(g);
  }
  return m;
}

}  // namespace trj::test
