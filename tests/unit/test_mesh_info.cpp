// inspectMesh reports and repairMesh fixes.
#include <gtest/gtest.h>

#include "support/meshes.hpp"
#include "trj/core/error.hpp"
#include "trj/geometry/mesh_info.hpp"

using namespace trj;
using namespace trj::test;

namespace {

/// Every key of `expected` has that value in the report's JSON (trj mesh-info --json).
void expectReport(const MeshReport& r, const nlohmann::json& expected) {
  const nlohmann::json got = toJson(r);
  for (const auto& [key, value] : expected.items()) EXPECT_EQ(got.at(key), value) << key;
}

}  // namespace

TEST(MeshInfo, ClosedSphere) {
  MeshReport r = inspectMesh(icosphere(2));
  expectReport(r, {{"vertices", 162}, {"faces", 320}, {"components", 1}, {"closed", true}, {"manifold", true},
                   {"euler_characteristic", 2}, {"inconsistently_oriented_edges", 0}});
  EXPECT_TRUE(r.clean());
  EXPECT_GT(r.signedVolume, 0);
  EXPECT_NEAR(r.height, 2.0, 1e-12);
}

TEST(MeshInfo, GridHasOneBoundaryLoop) {
  expectReport(inspectMesh(grid(4)),
               {{"boundary_loops", 1}, {"boundary_edges", 16}, {"euler_characteristic", 1}, {"closed", false}});
}

TEST(MeshInfo, CountsEveryDefect) {
  Mesh m = concat({icosphere(1), grid(2)});
  int nv = m.numVertices(), nf = m.numFaces();
  m.V.conservativeResize(nv + 3, 3);
  m.V.row(nv) << 9, 9, 9;                                           // unreferenced
  m.V.row(nv + 1) << 5, 5, 5;
  m.V.row(nv + 2) << std::numeric_limits<double>::quiet_NaN(), 0, 0;  // non-finite, unreferenced
  m.F.conservativeResize(nf + 3, 3);
  m.F.row(nf) = m.F.row(0);                  // duplicate
  m.F.row(nf + 1) << 0, 0, 1;                // degenerate (repeated index)
  m.F.row(nf + 2) << m.F(0, 2), m.F(0, 1), m.F(0, 0);               // flipped copy: duplicate + inconsistent + non-manifold edge
  MeshReport r = inspectMesh(m);
  expectReport(r, {{"components", 2}, {"unreferenced_vertices", 3}, {"non_finite_vertices", 1}, {"duplicate_faces", 2},
                   {"degenerate_faces", 1}});
  EXPECT_GT(r.nonManifoldEdges, 0);
  EXPECT_FALSE(r.clean());
}

TEST(MeshInfo, BowTieVertex) {
  Mesh m;
  m.V.resize(5, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 3, 4;
  expectReport(inspectMesh(m), {{"non_manifold_vertices", 1}, {"non_manifold_edges", 0}, {"components", 1}});
}

TEST(MeshInfo, InconsistentOrientationIsReported) {
  Mesh m = icosphere(1);
  std::swap(m.F(0, 1), m.F(0, 2));
  EXPECT_EQ(inspectMesh(m).inconsistentEdges, 3);
}

TEST(MeshInfo, RepairRemovesDegenerateDuplicateAndUnreferenced) {
  Mesh m = icosphere(1);
  int nv = m.numVertices(), nf = m.numFaces();
  m.V.conservativeResize(nv + 1, 3);
  m.V.row(nv) << 7, 7, 7;
  m.F.conservativeResize(nf + 2, 3);
  m.F.row(nf) = m.F.row(3);
  m.F.row(nf + 1) << 1, 2, 2;
  RepairLog log;
  Mesh fixed = repairMesh(m, &log);
  EXPECT_EQ(log.removedDuplicateFaces, 1);
  EXPECT_EQ(log.removedDegenerateFaces, 1);
  EXPECT_EQ(log.removedUnreferencedVertices, 1);
  EXPECT_TRUE(inspectMesh(fixed).clean());
  EXPECT_EQ(fixed.numFaces(), nf);
  EXPECT_EQ(fixed.numVertices(), nv);
  Mesh nan = icosphere(0);
  nan.V(2, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(repairMesh(nan), InputError);
}
