#include "trj/retarget/target_mesh.hpp"

#include <cmath>
#include <cstdio>

#include "trj/core/error.hpp"
#include "trj/geometry/mesh_info.hpp"
#include "trj/geometry/topology.hpp"
#include "trj/geometry/weld.hpp"
#include "trj/io/mesh_import.hpp"

namespace trj {

namespace {
// Index of the point of `candidates` nearest to p (brute force over a subset; the
// meshes here have at most some 10^5 vertices and this runs once per mesh on the
// minor components only).
int nearest(const Vertices& V, const std::vector<int>& candidates, const Eigen::RowVector3d& p) {
  int best = candidates.front();
  double bestD = std::numeric_limits<double>::infinity();
  for (int c : candidates) {
    double d = (V.row(c) - p).squaredNorm();
    if (d < bestD) bestD = d, best = c;
  }
  return best;
}
}  // namespace

TargetMesh prepareTargetMesh(const std::string& path, const Eigen::RowVector3d& lo, const Eigen::RowVector3d& hi) {
  const ImportedMesh m = readMesh(path);
  MeshPreparation how;
  how.toYUp = m.toYUp;
  return prepareTargetMesh(m.mesh, path, lo, hi, how);
}

TargetMesh prepareTargetMesh(const Mesh& input, const std::string& name, const Eigen::RowVector3d& trainLo,
                             const Eigen::RowVector3d& trainHi, const MeshPreparation& how) {
  TargetMesh t;
  t.path = name;
  t.original = input;
  t.toYUp = how.toYUp;
  for (Eigen::Index i = 0; i < input.V.size(); ++i)
    if (std::abs(input.V.data()[i]) > 1e30)
      throw InputError(name, "vertex " + std::to_string(i / 3 + 1) + " has a coordinate beyond 1e30");
  // Y up, then welded: `mesh` is what repair and the operators see.
  Mesh turned{input.V * how.toYUp.transpose(), input.F};
  Weld weld;
  if (how.weldTolerance >= 0) {
    weld = weldVertices(turned, how.weldTolerance);
  } else {
    weld.mesh = turned;
    weld.map.resize(size_t(turned.numVertices()));
    for (int i = 0; i < turned.numVertices(); ++i) weld.map[size_t(i)] = i;
  }
  t.welded = weld.merged;
  t.weldDistance = weld.tolerance;
  if (weld.merged > 0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "welded %d vertices onto others at the same place (within %.3g, key 'mesh.weld_tolerance')",
                  weld.merged, weld.tolerance);
    t.warnings.push_back(buf);
  }
  const Mesh& mesh = weld.mesh;
  MeshReport before = inspectMesh(mesh);
  RepairLog log;
  Mesh repaired = repairMesh(mesh, &log, name);
  if (log.changed()) t.warnings.push_back("repaired: " + log.summary());
  if (before.nonManifoldEdges > 0 || before.nonManifoldVertices > 0)
    t.warnings.push_back(std::to_string(before.nonManifoldEdges) + " non-manifold edges and " +
                         std::to_string(before.nonManifoldVertices) + " non-manifold vertices (kept as they are)");
  if (before.boundaryLoops > 0) t.warnings.push_back(std::to_string(before.boundaryLoops) + " holes (boundary loops)");
  if (before.inconsistentEdges > 0)
    t.warnings.push_back(std::to_string(before.inconsistentEdges) + " inconsistently oriented edges (normals may flip)");

  Eigen::RowVector3d lo = repaired.V.colwise().minCoeff(), hi = repaired.V.colwise().maxCoeff();
  double height = hi.y() - lo.y(), trainHeight = trainHi.y() - trainLo.y();
  if (!(height > 0) || !std::isfinite(height))
    throw InputError(name, "mesh has no height (flat in Y); trj expects Y up, in the rest pose");
  t.scale = trainHeight / height;
  if (t.scale > 1e3 || t.scale < 1e-3)
  {
    char buf[96];
    std::snprintf(buf, sizeof buf, "scaled by %g to the training bodies' height (restored in outputs)", t.scale);
    t.warnings.push_back(buf);
  }
  // Bounding box: floor on the training floor, centred like the training bodies in X and Z.
  Eigen::RowVector3d centre = 0.5 * (lo + hi), trainCentre = 0.5 * (trainLo + trainHi);
  t.offset = Eigen::RowVector3d(trainCentre.x() - t.scale * centre.x(), trainLo.y() - t.scale * lo.y(),
                                trainCentre.z() - t.scale * centre.z());
  t.prepared = repaired;
  t.prepared.V = (repaired.V * t.scale).rowwise() + t.offset;

  // Per input vertex: through the weld, then the repair.
  const int n = input.numVertices();
  t.preparedIndex.resize(size_t(n));
  for (int i = 0; i < n; ++i) {
    const int w = weld.map[size_t(i)];
    t.preparedIndex[size_t(i)] = log.vertexMap.empty() ? w : log.vertexMap[size_t(w)];
  }
  std::vector<int> all(size_t(t.prepared.numVertices()));
  for (size_t i = 0; i < all.size(); ++i) all[i] = int(i);
  t.followIndex.assign(size_t(n), -1);
  Vertices originalPrepared = (turned.V * t.scale).rowwise() + t.offset;
  for (int i = 0; i < n; ++i)
    if (t.preparedIndex[size_t(i)] < 0) t.followIndex[size_t(i)] = nearest(t.prepared.V, all, originalPrepared.row(i));

  Components c = connectedComponents(t.prepared.F, t.prepared.numVertices());
  t.component = c.vertexComponent;
  t.mainComponent = int(std::max_element(c.sizes.begin(), c.sizes.end()) - c.sizes.begin());
  std::vector<int> mainVerts;
  for (int v = 0; v < t.prepared.numVertices(); ++v)
    if (t.component[size_t(v)] == t.mainComponent) mainVerts.push_back(v);
  t.anchor.resize(size_t(t.prepared.numVertices()));
  for (int v = 0; v < t.prepared.numVertices(); ++v)
    t.anchor[size_t(v)] = t.component[size_t(v)] == t.mainComponent ? v : nearest(t.prepared.V, mainVerts, t.prepared.V.row(v));
  if (c.count > 1)
    t.warnings.push_back(std::to_string(c.count) + " connected components: the largest (" +
                         std::to_string(c.sizes[size_t(t.mainComponent)]) + " vertices) is animated, the others follow it");
  return t;
}

Vertices TargetMesh::place(const Vertices& X) const {
  const int V = prepared.numVertices();
  // Main component: its rest centroid (the solve is centred per component).
  Eigen::RowVector3d restMean = Eigen::RowVector3d::Zero();
  int n = 0;
  for (int v = 0; v < V; ++v)
    if (component[size_t(v)] == mainComponent) restMean += prepared.V.row(v), ++n;
  restMean /= std::max(1, n);
  Vertices out(V, 3);
  for (int v = 0; v < V; ++v)
    if (component[size_t(v)] == mainComponent) out.row(v) = X.row(v) + restMean;
  // Minor components: deformed shape from the solve, translated so that their
  // centroid keeps its rest offset to the anchors' motion.
  int count = *std::max_element(component.begin(), component.end()) + 1;
  std::vector<Eigen::RowVector3d> shift(size_t(count), Eigen::RowVector3d::Zero());
  std::vector<int> sizes(size_t(count), 0);
  for (int v = 0; v < V; ++v) {
    int c = component[size_t(v)];
    if (c == mainComponent) continue;
    int a = anchor[size_t(v)];
    // rest position + anchor displacement, minus the centred solve
    shift[size_t(c)] += prepared.V.row(v) + (out.row(a) - prepared.V.row(a)) - X.row(v);
    sizes[size_t(c)]++;
  }
  for (int v = 0; v < V; ++v) {
    int c = component[size_t(v)];
    if (c != mainComponent) out.row(v) = X.row(v) + shift[size_t(c)] / double(sizes[size_t(c)]);
  }
  return out;
}

Vertices TargetMesh::restore(const Vertices& P) const {
  Vertices out(original.numVertices(), 3);
  for (int i = 0; i < original.numVertices(); ++i) {
    int p = preparedIndex[size_t(i)];
    Eigen::RowVector3d q;
    if (p >= 0) {
      q = P.row(p);
    } else {
      int f = followIndex[size_t(i)];
      Eigen::RowVector3d rest = original.V.row(i) * toYUp.transpose() * scale + offset;
      q = rest + (P.row(f) - prepared.V.row(f));
    }
    out.row(i) = ((q - offset) / scale) * toYUp;  // back to the file's axes
  }
  return out;
}

}  // namespace trj
