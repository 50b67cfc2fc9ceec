#include "trj/render/sources.hpp"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <memory>
#include <sstream>

#include "trj/config/json_config.hpp"  // didYouMean
#include "trj/core/error.hpp"
#include "trj/io/dataset.hpp"
#include "trj/io/mesh_import.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"

namespace trj {

namespace {
// "Natural" order: digit runs compare as numbers, everything else byte by byte.
bool naturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i1 = i, j1 = j;
      while (i1 < a.size() && std::isdigit(static_cast<unsigned char>(a[i1]))) ++i1;
      while (j1 < b.size() && std::isdigit(static_cast<unsigned char>(b[j1]))) ++j1;
      std::string x = a.substr(i, i1 - i), y = b.substr(j, j1 - j);
      x.erase(0, std::min(x.find_first_not_of('0'), x.size()));
      y.erase(0, std::min(y.find_first_not_of('0'), y.size()));
      if (x.size() != y.size()) return x.size() < y.size();
      if (x != y) return x < y;
      i = i1;
      j = j1;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if (a.size() - i != b.size() - j) return a.size() - i < b.size() - j;
  return a < b;
}
}  // namespace

AnimatedMesh stillPanel(const Mesh& mesh, const std::string& label) {
  AnimatedMesh p;
  p.F = mesh.F;
  p.frames = {mesh.V};
  p.label = label;
  return p;
}

AnimatedMesh datasetPanel(const std::string& folder, const std::string& sequence, bool withTrans,
                          const std::string& label) {
  Dataset d = openDataset(folder);
  std::vector<std::string> names;
  int index = -1;
  for (size_t i = 0; i < d.sequences.size(); ++i) {
    names.push_back(d.sequences[i].name);
    if (d.sequences[i].name == sequence) index = int(i);
  }
  if (index < 0) {
    std::string hint = didYouMean(sequence, names);
    throw InputError(folder, "no sequence named '" + sequence + "'" + (hint.empty() ? "" : ", did you mean '" + hint + "'?"));
  }
  Sequence s = loadSequence(d, index);
  AnimatedMesh panel;
  panel.F = s.rest.F;
  panel.label = label.empty() ? sequence : label;
  for (int t = 0; t < s.frames(); ++t) {
    Vertices X = s.frame(t);
    if (withTrans) X.rowwise() += s.trans.row(t);
    panel.frames.push_back(std::move(X));
  }
  return panel;
}

AnimatedMesh pc2Panel(const Mesh& mesh, const std::string& meshName, const std::string& pc2Path,
                      const std::string& label) {
  PointCache cache = readPc2(pc2Path);
  if (cache.numSamples() == 0) throw InputError(pc2Path, "the point cache has no samples");
  if (cache.numPoints() != mesh.numVertices())
    throw InputError(pc2Path, "has " + std::to_string(cache.numPoints()) + " points per sample but " +
                                  meshName + " has " + std::to_string(mesh.numVertices()) + " vertices");
  AnimatedMesh p;
  p.F = mesh.F;
  p.frames = std::move(cache.frames);
  p.label = label;
  return p;
}

std::vector<std::string> expandFramePattern(const std::string& pattern) {
  glob_t g{};
  int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<std::string> files;
  if (rc == 0)
    for (size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
  ::globfree(&g);
  if (files.empty()) throw InputError(pattern, "no file matches this pattern");
  std::sort(files.begin(), files.end(), naturalLess);
  return files;
}

AnimatedMesh objSequencePanel(const std::string& pattern, const Mesh* faces, const std::string& label) {
  std::vector<std::string> files = expandFramePattern(pattern);
  AnimatedMesh p;
  p.label = label;
  for (size_t k = 0; k < files.size(); ++k) {
    Mesh m = readObj(files[k]);
    if (k == 0) p.F = faces ? faces->F : m.F;
    const int want = faces ? faces->numVertices() : int(p.frames.empty() ? m.numVertices() : p.frames[0].rows());
    if (m.numVertices() != want)
      throw InputError(files[k], "has " + std::to_string(m.numVertices()) + " vertices, expected " +
                                     std::to_string(want) + " like the other frames of " + pattern);
    if (!faces && (m.F.rows() != p.F.rows() || m.F != p.F))
      throw InputError(files[k], "its faces differ from " + files[0] + "'s (a sequence needs fixed faces)");
    p.frames.push_back(std::move(m.V));
  }
  return p;
}

namespace {
std::vector<std::string> splitLabels(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) out.push_back(item);
  return out;
}
}  // namespace

namespace {
/// A mesh file for rendering, and the rotation that turns it (and its animations) Y up.
std::pair<Mesh, Eigen::Matrix3d> readRenderMesh(const std::string& path) {
  ImportedMesh m = readMesh(path);
  return {std::move(m.mesh), m.toYUp};
}

/// `p` turned Y up by `toYUp` (the renderer's camera looks at a Y-up scene).
AnimatedMesh turned(AnimatedMesh p, const Eigen::Matrix3d& toYUp) {
  if (!toYUp.isIdentity())
    for (auto& f : p.frames) f = f * toYUp.transpose();
  return p;
}
}  // namespace

std::vector<AnimatedMesh> assemblePanels(const PanelSources& a) {
  std::vector<AnimatedMesh> panels;
  std::unique_ptr<Mesh> base;
  Eigen::Matrix3d baseUp = Eigen::Matrix3d::Identity();
  if (!a.mesh.empty()) {
    auto [mesh, up] = readRenderMesh(a.mesh);
    base = std::make_unique<Mesh>(std::move(mesh));
    baseUp = up;
  }
  if (!a.pc2Meshes.empty() && a.pc2Meshes.size() != a.pc2.size())
    throw InputError("--mesh", "give one --mesh per --pc2 (" + std::to_string(a.pc2.size()) +
                                   "), or none to use the positional mesh's faces for all");
  for (size_t i = 0; i < a.pc2.size(); ++i) {
    if (!a.pc2Meshes.empty()) {
      const auto [mesh, up] = readRenderMesh(a.pc2Meshes[i]);
      panels.push_back(turned(pc2Panel(mesh, a.pc2Meshes[i], a.pc2[i]), up));
    } else {
      if (!base) throw InputError("--pc2 " + a.pc2[i], "needs a mesh for its faces: give the OBJ or --mesh");
      panels.push_back(turned(pc2Panel(*base, a.mesh, a.pc2[i]), baseUp));
    }
  }
  for (const auto& pattern : a.objSequences) panels.push_back(turned(objSequencePanel(pattern, base.get()), baseUp));
  if (!a.sequences.empty() && a.dataset.empty()) throw InputError("--sequence", "needs --dataset");
  for (const auto& name : a.sequences) panels.push_back(datasetPanel(a.dataset, name));
  if (panels.empty()) {
    if (!base) throw InputError("render", "nothing to render: give an OBJ, --pc2 or --obj-seq");
    panels.push_back(turned(stillPanel(*base), baseUp));
  }
  if (!a.labels.empty()) {
    auto labels = splitLabels(a.labels);
    if (labels.size() != panels.size())
      throw InputError("--labels '" + a.labels + "'", std::to_string(labels.size()) + " labels for " +
                                                           std::to_string(panels.size()) + " panels");
    for (size_t i = 0; i < panels.size(); ++i) panels[i].label = labels[i];
  }
  return panels;
}

}  // namespace trj
