#include "trj/geometry/weld.hpp"

#include <cmath>
#include <cstdint>
#include <algorithm>
#include <array>
#include <stdexcept>
#include <vector>
#include <unordered_map>

namespace trj {

namespace {

struct CellHash {
  size_t operator()(const std::array<int64_t, 3>& c) const {
    uint64_t h = 1469598103934665603ull;
    for (int64_t x : c) h = (h ^ uint64_t(x)) * 1099511628211ull;
    return size_t(h);
  }
};

}  // namespace

Weld weldVertices(const Mesh& mesh, double relativeTolerance) {
  if (!(relativeTolerance >= 0) || !std::isfinite(relativeTolerance))
    throw std::invalid_argument("weldVertices: the tolerance must be finite and not negative");
  const int n = mesh.numVertices();
  Weld w;
  w.map.assign(size_t(n), -1);
  if (n == 0) {
    w.mesh = mesh;
    return w;
  }
  const double diagonal = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  w.tolerance = relativeTolerance * (std::isfinite(diagonal) ? diagonal : 0.0);
  const double tol2 = w.tolerance * w.tolerance;
  // Cells as wide as the tolerance: a vertex's partners are in its cell or the 26
  // around it. With tolerance 0 the cell is the exact position.
  const double cell = w.tolerance > 0 ? w.tolerance : 1.0;
  auto cellOf = [&](int v) {
    std::array<int64_t, 3> c;
    for (int d = 0; d < 3; ++d) {
      const double x = mesh.V(v, d) / cell;
      // Far coordinates (or a tolerance tiny against them) share the extreme cell:
      // slower, still exact, since candidates are compared by distance.
      c[size_t(d)] = int64_t(std::max(-4e18, std::min(4e18, std::floor(x))));
    }
    return c;
  };
  std::unordered_map<std::array<int64_t, 3>, std::vector<int>, CellHash> grid;
  grid.reserve(size_t(n));
  std::vector<int> kept;  // welded index -> input vertex
  const int reach = w.tolerance > 0 ? 1 : 0;
  for (int v = 0; v < n; ++v) {
    const auto c = cellOf(v);
    int found = -1;
    for (int dx = -reach; dx <= reach; ++dx)
      for (int dy = -reach; dy <= reach; ++dy)
        for (int dz = -reach; dz <= reach; ++dz) {
          auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (int k : it->second) {  // kept vertices only, in input order
            const int u = kept[size_t(k)];
            if ((mesh.V.row(u) - mesh.V.row(v)).squaredNorm() <= tol2) {
              if (found < 0 || k < found) found = k;
            }
          }
        }
    if (found >= 0) {
      w.map[size_t(v)] = found;
      ++w.merged;
    } else {
      w.map[size_t(v)] = int(kept.size());
      grid[c].push_back(int(kept.size()));
      kept.push_back(v);
    }
  }
  w.mesh.V.resize(Eigen::Index(kept.size()), 3);
  for (size_t k = 0; k < kept.size(); ++k) w.mesh.V.row(Eigen::Index(k)) = mesh.V.row(kept[k]);
  w.mesh.F.resize(mesh.F.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int j = 0; j < 3; ++j) w.mesh.F(f, j) = w.map[size_t(mesh.F(f, j))];
  return w;
}

}  // namespace trj
