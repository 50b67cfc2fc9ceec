#include "trj/train/prepared_data.hpp"

#include "trj/body/pose_features.hpp"
#include "trj/core/progress.hpp"
#include "trj/io/feature_cache.hpp"

namespace trj {

PreparedData prepareSequences(const Dataset& dataset, const std::vector<int>& indices,
                              const ModelConfig& config, bool wksCache, bool withJacobians,
                              bool showProgress) {
  PreparedData out;
  std::map<uint64_t, int> meshByHash;
  Progress progress("prepare", int64_t(indices.size()), "sequences", showProgress);
  for (int index : indices) {
    Sequence s = loadSequence(dataset, index);
    uint64_t h = meshHash(s.rest);
    auto it = meshByHash.find(h);
    if (it == meshByHash.end()) {
      out.meshes.push_back(buildMeshFeatures(s.rest, config, wksCache, dataset.sequences[size_t(index)].file));
      it = meshByHash.emplace(h, int(out.meshes.size()) - 1).first;
    }
    const MeshFeatures& mesh = out.meshes[size_t(it->second)];
    PreparedSequence p;
    p.name = s.name;
    p.category = s.category;
    p.subject = s.subject;
    p.mesh = it->second;
    p.dt = 1.0 / s.fps;
    RowMatrixXd pf = poseFeatures(s.poses, config.pose, dataset.skeleton.parents);
    p.poses = torch::from_blob(pf.data(), {pf.rows(), pf.cols()}, torch::kDouble).to(torch::kFloat);
    p.betas = torch::from_blob(s.betas.data(), {s.betas.size()}, torch::kDouble).to(torch::kFloat);
    const int64_t T = s.frames(), V = s.rest.numVertices();
    std::vector<double> centred(s.vertices.begin(), s.vertices.end());
    for (int64_t t = 0; t < T; ++t) mesh.solver->centre(centred.data() + t * V * 3);
    p.vertices = torch::from_blob(centred.data(), {T, V, 3}, torch::kDouble).to(torch::kFloat);
    if (withJacobians) p.jacobians = jacobiansOf(mesh, p.vertices);
    if (out.poseDim == 0) out.poseDim = p.poses.size(1);
    out.sequences.push_back(std::move(p));
    progress.tick();
  }
  return out;
}

}  // namespace trj
