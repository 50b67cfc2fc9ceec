// Wave Kernel Signatures (Aubry, Schlickewei and Cremers 2011), the intrinsic
// per-face features of docs/method.md section 3.
#pragma once

#include <Eigen/Core>

#include "trj/geometry/mesh.hpp"

namespace trj {

struct WksOptions {
  int eigenpairs = 50;   ///< smallest eigenpairs of L phi = lambda M phi (release: 50)
  int energies = 100;    ///< number of log-energy samples (release: 100)
  double sigmaFactor = 7.0;  ///< sigma = sigmaFactor * delta
};

/// Smallest eigenpairs of the cotangent Laplacian against the lumped vertex mass,
/// L phi = lambda M phi, found by shift-invert Lanczos (Spectra) with a small
/// negative shift. Eigenvectors are M-orthonormal.
struct LaplaceSpectrum {
  Eigen::VectorXd values;   ///< k, ascending
  Eigen::MatrixXd vectors;  ///< #V by k
};
/// Throws InputError(where) if the mesh is too small (k >= #V) and RuntimeFailure
/// if the eigen-solver does not converge.
LaplaceSpectrum laplaceSpectrum(const Mesh& mesh, int k, const std::string& where = "mesh");

/// Per-vertex WKS, #V by options.energies, computed on the mesh scaled to unit
/// surface area (so the signature does not depend on size). The zero eigenvalues
/// (one per connected component) are dropped. Each row sums to about 1 over k.
Eigen::MatrixXd waveKernelSignature(const Mesh& mesh, const WksOptions& options = {},
                                    const std::string& where = "mesh");

/// Per-face WKS: the mean of the face's three vertex signatures. #F by energies.
Eigen::MatrixXd faceWaveKernelSignature(const Mesh& mesh, const Eigen::MatrixXd& vertexWks);

}  // namespace trj
