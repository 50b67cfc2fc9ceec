#include "trj/geometry/mesh_info.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <sstream>

#include "trj/core/error.hpp"
#include "trj/geometry/operators.hpp"
#include "trj/geometry/topology.hpp"

namespace trj {

namespace {
std::array<int, 3> sortedFace(const Faces& F, Eigen::Index f) {
  std::array<int, 3> k{F(f, 0), F(f, 1), F(f, 2)};
  std::sort(k.begin(), k.end());
  return k;
}
bool repeatedIndex(const Faces& F, Eigen::Index f) {
  return F(f, 0) == F(f, 1) || F(f, 1) == F(f, 2) || F(f, 0) == F(f, 2);
}
}  // namespace

double degenerateAreaThreshold(const Mesh& mesh) {
  Eigen::VectorXd A = faceAreas(mesh.V, mesh.F);
  double mean = A.size() ? A.mean() : 0.0;
  return std::isfinite(mean) && mean > 0 ? 1e-12 * mean : 1e-30;
}

MeshReport inspectMesh(const Mesh& m) {
  MeshReport r;
  r.vertices = m.numVertices();
  r.faces = m.numFaces();
  std::vector<char> referenced(size_t(r.vertices), 0);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) referenced[size_t(m.F(f, k))] = 1;
  for (int v = 0; v < r.vertices; ++v) {
    if (!referenced[size_t(v)]) r.unreferencedVertices++;
    if (!m.V.row(v).allFinite()) r.nonFiniteVertices++;
  }
  bool first = true;
  for (int v = 0; v < r.vertices; ++v) {
    if (!m.V.row(v).allFinite()) continue;
    Eigen::Vector3d p = m.V.row(v).transpose();
    if (first) r.bboxMin = r.bboxMax = p, first = false;
    r.bboxMin = r.bboxMin.cwiseMin(p);
    r.bboxMax = r.bboxMax.cwiseMax(p);
  }
  r.height = r.bboxMax.y() - r.bboxMin.y();

  Eigen::VectorXd A = faceAreas(m.V, m.F);
  double threshold = degenerateAreaThreshold(m);
  std::set<std::array<int, 3>> seen;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    if (repeatedIndex(m.F, f) || !(A[f] > threshold)) r.degenerateFaces++;
    if (!seen.insert(sortedFace(m.F, f)).second) r.duplicateFaces++;
    if (std::isfinite(A[f])) r.surfaceArea += A[f];
    Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    double vol = a.dot(b.cross(c)) / 6.0;
    if (std::isfinite(vol)) r.signedVolume += vol;
  }

  auto edges = edgeFaces(m.F);
  for (const auto& e : edges) {
    if (e.faces.size() == 1) r.boundaryEdges++;
    if (e.faces.size() > 2) r.nonManifoldEdges++;
    r.inconsistentEdges += e.sameDirection;
  }
  r.boundaryLoops = int(boundaryLoops(m.F, r.vertices).size());
  r.nonManifoldVertices = int(nonManifoldVertices(m.F, r.vertices).size());
  Components c = connectedComponents(m.F, r.vertices);
  r.components = c.count - r.unreferencedVertices;
  r.eulerCharacteristic = (r.vertices - r.unreferencedVertices) - int(edges.size()) + r.faces;
  return r;
}

nlohmann::json toJson(const MeshReport& r) {
  auto xyz = [](const Eigen::Vector3d& v) { return nlohmann::json{v.x(), v.y(), v.z()}; };
  nlohmann::json j = {{"vertices", r.vertices}, {"faces", r.faces}, {"components", r.components}};
  // Topology: boundaries and what keeps the mesh from being a closed 2-manifold.
  j.update({{"boundary_loops", r.boundaryLoops}, {"boundary_edges", r.boundaryEdges},
            {"non_manifold_edges", r.nonManifoldEdges}, {"non_manifold_vertices", r.nonManifoldVertices},
            {"inconsistently_oriented_edges", r.inconsistentEdges}, {"euler_characteristic", r.eulerCharacteristic},
            {"closed", r.closed()}, {"manifold", r.manifold()}});
  // Defects a solve would trip on.
  j.update({{"degenerate_faces", r.degenerateFaces}, {"duplicate_faces", r.duplicateFaces},
            {"unreferenced_vertices", r.unreferencedVertices}, {"non_finite_vertices", r.nonFiniteVertices}});
  // Geometry, in the file's units.
  j.update({{"bbox_min", xyz(r.bboxMin)}, {"bbox_max", xyz(r.bboxMax)}, {"height", r.height},
            {"surface_area", r.surfaceArea}, {"signed_volume", r.signedVolume}});
  return j;
}

std::string toText(const MeshReport& r) {
  std::ostringstream s;
  s.precision(6);
  s << "vertices:            " << r.vertices << "\n"
    << "faces:               " << r.faces << "\n"
    << "components:          " << r.components << "\n"
    << "boundary loops:      " << r.boundaryLoops << " (" << r.boundaryEdges << " edges)\n"
    << "non-manifold:        " << r.nonManifoldEdges << " edges, " << r.nonManifoldVertices
    << " vertices\n"
    << "inconsistent edges:  " << r.inconsistentEdges << "\n"
    << "degenerate faces:    " << r.degenerateFaces << "\n"
    << "duplicate faces:     " << r.duplicateFaces << "\n"
    << "unreferenced verts:  " << r.unreferencedVertices << "\n"
    << "non-finite verts:    " << r.nonFiniteVertices << "\n"
    << "euler characteristic " << r.eulerCharacteristic << "\n"
    << "bounding box:        [" << r.bboxMin.x() << ", " << r.bboxMin.y() << ", "
    << r.bboxMin.z() << "] .. [" << r.bboxMax.x() << ", " << r.bboxMax.y() << ", "
    << r.bboxMax.z() << "]\n"
    << "height (y extent):   " << r.height << "\n"
    << "surface area:        " << r.surfaceArea << "\n"
    << "signed volume:       " << r.signedVolume << "\n";
  return s.str();
}

std::string RepairLog::summary() const {
  std::ostringstream s;
  s << "removed " << removedDegenerateFaces << " degenerate faces, " << removedDuplicateFaces
    << " duplicate faces, " << removedUnreferencedVertices << " unreferenced vertices";
  return s.str();
}

Mesh repairMesh(const Mesh& m, RepairLog* logOut, const std::string& where) {
  RepairLog log;
  for (int v = 0; v < m.numVertices(); ++v)
    if (!m.V.row(v).allFinite())
      throw InputError(where, "vertex " + std::to_string(v + 1) + " has a non-finite coordinate");
  Eigen::VectorXd A = faceAreas(m.V, m.F);
  double threshold = degenerateAreaThreshold(m);
  std::set<std::array<int, 3>> seen;
  std::vector<int> keep;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    if (repeatedIndex(m.F, f) || !(A[f] > threshold)) { log.removedDegenerateFaces++; continue; }
    if (!seen.insert(sortedFace(m.F, f)).second) { log.removedDuplicateFaces++; continue; }
    keep.push_back(int(f));
  }
  if (keep.empty()) throw InputError(where, "no usable faces (all are degenerate)");
  log.vertexMap.assign(size_t(m.numVertices()), -1);
  for (int f : keep)
    for (int k = 0; k < 3; ++k) log.vertexMap[size_t(m.F(f, k))] = 0;
  int next = 0;
  for (auto& idx : log.vertexMap) idx = idx == 0 ? next++ : -1;
  log.removedUnreferencedVertices = m.numVertices() - next;
  Mesh out;
  out.V.resize(next, 3);
  for (int v = 0; v < m.numVertices(); ++v)
    if (log.vertexMap[size_t(v)] >= 0) out.V.row(log.vertexMap[size_t(v)]) = m.V.row(v);
  out.F.resize(Eigen::Index(keep.size()), 3);
  for (size_t i = 0; i < keep.size(); ++i)
    for (int k = 0; k < 3; ++k) out.F(Eigen::Index(i), k) = log.vertexMap[size_t(m.F(keep[i], k))];
  if (logOut) *logOut = std::move(log);
  return out;
}

}  // namespace trj
