// Meshes for tests, generated in code: no test depends on a file.
#pragma once

#include <Eigen/Geometry>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <string>

#include "trj/geometry/mesh.hpp"
#include "trj/geometry/shapes.hpp"

namespace trj::test {

/// Icosphere of radius 1: 12 vertices at level 0, 10 * 4^level + 2 in general.
inline Mesh icosphere(int level) { return icosphereMesh(level); }

/// n x n grid of the unit square in the z = 0 plane (a disc with one boundary loop).
inline Mesh grid(int n) {
  Mesh m;
  m.V.resize((n + 1) * (n + 1), 3);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) m.V.row(i * (n + 1) + j) << double(j) / n, double(i) / n, 0.0;
  m.F.resize(2 * n * n, 3);
  int f = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
      m.F.row(f++) << a, b, d;
      m.F.row(f++) << a, d, c;
    }
  return m;
}

/// Concatenation of meshes (several components).
inline Mesh concat(const std::vector<Mesh>& parts) {
  Mesh m;
  int nv = 0, nf = 0;
  for (auto& p : parts) nv += p.numVertices(), nf += p.numFaces();
  m.V.resize(nv, 3);
  m.F.resize(nf, 3);
  int ov = 0, of = 0;
  for (auto& p : parts) {
    m.V.middleRows(ov, p.numVertices()) = p.V;
    m.F.middleRows(of, p.numFaces()) = p.F.array() + ov;
    ov += p.numVertices();
    of += p.numFaces();
  }
  return m;
}

/// Mesh with every vertex moved by uniform noise of amplitude `amp`.
inline Mesh jitter(Mesh m, double amp, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amp, amp);
  for (int i = 0; i < m.numVertices(); ++i)
    for (int d = 0; d < 3; ++d) m.V(i, d) += u(rng);
  return m;
}

/// A smooth non-rigid deformation: bend, twist and stretch.
inline Vertices deform(const Vertices& V) {
  Vertices X(V.rows(), 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    double x = V(i, 0), y = V(i, 1), z = V(i, 2);
    double a = 0.6 * y;
    X.row(i) << std::cos(a) * x - std::sin(a) * z + 0.2 * y * y, 1.3 * y + 0.1 * x * z,
        std::sin(a) * x + std::cos(a) * z;
  }
  return X;
}

/// A fresh empty folder under the system temp dir, named after the test.
inline std::filesystem::path tempDir(const std::string& name) {
  // Removed when the test process exits (keep them with TRJ_KEEP_TEST_FILES=1).
  struct Cleanup {
    std::vector<std::filesystem::path> dirs;
    ~Cleanup() {
      if (std::getenv("TRJ_KEEP_TEST_FILES")) return;
      std::error_code ec;
      for (const auto& d : dirs) std::filesystem::remove_all(d, ec);
    }
  };
  static Cleanup cleanup;
  auto p = std::filesystem::temp_directory_path() / ("trj-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  cleanup.dirs.push_back(p);
  return p;
}

/// Frame k of a test animation of `rest`: a turn about Y, a drift along X and a
/// non-rigid squash, so that every vertex moves differently.
inline Vertices turnDriftSquash(const Vertices& rest, int k) {
  const double a = 0.15 * k, s = 1.0 + 0.1 * std::sin(0.7 * k);
  Vertices X(rest.rows(), 3);
  for (Eigen::Index i = 0; i < rest.rows(); ++i) {
    const double x = rest(i, 0), y = rest(i, 1) * s, z = rest(i, 2);
    X.row(i) << std::cos(a) * x + std::sin(a) * z + 0.02 * k, y + 0.05 * x * x, -std::sin(a) * x + std::cos(a) * z;
  }
  return X;
}

}  // namespace trj::test
