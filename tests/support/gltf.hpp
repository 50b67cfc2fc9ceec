// The independent check of trj's glTF writer (io/gltf.hpp): a .glb read by a
// third-party loader, tinygltf (Debian's libtinygltf-dev; link TinyGLTF::TinyGLTF),
// checked against the glTF 2.0 rules a strict viewer relies on, and its animation
// evaluated as a viewer plays it.
#pragma once

#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "trj/geometry/mesh.hpp"
#include "trj/geometry/operators.hpp"

namespace trj::test {

/// What GlbAnimation found in a .glb.
struct GltfSummary {
  uint64_t fileBytes = 0;
  std::string version, generator;  ///< asset.version, asset.generator
  int numNodes = 0, numMeshes = 0, numAccessors = 0, numBufferViews = 0;
  int numVertices = 0, numFaces = 0;  ///< of the first mesh's first primitive
  Faces F;                            ///< that primitive's triangles, #F by 3
  std::vector<int> targetsPerMesh;    ///< morph targets of each mesh
  bool normalTargets = false;         ///< every morph target has a NORMAL displacement
  std::vector<int> weightKeys;        ///< input count of each sampler driving weights
  std::vector<double> keyTimes;       ///< distinct key times of those samplers, sorted (s)
  double duration = 0;                ///< the last key time of any sampler (s)
};

/// The geometry a viewer shows at one time.
struct GlbFrame {
  Vertices V;  ///< #V by 3 positions in scene coordinates
  Vertices N;  ///< #V by 3 unit normals (NORMAL blended with the weights, then normalised)
};

/// A .glb loaded by tinygltf and checked. The constructor throws std::runtime_error
/// naming the file and the problem when tinygltf refuses the file or warns, or when
/// the file breaks a rule checked here: the GLB header (magic, version 2, length =
/// file size, which tinygltf does not check); every accessor inside its bufferView and
/// buffer; float data finite; declared min/max equal to the data (as float32);
/// min/max present on POSITION, morph POSITION and sampler inputs; triangles with
/// indices in range and not the restart value; morph targets with the base's vertex
/// count; mesh.weights and extras.targetNames with one entry per target; sampler
/// times non-negative and strictly increasing; sampler outputs of input count x
/// targets (weights) or input count (translation, rotation, scale) values.
class GlbAnimation {
 public:
  explicit GlbAnimation(const std::string& path) : path_(path) {
    checkHeader();
    std::string err, warn;
    tinygltf::TinyGLTF loader;
    if (!loader.LoadBinaryFromFile(&model_, &err, &warn, path)) fail("tinygltf refuses the file: " + err);
    if (!warn.empty()) fail("tinygltf warns: " + warn);
    check();
    summarise();
  }

  const GltfSummary& summary() const { return summary_; }
  const tinygltf::Model& model() const { return model_; }

  /// Accessor `index` as doubles, count x components, honouring the view's stride.
  std::vector<double> read(int index) const {
    const tinygltf::Accessor& a = model_.accessors.at(size_t(index));
    if (a.sparse.isSparse) fail("accessor " + std::to_string(index) + " is sparse");
    const tinygltf::BufferView& v = model_.bufferViews.at(size_t(a.bufferView));
    const tinygltf::Buffer& b = model_.buffers.at(size_t(v.buffer));
    const int comps = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    const int size = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
    const size_t elem = size_t(comps) * size_t(size), stride = v.byteStride ? v.byteStride : elem;
    const std::string where = "accessor " + std::to_string(index);
    if (comps <= 0 || size <= 0) fail(where + " has an unknown type");
    if (a.count == 0) fail(where + " is empty");
    if (a.byteOffset % size_t(size) != 0) fail(where + " is misaligned");
    if (a.byteOffset + stride * (a.count - 1) + elem > v.byteLength) fail(where + " does not fit its bufferView");
    if (v.byteOffset + v.byteLength > b.data.size()) fail("bufferView " + std::to_string(a.bufferView) + " does not fit its buffer");
    std::vector<double> out;
    out.reserve(a.count * size_t(comps));
    const unsigned char* base = b.data.data() + v.byteOffset + a.byteOffset;
    for (size_t e = 0; e < a.count; ++e)
      for (int c = 0; c < comps; ++c) {
        const unsigned char* p = base + e * stride + size_t(c) * size_t(size);
        switch (a.componentType) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, p, 4);
            if (!std::isfinite(f)) fail(where + " holds a value that is not finite");
            out.push_back(f);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t u;
            std::memcpy(&u, p, 4);
            out.push_back(u);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t u;
            std::memcpy(&u, p, 2);
            out.push_back(u);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out.push_back(*p); break;
          default: fail(where + " has component type " + std::to_string(a.componentType));
        }
      }
    return out;
  }

  /// The mesh shown at time `t` (seconds): every channel sampled at `t` (LINEAR,
  /// STEP; rotations by slerp; clamped outside the keys), node transforms composed
  /// from the scene's roots, morph targets blended with the node's weights. Throws
  /// std::runtime_error unless exactly one mesh node is visible (non-singular world
  /// transform) and its mesh has one primitive.
  GlbFrame frameAt(double t) const {
    const size_t nn = model_.nodes.size();
    std::vector<Eigen::Vector3d> T(nn, Eigen::Vector3d::Zero()), S(nn, Eigen::Vector3d::Ones());
    std::vector<Eigen::Quaterniond> R(nn, Eigen::Quaterniond::Identity());
    std::vector<std::vector<double>> W(nn);
    for (size_t n = 0; n < nn; ++n) {
      const tinygltf::Node& node = model_.nodes[n];
      if (node.translation.size() == 3) T[n] = Eigen::Vector3d(node.translation.data());
      if (node.scale.size() == 3) S[n] = Eigen::Vector3d(node.scale.data());
      if (node.rotation.size() == 4)
        R[n] = Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized();
      W[n] = !node.weights.empty() ? node.weights
             : node.mesh >= 0      ? model_.meshes[size_t(node.mesh)].weights
                                   : std::vector<double>();
    }
    for (const tinygltf::Animation& anim : model_.animations)
      for (const tinygltf::AnimationChannel& ch : anim.channels) {
        const tinygltf::AnimationSampler& s = anim.samplers.at(size_t(ch.sampler));
        const size_t n = size_t(ch.target_node);
        if (ch.target_path == "weights") {
          W[n] = sample(s, t, targetsOf(model_.nodes[n].mesh), false);
        } else if (ch.target_path == "rotation") {
          std::vector<double> q = sample(s, t, 4, true);
          R[n] = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized();
        } else {
          std::vector<double> v = sample(s, t, 3, false);
          (ch.target_path == "scale" ? S[n] : T[n]) = Eigen::Vector3d(v[0], v[1], v[2]);
        }
      }
    std::vector<int> visible;
    std::vector<Eigen::Matrix4d> world(nn, Eigen::Matrix4d::Identity());
    std::vector<std::pair<int, Eigen::Matrix4d>> stack;
    const int scene = model_.defaultScene >= 0 ? model_.defaultScene : 0;
    for (int r : model_.scenes.at(size_t(scene)).nodes) stack.push_back({r, Eigen::Matrix4d::Identity()});
    while (!stack.empty()) {
      auto [n, parent] = stack.back();
      stack.pop_back();
      const tinygltf::Node& node = model_.nodes.at(size_t(n));
      Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
      if (node.matrix.size() == 16) {
        for (int k = 0; k < 16; ++k) local(k % 4, k / 4) = node.matrix[size_t(k)];
      } else {
        local.block<3, 3>(0, 0) = R[size_t(n)].toRotationMatrix() * S[size_t(n)].asDiagonal();
        local.block<3, 1>(0, 3) = T[size_t(n)];
      }
      world[size_t(n)] = parent * local;
      if (node.mesh >= 0 && world[size_t(n)].block<3, 3>(0, 0).determinant() != 0) visible.push_back(n);
      for (int c : node.children) stack.push_back({c, world[size_t(n)]});
    }
    if (visible.size() != 1)
      fail("at t = " + std::to_string(t) + " s, " + std::to_string(visible.size()) + " mesh nodes are visible, expected one");
    const int n = visible[0];
    const tinygltf::Mesh& mesh = model_.meshes.at(size_t(model_.nodes[size_t(n)].mesh));
    if (mesh.primitives.size() != 1) fail("mesh '" + mesh.name + "' has several primitives");
    const tinygltf::Primitive& prim = mesh.primitives[0];
    const int pos = prim.attributes.at("POSITION");
    const auto normal = prim.attributes.find("NORMAL");
    const bool hasNormals = normal != prim.attributes.end();
    std::vector<double> P = read(pos), Nrm = hasNormals ? read(normal->second) : std::vector<double>();
    const std::vector<double>& w = W[size_t(n)];
    for (size_t k = 0; k < prim.targets.size() && k < w.size(); ++k) {
      if (w[k] == 0) continue;
      const auto& target = prim.targets[k];
      if (target.count("POSITION")) {
        const std::vector<double> d = read(target.at("POSITION"));
        for (size_t i = 0; i < d.size(); ++i) P[i] += w[k] * d[i];
      }
      if (hasNormals && target.count("NORMAL")) {
        const std::vector<double> d = read(target.at("NORMAL"));
        for (size_t i = 0; i < d.size(); ++i) Nrm[i] += w[k] * d[i];
      }
    }
    const Eigen::Matrix4d& X = world[size_t(n)];
    const Eigen::Index nv = Eigen::Index(P.size() / 3);
    GlbFrame frame;
    frame.V.resize(nv, 3);
    for (Eigen::Index i = 0; i < nv; ++i)
      frame.V.row(i) = (X * Eigen::Vector4d(P[size_t(3 * i)], P[size_t(3 * i + 1)], P[size_t(3 * i + 2)], 1.0))
                           .head<3>()
                           .transpose();
    if (hasNormals) {
      const Eigen::Matrix3d normalMatrix = X.block<3, 3>(0, 0).inverse().transpose();
      frame.N.resize(nv, 3);
      for (Eigen::Index i = 0; i < nv; ++i) {
        const Eigen::Vector3d q =
            normalMatrix * Eigen::Vector3d(Nrm[size_t(3 * i)], Nrm[size_t(3 * i + 1)], Nrm[size_t(3 * i + 2)]);
        frame.N.row(i) = (q.norm() > 0 ? q.normalized() : q).transpose();
      }
    } else {  // viewers compute normals themselves; these are smooth ones
      const std::vector<double> idx = read(prim.indices);
      Faces F(Eigen::Index(idx.size() / 3), 3);
      for (size_t c = 0; c < idx.size(); ++c) F(Eigen::Index(c / 3), Eigen::Index(c % 3)) = int(idx[c]);
      frame.N = vertexNormals(frame.V, F);
    }
    return frame;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error(path_ + ": " + what); }

  int targetsOf(int mesh) const {
    if (mesh < 0) fail("a weights channel targets a node without a mesh");
    return int(model_.meshes.at(size_t(mesh)).primitives.at(0).targets.size());
  }

  std::vector<double> sample(const tinygltf::AnimationSampler& s, double t, int width, bool rotation) const {
    if (s.interpolation == "CUBICSPLINE") fail("CUBICSPLINE samplers are not evaluated here");
    const std::vector<double> times = read(s.input), values = read(s.output);
    const size_t n = times.size(), w = size_t(width);
    auto key = [&](size_t k) {
      return std::vector<double>(values.begin() + std::ptrdiff_t(k * w), values.begin() + std::ptrdiff_t((k + 1) * w));
    };
    if (t <= times[0]) return key(0);
    if (t >= times[n - 1]) return key(n - 1);
    const size_t i = size_t(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
    if (s.interpolation == "STEP") return key(i);
    const double a = (t - times[i]) / (times[i + 1] - times[i]);
    std::vector<double> v0 = key(i), v1 = key(i + 1), out(w);
    if (rotation) {
      Eigen::Quaterniond q0(v0[3], v0[0], v0[1], v0[2]), q1(v1[3], v1[0], v1[1], v1[2]);
      Eigen::Quaterniond q = q0.normalized().slerp(a, q1.normalized());
      return {q.x(), q.y(), q.z(), q.w()};
    }
    for (size_t c = 0; c < w; ++c) out[c] = (1 - a) * v0[c] + a * v1[c];
    return out;
  }

  // Declared bounds against the data (exactly, as float32), and present where required.
  void checkBounds(int index, bool required) const {
    const tinygltf::Accessor& a = model_.accessors.at(size_t(index));
    const std::string where = "accessor " + std::to_string(index);
    if (a.minValues.empty() || a.maxValues.empty()) {
      if (required) fail(where + " must define min and max");
      return;
    }
    const int comps = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    if (int(a.minValues.size()) != comps || int(a.maxValues.size()) != comps) fail(where + ": min/max of the wrong length");
    const std::vector<double> v = read(index);
    for (int c = 0; c < comps; ++c) {
      double mn = INFINITY, mx = -INFINITY;
      for (size_t e = 0; e < a.count; ++e) mn = std::min(mn, v[e * size_t(comps) + size_t(c)]), mx = std::max(mx, v[e * size_t(comps) + size_t(c)]);
      if (double(float(a.minValues[size_t(c)])) != mn || double(float(a.maxValues[size_t(c)])) != mx)
        fail(where + ": min/max[" + std::to_string(c) + "] differ from the data");
    }
  }

  void checkHeader() const {
    std::ifstream in(path_, std::ios::binary);
    uint32_t h[3] = {0, 0, 0};
    if (!in.read(reinterpret_cast<char*>(h), sizeof h)) fail("shorter than the 12-byte GLB header");
    if (h[0] != 0x46546C67) fail("GLB header: wrong magic");
    if (h[1] != 2) fail("GLB header: version " + std::to_string(h[1]) + ", expected 2");
    const uint64_t size = std::filesystem::file_size(path_);
    if (h[2] != size) fail("GLB header: length " + std::to_string(h[2]) + ", but the file size is " + std::to_string(size));
  }

  void check() const {
    if (model_.asset.version != "2.0") fail("asset.version is '" + model_.asset.version + "'");
    if (model_.buffers.size() != 1) fail("expected one buffer (the BIN chunk)");
    for (size_t i = 0; i < model_.accessors.size(); ++i) {
      read(int(i));  // inside its view and buffer, known types, finite floats
      checkBounds(int(i), false);
    }
    for (const tinygltf::Mesh& mesh : model_.meshes)
      for (const tinygltf::Primitive& prim : mesh.primitives) {
        const std::string where = "mesh '" + mesh.name + "'";
        if (prim.mode != TINYGLTF_MODE_TRIANGLES) fail(where + " is not made of triangles");
        const int pos = prim.attributes.at("POSITION");
        checkBounds(pos, true);
        const size_t nv = model_.accessors.at(size_t(pos)).count;
        for (const auto& [name, accessor] : prim.attributes)
          if (model_.accessors.at(size_t(accessor)).count != nv) fail(where + ": " + name + " has another vertex count");
        if (prim.indices < 0) fail(where + " has no indices");
        const tinygltf::Accessor& ia = model_.accessors.at(size_t(prim.indices));
        const double restart = ia.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 65535.0 : 4294967295.0;
        if (ia.count % 3) fail(where + ": index count is not a multiple of 3");
        for (double i : read(prim.indices))
          if (i >= double(nv) || i == restart) fail(where + ": index out of range or the restart value");
        for (const auto& target : prim.targets) {
          if (!target.count("POSITION")) fail(where + ": a morph target without POSITION");
          for (const auto& [name, accessor] : target)
            if (model_.accessors.at(size_t(accessor)).count != nv)
              fail(where + ": a morph target's " + name + " has another vertex count than the base");
          checkBounds(target.at("POSITION"), true);
        }
        if (!prim.targets.empty()) {
          if (mesh.weights.size() != prim.targets.size()) fail(where + ": mesh.weights has not one entry per target");
          const tinygltf::Value& names = mesh.extras.Get("targetNames");
          if (!names.IsArray() || names.ArrayLen() != prim.targets.size())
            fail(where + ": extras.targetNames has not one entry per target");
        }
      }
    for (const tinygltf::Animation& anim : model_.animations)
      for (const tinygltf::AnimationChannel& ch : anim.channels) {
        const tinygltf::AnimationSampler& s = anim.samplers.at(size_t(ch.sampler));
        checkBounds(s.input, true);
        const std::vector<double> times = read(s.input);
        if (times[0] < 0) fail("a sampler has a negative time");
        for (size_t k = 1; k < times.size(); ++k)
          if (!(times[k] > times[k - 1])) fail("sampler times are not strictly increasing");
        const tinygltf::Accessor& out = model_.accessors.at(size_t(s.output));
        const size_t perKey = ch.target_path == "weights" ? size_t(targetsOf(model_.nodes.at(size_t(ch.target_node)).mesh)) : 1;
        const size_t factor = s.interpolation == "CUBICSPLINE" ? 3 : 1;
        if (out.count != times.size() * perKey * factor)
          fail("a " + ch.target_path + " sampler has " + std::to_string(out.count) + " outputs for " +
               std::to_string(times.size()) + " keys");
      }
  }

  void summarise() {
    GltfSummary& s = summary_;
    s.fileBytes = std::filesystem::file_size(path_);
    s.version = model_.asset.version;
    s.generator = model_.asset.generator;
    s.numNodes = int(model_.nodes.size());
    s.numMeshes = int(model_.meshes.size());
    s.numAccessors = int(model_.accessors.size());
    s.numBufferViews = int(model_.bufferViews.size());
    if (!model_.meshes.empty() && !model_.meshes[0].primitives.empty()) {
      const tinygltf::Primitive& prim = model_.meshes[0].primitives[0];
      s.numVertices = int(model_.accessors.at(size_t(prim.attributes.at("POSITION"))).count);
      const std::vector<double> idx = read(prim.indices);
      s.numFaces = int(idx.size() / 3);
      s.F.resize(s.numFaces, 3);
      for (size_t c = 0; c < idx.size(); ++c) s.F(Eigen::Index(c / 3), Eigen::Index(c % 3)) = int(idx[c]);
    }
    bool allNormals = true, anyTarget = false;
    for (const tinygltf::Mesh& mesh : model_.meshes) {
      s.targetsPerMesh.push_back(int(mesh.primitives.at(0).targets.size()));
      for (const auto& target : mesh.primitives[0].targets) anyTarget = true, allNormals = allNormals && target.count("NORMAL");
    }
    s.normalTargets = anyTarget && allNormals;
    std::set<double> keys;
    for (const tinygltf::Animation& anim : model_.animations)
      for (const tinygltf::AnimationChannel& ch : anim.channels) {
        const std::vector<double> times = read(anim.samplers.at(size_t(ch.sampler)).input);
        s.duration = std::max(s.duration, times.back());
        if (ch.target_path != "weights") continue;
        s.weightKeys.push_back(int(times.size()));
        keys.insert(times.begin(), times.end());
      }
    s.keyTimes.assign(keys.begin(), keys.end());
  }

  std::string path_;
  tinygltf::Model model_;
  GltfSummary summary_;
};

}  // namespace trj::test
