#include "trj/io/gltf.hpp"

#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <ostream>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/io/little_endian.hpp"
#include "trj/geometry/operators.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {

constexpr uint32_t kGlbMagic = 0x46546C67;   // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
constexpr int kByte = 5120, kUByte = 5121, kShort = 5122, kUShort = 5123, kUInt = 5125,
              kFloat = 5126;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr int kTriangles = 4;
constexpr uint64_t kMaxGlbBytes = 0xFFFFFFFFull;  // the header's length is a uint32
constexpr size_t kCopyBlock = size_t(1) << 20;

using namespace little_endian;

uint64_t pad4(uint64_t n) { return (n + 3) & ~uint64_t(3); }
bool isFloat32(double v) { return std::isfinite(v) && std::fabs(v) <= double(FLT_MAX); }

std::atomic<int> gTemporaryCounter{0};

// Consecutive frame ranges [first, last], neighbours sharing their boundary frame.
struct FrameChunk {
  int first, last;
  int count() const { return last - first + 1; }
};
std::vector<FrameChunk> frameChunks(int frames, int targetsPerMesh) {
  if (frames <= 1) return {{0, 0}};
  const int64_t span = int64_t(targetsPerMesh) - 1;
  std::vector<FrameChunk> chunks;
  for (int64_t s = 0; s < frames - 1; s += span)
    chunks.push_back({int(s), int(std::min<int64_t>(s + span, frames - 1))});
  return chunks;
}

// Rough JSON + weights bytes a frame adds, for the 4 GiB check before finish().
uint64_t overheadPerFrame(const GltfOptions& o) {
  return 1024 + 4 * uint64_t(std::min(o.targetsPerMesh, 1 << 20) + 1);
}

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

ojson floats(const float* v, int n) {
  ojson a = ojson::array();
  for (int i = 0; i < n; ++i) a.push_back(double(v[i]));  // exact: double holds every float
  return a;
}

}  // namespace

// ------------------------------------------------------------------------------------
// Writer

struct GltfAnimationWriter::Impl {
  std::string path, tmpPath;
  GltfOptions opt;
  double fps = 30;
  int expected = 0;
  int nv = 0, nf = 0;
  Faces F;
  int indexType = kUShort;
  std::vector<unsigned char> indexBytes;
  std::vector<unsigned char> baseBytes;  // positions then normals, float32 LE
  std::vector<float> basePos, baseNrm;   // 3 #V each
  float baseMin[3], baseMax[3];
  uint64_t frameBytes = 0;
  std::vector<std::array<float, 6>> bounds;  // per frame: displacement min xyz, max xyz
  std::vector<unsigned char> buf;
  std::FILE* tmp = nullptr;
  enum class State { open, failed, finished } state = State::open;

  ~Impl() { discardTemporary(); }
  void discardTemporary() {
    if (tmp) std::fclose(tmp);
    tmp = nullptr;
    if (!tmpPath.empty()) {
      std::error_code ec;
      fs::remove(tmpPath, ec);
    }
  }
  uint64_t staticBytes() const { return 64 * 1024 + indexBytes.size() + baseBytes.size(); }
  [[noreturn]] void ioFailure(const std::string& what) {
    std::string msg = path + ": " + what + " (temporary " + tmpPath + "): " + std::strerror(errno);
    state = State::failed;
    discardTemporary();
    throw RuntimeFailure(msg);
  }
  std::string buildJson(const std::vector<FrameChunk>& chunks, const std::vector<float>& times,
                        const std::vector<float>& visibility, uint64_t& binBytes,
                        uint64_t& weightsBytes) const;
  void writeGlb(std::ostream& out, const std::string& jsonText,
                const std::vector<FrameChunk>& chunks, const std::vector<float>& times,
                const std::vector<float>& visibility, uint64_t binBytes,
                uint64_t weightsBytes) const;
};

GltfAnimationWriter::GltfAnimationWriter(std::string path, const Mesh& rest, int expectedFrames,
                                         double fps, GltfOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = std::move(path);
  m.opt = std::move(options);
  m.fps = fps;
  m.expected = expectedFrames;
  const std::string& where = m.path;
  if (!std::isfinite(fps) || fps < 1e-3 || fps > 1e6)
    throw InputError(where, "frame rate " + std::to_string(fps) + " fps is outside [0.001, 1e6]");
  if (expectedFrames < 0)
    throw InputError(where, "negative expected frame count " + std::to_string(expectedFrames));
  if (m.opt.targetsPerMesh < 2)
    throw InputError(where, "targetsPerMesh is " + std::to_string(m.opt.targetsPerMesh) +
                                ", it must be at least 2");
  try {
    (void)ojson(m.opt.name).dump();
  } catch (const ojson::exception&) {
    throw InputError(where, "the animation name is not valid UTF-8");
  }
  m.nv = rest.numVertices();
  m.nf = rest.numFaces();
  if (m.nv < 1 || m.nf < 1)
    throw InputError(where, "the mesh has " + std::to_string(m.nv) + " vertices and " +
                                std::to_string(m.nf) + " faces; a glTF mesh needs both");
  for (int f = 0; f < m.nf; ++f)
    for (int c = 0; c < 3; ++c)
      if (rest.F(f, c) < 0 || rest.F(f, c) >= m.nv)
        throw InputError(where, "face " + std::to_string(f) + " has vertex index " +
                                    std::to_string(rest.F(f, c)) + ", the mesh has " +
                                    std::to_string(m.nv) + " vertices");
  m.F = rest.F;

  m.basePos.resize(3 * size_t(m.nv));
  m.baseNrm.resize(3 * size_t(m.nv));
  for (int c = 0; c < 3; ++c) m.baseMin[c] = FLT_MAX, m.baseMax[c] = -FLT_MAX;
  for (int i = 0; i < m.nv; ++i)
    for (int c = 0; c < 3; ++c) {
      double v = rest.V(i, c);
      if (!isFloat32(v))
        throw InputError(where, "rest mesh, vertex " + std::to_string(i) +
                                    ": coordinate is not a finite float32 value");
      float x = float(v);
      m.basePos[3 * size_t(i) + c] = x;
      m.baseMin[c] = std::min(m.baseMin[c], x);
      m.baseMax[c] = std::max(m.baseMax[c], x);
    }
  auto N = vertexNormals(rest.V, rest.F);
  for (int i = 0; i < m.nv; ++i) {
    bool ok = N.row(i).allFinite() && N.row(i).norm() > 0.5;
    for (int c = 0; c < 3; ++c)
      m.baseNrm[3 * size_t(i) + c] = ok ? float(N(i, c)) : (c == 1 ? 1.0f : 0.0f);
  }

  // 65535 is the primitive-restart value, which glTF indices must not contain.
  m.indexType = m.nv <= 65535 ? kUShort : kUInt;
  const size_t isz = m.indexType == kUShort ? 2 : 4;
  m.indexBytes.assign(size_t(m.nf) * 3 * isz, 0);
  for (int f = 0; f < m.nf; ++f)
    for (int c = 0; c < 3; ++c) {
      unsigned char* p = m.indexBytes.data() + (size_t(f) * 3 + c) * isz;
      if (isz == 2)
        storeU16(p, uint32_t(rest.F(f, c)));
      else
        storeU32(p, uint32_t(rest.F(f, c)));
    }
  m.baseBytes.resize(24 * size_t(m.nv));
  for (size_t k = 0; k < m.basePos.size(); ++k) {
    storeF32(m.baseBytes.data() + 4 * k, m.basePos[k]);
    storeF32(m.baseBytes.data() + 12 * size_t(m.nv) + 4 * k, m.baseNrm[k]);
  }

  m.frameBytes = uint64_t(m.nv) * 12 * (m.opt.morphNormals ? 2 : 1);
  const uint64_t estimate =
      m.staticBytes() + uint64_t(expectedFrames) * (m.frameBytes + overheadPerFrame(m.opt));
  if (estimate > kMaxGlbBytes)
    throw InputError(where, std::to_string(expectedFrames) + " frames of " + std::to_string(m.nv) +
                                " vertices need about " + std::to_string(estimate >> 20) +
                                " MiB, more than the 4 GiB a .glb can hold; export fewer frames");
  if (expectedFrames > 0) m.bounds.reserve(size_t(expectedFrames));
  m.buf.resize(size_t(m.frameBytes));

  fs::path target(m.path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw RuntimeFailure(m.path + ": cannot create folder: " + ec.message());
  }
  m.tmpPath = m.path + ".frames-" + std::to_string(::getpid()) + "-" +
              std::to_string(gTemporaryCounter++) + ".tmp";
  m.tmp = std::fopen(m.tmpPath.c_str(), "wb");
  if (!m.tmp) {
    std::string msg =
        m.path + ": cannot create the temporary file " + m.tmpPath + ": " + std::strerror(errno);
    m.tmpPath.clear();
    throw RuntimeFailure(msg);
  }
}

GltfAnimationWriter::~GltfAnimationWriter() = default;
GltfAnimationWriter::GltfAnimationWriter(GltfAnimationWriter&&) noexcept = default;
GltfAnimationWriter& GltfAnimationWriter::operator=(GltfAnimationWriter&&) noexcept = default;

int GltfAnimationWriter::frames() const { return impl_ ? int(impl_->bounds.size()) : 0; }
const std::string& GltfAnimationWriter::path() const {
  TRJ_ASSERT(impl_, "GltfAnimationWriter used after move");
  return impl_->path;
}

void GltfAnimationWriter::addFrame(const Vertices& V) {
  TRJ_ASSERT(impl_, "GltfAnimationWriter used after move");
  Impl& m = *impl_;
  const int k = int(m.bounds.size());
  if (m.state != Impl::State::open)
    throw RuntimeFailure(m.path + ": addFrame() after finish() or after a write failure");
  if (V.rows() != m.nv)
    throw InputError(m.path, "frame " + std::to_string(k) + " has " + std::to_string(V.rows()) +
                                 " vertices, the rest mesh has " + std::to_string(m.nv));
  if (m.expected > 0 && k >= m.expected)
    throw RuntimeFailure(m.path + ": frame " + std::to_string(k) + " is beyond the " +
                         std::to_string(m.expected) + " frames announced");
  if (m.staticBytes() + uint64_t(k + 1) * (m.frameBytes + overheadPerFrame(m.opt)) > kMaxGlbBytes)
    throw InputError(m.path, "frame " + std::to_string(k) +
                                 " would make the file larger than the 4 GiB a .glb can hold");

  std::array<float, 6> box = {FLT_MAX, FLT_MAX, FLT_MAX, -FLT_MAX, -FLT_MAX, -FLT_MAX};
  unsigned char* out = m.buf.data();
  for (int i = 0; i < m.nv; ++i)
    for (int c = 0; c < 3; ++c) {
      const double v = V(i, c);
      // The displacement of the two float32 values, rounded once: base + target then
      // reproduces float(v) to the rounding of that sum.
      const double d = isFloat32(v) ? double(float(v)) - double(m.basePos[3 * size_t(i) + c]) : NAN;
      if (!isFloat32(d))
        throw InputError(m.path,
                         "frame " + std::to_string(k) + ", vertex " + std::to_string(i) +
                             ": coordinate " + std::to_string(v) +
                             " is not a finite float32 value (or too far from the rest pose)");
      const float df = float(d);
      box[size_t(c)] = std::min(box[size_t(c)], df);
      box[size_t(c) + 3] = std::max(box[size_t(c) + 3], df);
      storeF32(out + 4 * (3 * size_t(i) + c), df);
    }
  if (m.opt.morphNormals) {
    auto N = vertexNormals(V, m.F);
    unsigned char* no = out + 12 * size_t(m.nv);
    for (int i = 0; i < m.nv; ++i) {
      const bool ok = N.row(i).allFinite() && N.row(i).norm() > 0.5;
      for (int c = 0; c < 3; ++c) {
        const float b = m.baseNrm[3 * size_t(i) + c];
        storeF32(no + 4 * (3 * size_t(i) + c),
                 ok ? float(double(float(N(i, c))) - double(b)) : 0.0f);
      }
    }
  }
  if (std::fwrite(m.buf.data(), 1, m.buf.size(), m.tmp) != m.buf.size())
    m.ioFailure("cannot write frame " + std::to_string(k));
  m.bounds.push_back(box);
}

std::string GltfAnimationWriter::Impl::buildJson(const std::vector<FrameChunk>& chunks,
                                                 const std::vector<float>& times,
                                                 const std::vector<float>& visibility,
                                                 uint64_t& binBytes, uint64_t& weightsBytes) const {
  const int T = int(bounds.size());
  const bool animated = T > 1;
  const bool several = chunks.size() > 1;
  ojson accessors = ojson::array(), views = ojson::array(), meshes = ojson::array(),
        nodes = ojson::array(), samplers = ojson::array(), channels = ojson::array();

  uint64_t offset = 0;
  auto addView = [&](uint64_t length, int stride, int target) {
    ojson v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
    if (stride > 0) v["byteStride"] = stride;
    if (target > 0) v["target"] = target;
    views.push_back(v);
    offset = pad4(offset + length);
    return int(views.size()) - 1;
  };
  auto addAccessor = [&](int view, uint64_t byteOffset, int componentType, int64_t count,
                         const char* type, const float* mn = nullptr, const float* mx = nullptr,
                         int comps = 0) {
    ojson a = {{"bufferView", view},
               {"byteOffset", byteOffset},
               {"componentType", componentType},
               {"count", count},
               {"type", type}};
    if (mn) a["min"] = floats(mn, comps), a["max"] = floats(mx, comps);
    accessors.push_back(a);
    return int(accessors.size()) - 1;
  };

  // The BIN chunk in order: indices, rest attributes, key times, weights, visibility
  // keys, then the frames (streamed from the temporary file, so they come last).
  const int vIndex = addView(indexBytes.size(), 0, kElementArrayBuffer);
  const int vBase = addView(baseBytes.size(), 12, kArrayBuffer);
  int vTimes = -1, vWeights = -1, vVisibility = -1;
  weightsBytes = 0;
  if (animated) {
    for (const auto& c : chunks) weightsBytes += 4 * uint64_t(c.count()) * uint64_t(c.count());
    vTimes = addView(4 * times.size(), 0, 0);
    vWeights = addView(weightsBytes, 0, 0);
    if (several) vVisibility = addView(4 * visibility.size(), 0, 0);
  }
  const int vFrames = addView(uint64_t(T) * frameBytes, 12, kArrayBuffer);
  binBytes = offset;

  const int aIndices = addAccessor(vIndex, 0, indexType, int64_t(nf) * 3, "SCALAR");
  std::vector<int> aTargetPos(static_cast<size_t>(T)), aTargetNrm(static_cast<size_t>(T), -1);
  for (int k = 0; k < T; ++k) {
    const uint64_t at = uint64_t(k) * frameBytes;
    aTargetPos[size_t(k)] = addAccessor(vFrames, at, kFloat, nv, "VEC3", bounds[size_t(k)].data(),
                                        bounds[size_t(k)].data() + 3, 3);
    if (opt.morphNormals)
      aTargetNrm[size_t(k)] = addAccessor(vFrames, at + 12 * uint64_t(nv), kFloat, nv, "VEC3");
  }

  ojson root = {{"name", opt.name}, {"children", ojson::array()}};
  nodes.push_back(root);
  uint64_t weightsAt = 0, visibilityAt = 0;
  for (size_t ci = 0; ci < chunks.size(); ++ci) {
    const FrameChunk& ch = chunks[ci];
    const std::string name =
        opt.name + " frames " + std::to_string(ch.first) + "-" + std::to_string(ch.last);
    // Accessors of their own that alias the rest-pose bytes (see the header).
    ojson attributes = {
        {"POSITION", addAccessor(vBase, 0, kFloat, nv, "VEC3", baseMin, baseMax, 3)},
        {"NORMAL", addAccessor(vBase, 12 * uint64_t(nv), kFloat, nv, "VEC3")}};
    ojson targets = ojson::array(), weights = ojson::array(), names = ojson::array();
    for (int k = ch.first; k <= ch.last; ++k) {
      ojson t = {{"POSITION", aTargetPos[size_t(k)]}};
      if (opt.morphNormals) t["NORMAL"] = aTargetNrm[size_t(k)];
      targets.push_back(t);
      weights.push_back(k == ch.first ? 1.0 : 0.0);
      names.push_back("frame " + std::to_string(k));
    }
    ojson primitive = {{"attributes", attributes},
                       {"indices", aIndices},
                       {"material", 0},
                       {"mode", kTriangles},
                       {"targets", targets}};
    meshes.push_back({{"name", name},
                      {"primitives", ojson::array({primitive})},
                      {"weights", weights},
                      {"extras", {{"targetNames", names}}}});
    ojson node = {{"name", name}, {"mesh", int(ci)}};
    if (ci > 0) node["scale"] = {0.0, 0.0, 0.0};
    const int nodeIndex = int(nodes.size());
    nodes.push_back(node);
    nodes[0]["children"].push_back(nodeIndex);
    if (!animated) continue;

    const int n = ch.count();
    const float* t = times.data() + ch.first;
    const int input =
        addAccessor(vTimes, 4 * uint64_t(ch.first), kFloat, n, "SCALAR", t, t + n - 1, 1);
    const int output = addAccessor(vWeights, weightsAt, kFloat, int64_t(n) * n, "SCALAR");
    weightsAt += 4 * uint64_t(n) * uint64_t(n);
    samplers.push_back({{"input", input}, {"interpolation", "LINEAR"}, {"output", output}});
    channels.push_back({{"sampler", int(samplers.size()) - 1},
                        {"target", {{"node", nodeIndex}, {"path", "weights"}}}});
    if (!several) continue;
    // Visibility keys of this chunk, laid out by finish(): times, then scales.
    const int keys = (ci == 0 || ci + 1 == chunks.size()) ? 2 : 3;
    const float* vt = visibility.data() + visibilityAt / 4;
    const int vin =
        addAccessor(vVisibility, visibilityAt, kFloat, keys, "SCALAR", vt, vt + keys - 1, 1);
    const int vout =
        addAccessor(vVisibility, visibilityAt + 4 * uint64_t(keys), kFloat, keys, "VEC3");
    visibilityAt += 16 * uint64_t(keys);
    samplers.push_back({{"input", vin}, {"interpolation", "STEP"}, {"output", vout}});
    channels.push_back({{"sampler", int(samplers.size()) - 1},
                        {"target", {{"node", nodeIndex}, {"path", "scale"}}}});
  }
  TRJ_ASSERT(visibilityAt == 4 * visibility.size(), "visibility layout");

  ojson j;
  j["asset"] = {{"version", "2.0"}, {"generator", "trj"}};
  j["scene"] = 0;
  j["scenes"] = ojson::array({{{"name", opt.name}, {"nodes", ojson::array({0})}}});
  j["nodes"] = nodes;
  j["meshes"] = meshes;
  j["materials"] = ojson::array({{{"name", "trj surface"},
                                  {"pbrMetallicRoughness",
                                   {{"baseColorFactor", {0.8, 0.8, 0.8, 1.0}},
                                    {"metallicFactor", 0.0},
                                    {"roughnessFactor", 0.6}}}}});
  if (animated)
    j["animations"] =
        ojson::array({{{"name", opt.name}, {"samplers", samplers}, {"channels", channels}}});
  j["accessors"] = accessors;
  j["bufferViews"] = views;
  j["buffers"] = ojson::array({{{"byteLength", binBytes}}});
  return j.dump();
}

void GltfAnimationWriter::Impl::writeGlb(std::ostream& out, const std::string& jsonText,
                                         const std::vector<FrameChunk>& chunks,
                                         const std::vector<float>& times,
                                         const std::vector<float>& visibility, uint64_t binBytes,
                                         uint64_t weightsBytes) const {
  const uint64_t jsonBytes = pad4(jsonText.size());
  const uint64_t total = 12 + 8 + jsonBytes + 8 + binBytes;
  unsigned char head[20];
  storeU32(head, kGlbMagic);
  storeU32(head + 4, 2);
  storeU32(head + 8, uint32_t(total));
  storeU32(head + 12, uint32_t(jsonBytes));
  storeU32(head + 16, kChunkJson);
  out.write(reinterpret_cast<const char*>(head), 20);
  out.write(jsonText.data(), std::streamsize(jsonText.size()));
  out.write("   ", std::streamsize(jsonBytes - jsonText.size()));
  storeU32(head, uint32_t(binBytes));
  storeU32(head + 4, kChunkBin);
  out.write(reinterpret_cast<const char*>(head), 8);

  uint64_t written = 0;
  auto put = [&](const void* data, uint64_t n) {
    out.write(static_cast<const char*>(data), std::streamsize(n));
    written += n;
  };
  auto align = [&]() {
    static const char zeros[4] = {0, 0, 0, 0};
    put(zeros, pad4(written) - written);
  };
  put(indexBytes.data(), indexBytes.size());
  align();
  put(baseBytes.data(), baseBytes.size());
  if (bounds.size() > 1) {
    std::vector<unsigned char> row(4 * std::max(times.size(), visibility.size()));
    for (size_t k = 0; k < times.size(); ++k) storeF32(row.data() + 4 * k, times[k]);
    put(row.data(), 4 * times.size());
    // One-hot weights, one row of `n` floats per key: T x (targetsPerMesh + 1) floats
    // in all, written row by row so no T x T array is ever held.
    uint64_t w = 0;
    for (const auto& ch : chunks) {
      const size_t n = size_t(ch.count());
      std::fill(row.begin(), row.begin() + std::ptrdiff_t(4 * n), 0);
      for (size_t r = 0; r < n; ++r) {
        if (r > 0) storeF32(row.data() + 4 * (r - 1), 0.0f);
        storeF32(row.data() + 4 * r, 1.0f);
        put(row.data(), 4 * n);
        w += 4 * n;
      }
    }
    TRJ_ASSERT(w == weightsBytes, "weights layout");
    for (size_t k = 0; k < visibility.size(); ++k) storeF32(row.data() + 4 * k, visibility[k]);
    put(row.data(), 4 * visibility.size());
  }
  TRJ_ASSERT(written % 4 == 0, "BIN alignment");

  std::FILE* in = std::fopen(tmpPath.c_str(), "rb");
  if (!in)
    throw RuntimeFailure(path + ": cannot reopen the temporary file " + tmpPath + ": " +
                         std::strerror(errno));
  std::vector<char> block(kCopyBlock);
  uint64_t copied = 0;
  size_t got;
  while ((got = std::fread(block.data(), 1, block.size(), in)) > 0) {
    out.write(block.data(), std::streamsize(got));
    copied += got;
    if (!out) break;
  }
  const bool readError = std::ferror(in) != 0;
  std::fclose(in);
  if (readError || copied != uint64_t(bounds.size()) * frameBytes)
    throw RuntimeFailure(path + ": reading back the temporary file " + tmpPath + " failed (" +
                         std::to_string(copied) + " of " +
                         std::to_string(uint64_t(bounds.size()) * frameBytes) + " bytes)");
  written += copied;
  TRJ_ASSERT(written == binBytes, "BIN length");
}

void GltfAnimationWriter::finish() {
  TRJ_ASSERT(impl_, "GltfAnimationWriter used after move");
  Impl& m = *impl_;
  if (m.state != Impl::State::open)
    throw RuntimeFailure(m.path + ": finish() called twice or after a write failure");
  m.state = Impl::State::finished;
  struct Cleanup {
    Impl& m;
    ~Cleanup() { m.discardTemporary(); }
  } cleanup{m};

  const int T = int(m.bounds.size());
  if (T == 0) throw InputError(m.path, "no frames to write");
  if (m.expected > 0 && T != m.expected)
    throw RuntimeFailure(m.path + ": " + std::to_string(T) + " frames were added but " +
                         std::to_string(m.expected) + " were announced");
  std::FILE* f = m.tmp;
  m.tmp = nullptr;
  const bool flushed = std::fflush(f) == 0;
  if (std::fclose(f) != 0 || !flushed) m.ioFailure("cannot write the frames");

  std::vector<float> times(static_cast<size_t>(T));
  for (int k = 0; k < T; ++k) {
    times[size_t(k)] = float(double(k) / m.fps);
    if (k > 0 && !(times[size_t(k)] > times[size_t(k) - 1]))
      throw InputError(m.path, "frame times at " + std::to_string(m.fps) +
                                   " fps are not distinct as float32 seconds");
  }
  const std::vector<FrameChunk> chunks = frameChunks(T, m.opt.targetsPerMesh);
  // Visibility of chunk c: scale 1 from its first frame's time until the next chunk's
  // first frame, 0 otherwise (STEP). Per chunk: the key times, then the VEC3 scales.
  std::vector<float> visibility;
  if (chunks.size() > 1)
    for (size_t c = 0; c < chunks.size(); ++c) {
      const float start = times[size_t(chunks[c].first)], end = times[size_t(chunks[c].last)];
      std::vector<std::pair<float, float>> keys;
      if (c == 0)
        keys = {{0.0f, 1.0f}, {end, 0.0f}};
      else if (c + 1 == chunks.size())
        keys = {{0.0f, 0.0f}, {start, 1.0f}};
      else
        keys = {{0.0f, 0.0f}, {start, 1.0f}, {end, 0.0f}};
      for (auto& k : keys) visibility.push_back(k.first);
      for (auto& k : keys) visibility.insert(visibility.end(), {k.second, k.second, k.second});
    }

  uint64_t binBytes = 0, weightsBytes = 0;
  const std::string text = m.buildJson(chunks, times, visibility, binBytes, weightsBytes);
  const uint64_t total = 12 + 8 + pad4(text.size()) + 8 + binBytes;
  if (total > kMaxGlbBytes)
    throw InputError(m.path, "the animation needs " + std::to_string(total >> 20) +
                                 " MiB, more than the 4 GiB a .glb can hold; export fewer frames");
  writeFileAtomic(m.path, [&](std::ostream& out) {
    m.writeGlb(out, text, chunks, times, visibility, binBytes, weightsBytes);
  });
}

void writeGltfAnimation(const std::string& path, const Mesh& mesh,
                        const std::vector<Vertices>& frames, double fps,
                        const GltfOptions& options) {
  if (frames.size() > size_t(std::numeric_limits<int>::max()))
    throw InputError(path, "too many frames");
  GltfAnimationWriter writer(path, mesh, int(frames.size()), fps, options);
  for (const Vertices& V : frames) writer.addFrame(V);
  writer.finish();
}

// ------------------------------------------------------------------------------------
// Reader and validator

namespace {

int componentSize(int type) {
  switch (type) {
    case kByte:
    case kUByte:
      return 1;
    case kShort:
    case kUShort:
      return 2;
    case kUInt:
    case kFloat:
      return 4;
    default:
      return 0;
  }
}
int componentCount(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4" || type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  return 0;
}

struct AccessorInfo {
  uint64_t start = 0;   // byte offset of element 0 in the BIN chunk
  uint64_t stride = 0;  // bytes between elements
  int componentType = 0, comps = 0;
  int64_t count = 0;
  std::string type;
};

struct SamplerInfo {
  int input = -1, output = -1;
  std::string interpolation;
};
struct ChannelInfo {
  int sampler = -1, node = -1;
  std::string path;
};

}  // namespace

struct GlbAnimation::Impl {
  std::string path;
  std::string bytes;
  const unsigned char* bin = nullptr;
  uint64_t binLength = 0;
  json j;
  GltfSummary summary;
  std::vector<AccessorInfo> accessors;
  std::vector<std::vector<SamplerInfo>> samplers;  // per animation
  std::vector<std::vector<ChannelInfo>> channels;  // per animation
  std::vector<int> meshTargets;                    // per mesh
  std::vector<int> roots;                          // of the displayed scene

  [[noreturn]] void fail(const std::string& what) const { throw InputError(path, what); }

  const json& member(const json& obj, const char* key, const std::string& where) const {
    auto it = obj.find(key);
    if (it == obj.end()) fail(where + ": missing '" + key + "'");
    return *it;
  }
  int64_t integer(const json& v, const std::string& where, int64_t lo, int64_t hi) const {
    if (!v.is_number_integer() && !v.is_number_unsigned()) fail(where + ": expected an integer");
    if (v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(std::numeric_limits<int64_t>::max()))
      fail(where + ": integer out of range");
    int64_t x = v.get<int64_t>();
    if (x < lo || x > hi)
      fail(where + " is " + std::to_string(x) + ", expected " + std::to_string(lo) + ".." +
           std::to_string(hi));
    return x;
  }
  int64_t optInteger(const json& obj, const char* key, int64_t def, const std::string& where,
                     int64_t lo, int64_t hi) const {
    auto it = obj.find(key);
    return it == obj.end() ? def : integer(*it, where + "." + key, lo, hi);
  }
  const json& array(const char* key) const {
    static const json empty = json::array();
    auto it = j.find(key);
    if (it == j.end()) return empty;
    if (!it->is_array()) fail(std::string("'") + key + "' is not an array");
    return *it;
  }
  std::vector<double> numbers(const json& v, size_t n, const std::string& where) const {
    if (!v.is_array() || v.size() != n)
      fail(where + ": expected an array of " + std::to_string(n) + " numbers");
    std::vector<double> out;
    for (const auto& x : v) {
      if (!x.is_number()) fail(where + ": expected numbers");
      out.push_back(x.get<double>());
      if (!std::isfinite(out.back())) fail(where + ": non-finite number");
    }
    return out;
  }

  double component(const AccessorInfo& a, int64_t e, int c) const {
    const unsigned char* p =
        bin + a.start + uint64_t(e) * a.stride + uint64_t(c) * componentSize(a.componentType);
    switch (a.componentType) {
      case kByte:
        return double(int8_t(p[0]));
      case kUByte:
        return double(p[0]);
      case kShort:
        return double(int16_t(uint16_t(p[0] | p[1] << 8)));
      case kUShort:
        return double(uint16_t(p[0] | p[1] << 8));
      case kUInt:
        return double(loadU32(p));
      default:
        return double(loadF32(p));
    }
  }
  std::vector<double> read(int index) const {
    const AccessorInfo& a = accessors[size_t(index)];
    std::vector<double> out(size_t(a.count) * size_t(a.comps));
    for (int64_t e = 0; e < a.count; ++e)
      for (int c = 0; c < a.comps; ++c)
        out[size_t(e) * size_t(a.comps) + size_t(c)] = component(a, e, c);
    return out;
  }
  // An accessor index in `obj[key]`, checked to exist and to be of `type` / float.
  int accessorRef(const json& obj, const char* key, const std::string& where, const char* type,
                  bool needFloat) const {
    int idx =
        int(integer(member(obj, key, where), where + "." + key, 0, int64_t(accessors.size()) - 1));
    const AccessorInfo& a = accessors[size_t(idx)];
    if (type && a.type != type)
      fail(where + "." + key + ": accessor " + std::to_string(idx) + " is " + a.type +
           ", expected " + type);
    if (needFloat && a.componentType != kFloat)
      fail(where + "." + key + ": accessor " + std::to_string(idx) +
           " must be FLOAT (not supported otherwise)");
    return idx;
  }
  void requireBounds(int idx, const std::string& where) const {
    const json& a = j["accessors"][size_t(idx)];
    if (!a.contains("min") || !a.contains("max"))
      fail(where + ": accessor " + std::to_string(idx) + " must define min and max");
  }
  void requireVertexAlignment(int idx, const std::string& where) const {
    const AccessorInfo& a = accessors[size_t(idx)];
    if (a.start % 4 != 0 || a.stride % 4 != 0)
      fail(where + ": vertex attribute accessor " + std::to_string(idx) + " is not 4-byte aligned");
  }

  void parseContainer();
  void validate();
  void validateAccessors();
  void validateMeshes();
  void validateNodes();
  void validateAnimations();

  std::vector<double> sample(const SamplerInfo& s, double t, int width, bool rotation) const;
};

void GlbAnimation::Impl::parseContainer() {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const uint64_t size = bytes.size();
  summary.fileBytes = size;
  if (size < 20)
    fail("not a .glb file: " + std::to_string(size) + " bytes, shorter than the header");
  if (loadU32(p) != kGlbMagic) fail("not a .glb file: missing the \"glTF\" magic");
  if (loadU32(p + 4) != 2) fail("GLB version " + std::to_string(loadU32(p + 4)) + " is not 2");
  if (loadU32(p + 8) != size)
    fail("header length " + std::to_string(loadU32(p + 8)) + " differs from the file size " +
         std::to_string(size));
  uint64_t at = 12;
  int index = 0;
  while (at < size) {
    if (size - at < 8) fail("truncated chunk header at byte " + std::to_string(at));
    const uint64_t length = loadU32(p + at);
    const uint32_t type = loadU32(p + at + 4);
    if (length % 4 != 0)
      fail("chunk " + std::to_string(index) + " length " + std::to_string(length) +
           " is not a multiple of 4");
    if (length > size - at - 8)
      fail("chunk " + std::to_string(index) + " runs past the end of the file");
    const unsigned char* data = p + at + 8;
    if (index == 0) {
      if (type != kChunkJson) fail("the first chunk is not JSON");
      summary.jsonBytes = length;
      try {
        j = json::parse(data, data + length);
      } catch (const json::exception& e) {
        fail(std::string("invalid JSON chunk: ") + e.what());
      }
      if (!j.is_object()) fail("the JSON chunk is not an object");
    } else if (index == 1 && type == kChunkBin) {
      bin = data;
      binLength = length;
      summary.binBytes = length;
    } else if (type == kChunkJson || type == kChunkBin) {
      fail("chunk " + std::to_string(index) + ": a second JSON or BIN chunk");
    }
    at += 8 + length;
    ++index;
  }
  if (index == 0) fail("no JSON chunk");
}

void GlbAnimation::Impl::validate() {
  const json& asset = member(j, "asset", "glTF");
  if (!asset.is_object()) fail("'asset' is not an object");
  const json& version = member(asset, "version", "asset");
  if (!version.is_string()) fail("asset.version is not a string");
  summary.version = version.get<std::string>();
  if (summary.version != "2.0")
    fail("asset.version is \"" + summary.version + "\", expected \"2.0\"");
  if (asset.contains("generator") && asset["generator"].is_string())
    summary.generator = asset["generator"].get<std::string>();

  const json& buffers = array("buffers");
  if (buffers.size() > 1) fail("several buffers are not supported");
  uint64_t bufferLength = 0;
  if (!buffers.empty()) {
    const json& b = buffers[0];
    if (b.contains("uri")) fail("buffers[0] has a uri: external buffers are not supported");
    if (!bin) fail("buffers[0] refers to the BIN chunk, but the file has none");
    bufferLength = uint64_t(integer(member(b, "byteLength", "buffers[0]"), "buffers[0].byteLength",
                                    1, int64_t(binLength)));
    if (binLength - bufferLength > 3)
      fail("buffers[0].byteLength " + std::to_string(bufferLength) +
           " is more than 3 bytes short of the BIN chunk (" + std::to_string(binLength) + ")");
  }
  const json& views = array("bufferViews");
  summary.numBufferViews = int(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    const std::string w = "bufferViews[" + std::to_string(v) + "]";
    const json& bv = views[v];
    integer(member(bv, "buffer", w), w + ".buffer", 0, int64_t(buffers.size()) - 1);
    const uint64_t off = uint64_t(optInteger(bv, "byteOffset", 0, w, 0, int64_t(bufferLength)));
    const uint64_t len =
        uint64_t(integer(member(bv, "byteLength", w), w + ".byteLength", 1, int64_t(bufferLength)));
    if (off + len > bufferLength) fail(w + " runs past the end of its buffer");
    int64_t stride = optInteger(bv, "byteStride", 0, w, 4, 252);
    if (bv.contains("byteStride") && stride % 4 != 0)
      fail(w + ".byteStride is not a multiple of 4");
    int64_t target = optInteger(bv, "target", kArrayBuffer, w, 0, 1 << 30);
    if (target != kArrayBuffer && target != kElementArrayBuffer)
      fail(w + ".target " + std::to_string(target) + " is unknown");
  }
  validateAccessors();
  validateMeshes();
  validateNodes();
  validateAnimations();
}

void GlbAnimation::Impl::validateAccessors() {
  const json& list = array("accessors");
  const json& views = array("bufferViews");
  summary.numAccessors = int(list.size());
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string w = "accessors[" + std::to_string(i) + "]";
    const json& a = list[i];
    if (a.contains("sparse")) fail(w + ": sparse accessors are not supported");
    if (!a.contains("bufferView")) fail(w + ": accessors without a bufferView are not supported");
    if (a.contains("normalized") && !(a["normalized"].is_boolean() && !a["normalized"].get<bool>()))
      fail(w + ": normalized accessors are not supported");
    AccessorInfo info;
    const int view = int(integer(a["bufferView"], w + ".bufferView", 0, int64_t(views.size()) - 1));
    info.componentType =
        int(integer(member(a, "componentType", w), w + ".componentType", 0, 1 << 30));
    const int csize = componentSize(info.componentType);
    if (csize == 0)
      fail(w + ".componentType " + std::to_string(info.componentType) + " is unknown");
    const json& type = member(a, "type", w);
    info.type = type.is_string() ? type.get<std::string>() : "";
    info.comps = componentCount(info.type);
    if (info.comps == 0) fail(w + ".type is not one of SCALAR, VEC2..4, MAT2..4");
    if (info.type.rfind("MAT", 0) == 0 && csize != 4)
      fail(w + ": matrices of 1- or 2-byte components are not supported");
    info.count =
        integer(member(a, "count", w), w + ".count", 1, std::numeric_limits<int32_t>::max());
    const json& bv = views[size_t(view)];
    const uint64_t viewOffset = uint64_t(optInteger(bv, "byteOffset", 0, "", 0, 1ll << 40));
    const uint64_t viewLength = uint64_t(bv["byteLength"].get<int64_t>());
    const uint64_t off = uint64_t(optInteger(a, "byteOffset", 0, w, 0, 1ll << 40));
    if (off % uint64_t(csize) != 0 || (viewOffset + off) % uint64_t(csize) != 0)
      fail(w + ": byte offset is not a multiple of the component size " + std::to_string(csize));
    const uint64_t element = uint64_t(csize) * uint64_t(info.comps);
    info.stride = bv.contains("byteStride") ? uint64_t(bv["byteStride"].get<int64_t>()) : element;
    if (info.stride < element) fail(w + ": the bufferView's byteStride is smaller than an element");
    if (off + info.stride * uint64_t(info.count - 1) + element > viewLength)
      fail(w + ": " + std::to_string(info.count) + " elements do not fit in bufferView " +
           std::to_string(view) + " (" + std::to_string(viewLength) + " bytes from offset " +
           std::to_string(off) + ")");
    info.start = viewOffset + off;
    accessors.push_back(info);

    // Data checks: finite floats, declared bounds equal to the data's.
    std::vector<double> mn(size_t(info.comps), INFINITY), mx(size_t(info.comps), -INFINITY);
    for (int64_t e = 0; e < info.count; ++e)
      for (int c = 0; c < info.comps; ++c) {
        double x = component(info, e, c);
        if (!std::isfinite(x)) fail(w + ": element " + std::to_string(e) + " is not finite");
        mn[size_t(c)] = std::min(mn[size_t(c)], x);
        mx[size_t(c)] = std::max(mx[size_t(c)], x);
      }
    for (const char* key : {"min", "max"}) {
      if (!a.contains(key)) continue;
      std::vector<double> declared = numbers(a[key], size_t(info.comps), w + "." + key);
      const std::vector<double>& actual = key[1] == 'i' ? mn : mx;
      for (int c = 0; c < info.comps; ++c)
        if (declared[size_t(c)] != actual[size_t(c)])
          fail(w + "." + key + "[" + std::to_string(c) + "] is " +
               std::to_string(declared[size_t(c)]) + " but the data's is " +
               std::to_string(actual[size_t(c)]));
    }
  }
}

void GlbAnimation::Impl::validateMeshes() {
  const json& meshes = array("meshes");
  summary.numMeshes = int(meshes.size());
  summary.normalTargets = true;
  bool anyTarget = false;
  for (size_t m = 0; m < meshes.size(); ++m) {
    const std::string w = "meshes[" + std::to_string(m) + "]";
    const json& prims = member(meshes[m], "primitives", w);
    if (!prims.is_array() || prims.empty()) fail(w + ".primitives must be a non-empty array");
    int targetCount = -1;
    for (size_t p = 0; p < prims.size(); ++p) {
      const std::string pw = w + ".primitives[" + std::to_string(p) + "]";
      const json& prim = prims[p];
      if (optInteger(prim, "mode", kTriangles, pw, 0, 6) != kTriangles)
        fail(pw + ": only triangles are supported");
      const json& attr = member(prim, "attributes", pw);
      if (!attr.is_object()) fail(pw + ".attributes is not an object");
      const int pos = accessorRef(attr, "POSITION", pw + ".attributes", "VEC3", true);
      requireBounds(pos, pw + ".attributes.POSITION");
      const int64_t nv = accessors[size_t(pos)].count;
      for (auto it = attr.begin(); it != attr.end(); ++it) {
        const int a = accessorRef(attr, it.key().c_str(), pw + ".attributes", nullptr, false);
        if (accessors[size_t(a)].count != nv)
          fail(pw + ".attributes." + it.key() + " has another vertex count than POSITION");
        requireVertexAlignment(a, pw + ".attributes." + it.key());
      }
      if (attr.contains("NORMAL")) accessorRef(attr, "NORMAL", pw + ".attributes", "VEC3", true);
      int64_t corners = nv;
      std::vector<double> idx;
      if (prim.contains("indices")) {
        const int ia = accessorRef(prim, "indices", pw, "SCALAR", false);
        const int ct = accessors[size_t(ia)].componentType;
        if (ct != kUByte && ct != kUShort && ct != kUInt)
          fail(pw + ".indices must be unsigned integers");
        const double restart = ct == kUByte ? 255.0 : ct == kUShort ? 65535.0 : 4294967295.0;
        idx = read(ia);
        for (double x : idx)
          if (x >= double(nv) || x == restart)
            fail(pw + ".indices: index " + std::to_string(int64_t(x)) +
                 " is out of range or the restart value");
        corners = int64_t(idx.size());
      }
      if (corners % 3 != 0)
        fail(pw + ": " + std::to_string(corners) + " corners is not a whole number of triangles");
      if (m == 0 && p == 0) {
        summary.numVertices = int(nv);
        summary.numFaces = int(corners / 3);
        summary.F.resize(corners / 3, 3);
        for (int64_t c = 0; c < corners; ++c)
          summary.F(c / 3, c % 3) = idx.empty() ? int(c) : int(idx[size_t(c)]);
      }
      int count = 0;
      if (prim.contains("targets")) {
        const json& targets = prim["targets"];
        if (!targets.is_array()) fail(pw + ".targets is not an array");
        count = int(targets.size());
        for (size_t t = 0; t < targets.size(); ++t) {
          const std::string tw = pw + ".targets[" + std::to_string(t) + "]";
          if (!targets[t].is_object() || targets[t].empty())
            fail(tw + " is not a non-empty object");
          for (auto it = targets[t].begin(); it != targets[t].end(); ++it) {
            const int a = accessorRef(targets[t], it.key().c_str(), tw, nullptr, false);
            if (accessors[size_t(a)].count != nv)
              fail(tw + "." + it.key() + " has " + std::to_string(accessors[size_t(a)].count) +
                   " vertices, the base has " + std::to_string(nv));
            requireVertexAlignment(a, tw + "." + it.key());
          }
          if (targets[t].contains("POSITION")) {
            requireBounds(accessorRef(targets[t], "POSITION", tw, "VEC3", true), tw + ".POSITION");
          }
          if (targets[t].contains("NORMAL"))
            accessorRef(targets[t], "NORMAL", tw, "VEC3", true);
          else
            summary.normalTargets = false;
          anyTarget = true;
        }
      }
      if (targetCount >= 0 && count != targetCount)
        fail(w + ": primitives have different numbers of morph targets");
      targetCount = count;
    }
    meshTargets.push_back(targetCount);
    summary.targetsPerMesh.push_back(targetCount);
    if (meshes[m].contains("weights"))
      numbers(meshes[m]["weights"], size_t(targetCount), w + ".weights");
    if (meshes[m].contains("extras") && meshes[m]["extras"].is_object() &&
        meshes[m]["extras"].contains("targetNames")) {
      const json& names = meshes[m]["extras"]["targetNames"];
      if (!names.is_array() || names.size() != size_t(targetCount))
        fail(w + ".extras.targetNames must have one name per target");
      for (const auto& n : names)
        if (!n.is_string()) fail(w + ".extras.targetNames must be strings");
    }
  }
  if (!anyTarget) summary.normalTargets = false;
}

void GlbAnimation::Impl::validateNodes() {
  const json& nodes = array("nodes");
  summary.numNodes = int(nodes.size());
  std::vector<int> parents(nodes.size(), -1);
  for (size_t n = 0; n < nodes.size(); ++n) {
    const std::string w = "nodes[" + std::to_string(n) + "]";
    const json& node = nodes[n];
    if (!node.is_object()) fail(w + " is not an object");
    if (node.contains("mesh")) {
      const int64_t m = integer(node["mesh"], w + ".mesh", 0, int64_t(meshTargets.size()) - 1);
      if (node.contains("weights"))
        numbers(node["weights"], size_t(meshTargets[size_t(m)]), w + ".weights");
    }
    if (node.contains("translation")) numbers(node["translation"], 3, w + ".translation");
    if (node.contains("rotation")) numbers(node["rotation"], 4, w + ".rotation");
    if (node.contains("scale")) numbers(node["scale"], 3, w + ".scale");
    if (node.contains("matrix")) numbers(node["matrix"], 16, w + ".matrix");
    if (node.contains("children")) {
      if (!node["children"].is_array()) fail(w + ".children is not an array");
      for (const auto& c : node["children"]) {
        const int64_t ci = integer(c, w + ".children", 0, int64_t(nodes.size()) - 1);
        if (parents[size_t(ci)] >= 0 || ci == int64_t(n))
          fail("node " + std::to_string(ci) + " has several parents or is its own child");
        parents[size_t(ci)] = int(n);
      }
    }
  }
  for (size_t n = 0; n < nodes.size(); ++n) {  // a cycle never reaches a root
    size_t steps = 0;
    for (int a = int(n); a >= 0; a = parents[size_t(a)])
      if (++steps > nodes.size())
        fail("the node hierarchy has a cycle through node " + std::to_string(n));
  }
  const json& scenes = array("scenes");
  for (size_t s = 0; s < scenes.size(); ++s) {
    const std::string w = "scenes[" + std::to_string(s) + "]";
    if (!scenes[s].contains("nodes")) continue;
    if (!scenes[s]["nodes"].is_array()) fail(w + ".nodes is not an array");
    for (const auto& r : scenes[s]["nodes"]) {
      const int64_t ri = integer(r, w + ".nodes", 0, int64_t(nodes.size()) - 1);
      if (parents[size_t(ri)] >= 0) fail(w + ": node " + std::to_string(ri) + " is not a root");
    }
  }
  if (j.contains("scene")) integer(j["scene"], "scene", 0, int64_t(scenes.size()) - 1);
  if (!scenes.empty()) {
    const json& scene = scenes[size_t(j.contains("scene") ? j["scene"].get<int64_t>() : 0)];
    if (scene.contains("nodes"))
      for (const auto& r : scene["nodes"]) roots.push_back(r.get<int>());
  } else {
    for (size_t n = 0; n < nodes.size(); ++n)
      if (parents[n] < 0) roots.push_back(int(n));
  }
}

void GlbAnimation::Impl::validateAnimations() {
  const json& anims = array("animations");
  const json& nodes = array("nodes");
  std::vector<double> keyTimes;
  for (size_t an = 0; an < anims.size(); ++an) {
    const std::string w = "animations[" + std::to_string(an) + "]";
    const json& anim = anims[an];
    const json& ss = member(anim, "samplers", w);
    const json& cs = member(anim, "channels", w);
    if (!ss.is_array() || !cs.is_array()) fail(w + ": samplers and channels must be arrays");
    std::vector<SamplerInfo> sv;
    for (size_t s = 0; s < ss.size(); ++s) {
      const std::string sw = w + ".samplers[" + std::to_string(s) + "]";
      SamplerInfo si;
      si.input = accessorRef(ss[s], "input", sw, "SCALAR", true);
      si.output = accessorRef(ss[s], "output", sw, nullptr, true);
      requireBounds(si.input, sw + ".input");
      si.interpolation = ss[s].contains("interpolation") && ss[s]["interpolation"].is_string()
                             ? ss[s]["interpolation"].get<std::string>()
                             : "LINEAR";
      if (si.interpolation != "LINEAR" && si.interpolation != "STEP" &&
          si.interpolation != "CUBICSPLINE")
        fail(sw + ".interpolation \"" + si.interpolation + "\" is unknown");
      std::vector<double> t = read(si.input);
      for (size_t k = 0; k < t.size(); ++k)
        if (t[k] < 0 || (k > 0 && !(t[k] > t[k - 1])))
          fail(sw + ": input times must be non-negative and strictly increasing");
      summary.duration = std::max(summary.duration, t.back());
      sv.push_back(si);
    }
    std::vector<ChannelInfo> cv;
    for (size_t c = 0; c < cs.size(); ++c) {
      const std::string cw = w + ".channels[" + std::to_string(c) + "]";
      ChannelInfo ci;
      ci.sampler =
          int(integer(member(cs[c], "sampler", cw), cw + ".sampler", 0, int64_t(sv.size()) - 1));
      const json& target = member(cs[c], "target", cw);
      const json& pathValue = member(target, "path", cw + ".target");
      ci.path = pathValue.is_string() ? pathValue.get<std::string>() : "";
      if (!target.contains("node")) continue;  // to be ignored, says the specification
      ci.node = int(integer(target["node"], cw + ".target.node", 0, int64_t(nodes.size()) - 1));
      const SamplerInfo& si = sv[size_t(ci.sampler)];
      const int64_t keys = accessors[size_t(si.input)].count;
      const AccessorInfo& out = accessors[size_t(si.output)];
      int64_t per = 1;
      std::string type;
      if (ci.path == "translation" || ci.path == "scale") {
        type = "VEC3";
      } else if (ci.path == "rotation") {
        type = "VEC4";
      } else if (ci.path == "weights") {
        type = "SCALAR";
        const json& node = nodes[size_t(ci.node)];
        if (!node.contains("mesh") || meshTargets[size_t(node["mesh"].get<int>())] <= 0)
          fail(cw + ": weights of node " + std::to_string(ci.node) +
               ", which has no morph targets");
        per = meshTargets[size_t(node["mesh"].get<int>())];
        summary.weightKeys.push_back(int(keys));
        std::vector<double> t = read(si.input);
        keyTimes.insert(keyTimes.end(), t.begin(), t.end());
      } else {
        fail(cw + ".target.path \"" + ci.path + "\" is unknown");
      }
      if (nodes[size_t(ci.node)].contains("matrix"))
        fail(cw + ": animated node " + std::to_string(ci.node) + " has a matrix");
      if (out.type != type) fail(cw + ": output accessor is " + out.type + ", expected " + type);
      const int64_t expected = keys * per * (si.interpolation == "CUBICSPLINE" ? 3 : 1);
      if (out.count != expected)
        fail(cw + ": output has " + std::to_string(out.count) + " values, expected " +
             std::to_string(expected) + " (" + std::to_string(keys) + " keys x " +
             std::to_string(per) + ")");
      cv.push_back(ci);
    }
    samplers.push_back(sv);
    channels.push_back(cv);
  }
  std::sort(keyTimes.begin(), keyTimes.end());
  keyTimes.erase(std::unique(keyTimes.begin(), keyTimes.end()), keyTimes.end());
  summary.keyTimes = keyTimes;
}

std::vector<double> GlbAnimation::Impl::sample(const SamplerInfo& s, double t, int width,
                                               bool rotation) const {
  if (s.interpolation == "CUBICSPLINE") fail("CUBICSPLINE samplers are not supported by frameAt");
  const std::vector<double> times = read(s.input), values = read(s.output);
  const size_t n = times.size(), w = size_t(width);
  auto key = [&](size_t k) {
    return std::vector<double>(values.begin() + std::ptrdiff_t(k * w),
                               values.begin() + std::ptrdiff_t((k + 1) * w));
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

GlbAnimation::GlbAnimation(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->bytes = readFile(path);
  impl_->parseContainer();
  try {
    impl_->validate();
  } catch (const json::exception& e) {  // a value of an unexpected JSON type
    throw InputError(path, std::string("malformed glTF JSON: ") + e.what());
  }
}
GlbAnimation::~GlbAnimation() = default;
GlbAnimation::GlbAnimation(GlbAnimation&&) noexcept = default;
GlbAnimation& GlbAnimation::operator=(GlbAnimation&&) noexcept = default;

const GltfSummary& GlbAnimation::summary() const { return impl_->summary; }

GlbFrame GlbAnimation::frameAt(double t) const {
  const Impl& m = *impl_;
  const json& nodes = m.array("nodes");
  const json& meshes = m.array("meshes");
  const size_t nn = nodes.size();
  // Local transforms with the animated channels applied.
  std::vector<Eigen::Vector3d> T(nn, Eigen::Vector3d::Zero()), S(nn, Eigen::Vector3d::Ones());
  std::vector<Eigen::Quaterniond> R(nn, Eigen::Quaterniond::Identity());
  std::vector<std::vector<double>> W(nn);
  for (size_t n = 0; n < nn; ++n) {
    const json& node = nodes[n];
    if (node.contains("translation"))
      for (int c = 0; c < 3; ++c) T[n][c] = node["translation"][size_t(c)].get<double>();
    if (node.contains("scale"))
      for (int c = 0; c < 3; ++c) S[n][c] = node["scale"][size_t(c)].get<double>();
    if (node.contains("rotation")) {
      const json& q = node["rotation"];
      R[n] = Eigen::Quaterniond(q[3].get<double>(), q[0].get<double>(), q[1].get<double>(),
                                q[2].get<double>())
                 .normalized();
    }
    if (node.contains("weights"))
      W[n] = node["weights"].get<std::vector<double>>();
    else if (node.contains("mesh") && meshes[node["mesh"].get<size_t>()].contains("weights"))
      W[n] = meshes[node["mesh"].get<size_t>()]["weights"].get<std::vector<double>>();
  }
  for (size_t a = 0; a < m.channels.size(); ++a)
    for (const ChannelInfo& c : m.channels[a]) {
      const SamplerInfo& s = m.samplers[a][size_t(c.sampler)];
      const size_t n = size_t(c.node);
      if (c.path == "weights") {
        W[n] = m.sample(s, t, m.meshTargets[nodes[n]["mesh"].get<size_t>()], false);
      } else if (c.path == "rotation") {
        std::vector<double> q = m.sample(s, t, 4, true);
        R[n] = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized();
      } else {
        std::vector<double> v = m.sample(s, t, 3, false);
        (c.path == "scale" ? S[n] : T[n]) = Eigen::Vector3d(v[0], v[1], v[2]);
      }
    }
  // World transforms of the scene's nodes; the visible mesh nodes.
  std::vector<int> visible;
  std::vector<Eigen::Matrix4d> world(nn, Eigen::Matrix4d::Identity());
  std::vector<std::pair<int, Eigen::Matrix4d>> stack;
  for (int r : m.roots) stack.push_back({r, Eigen::Matrix4d::Identity()});
  while (!stack.empty()) {
    auto [n, parent] = stack.back();
    stack.pop_back();
    const json& node = nodes[size_t(n)];
    Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
    if (node.contains("matrix")) {
      for (int k = 0; k < 16; ++k) local(k % 4, k / 4) = node["matrix"][size_t(k)].get<double>();
    } else {
      local.block<3, 3>(0, 0) = R[size_t(n)].toRotationMatrix() * S[size_t(n)].asDiagonal();
      local.block<3, 1>(0, 3) = T[size_t(n)];
    }
    world[size_t(n)] = parent * local;
    if (node.contains("mesh") && world[size_t(n)].block<3, 3>(0, 0).determinant() != 0)
      visible.push_back(n);
    if (node.contains("children"))
      for (const auto& c : node["children"]) stack.push_back({c.get<int>(), world[size_t(n)]});
  }
  if (visible.size() != 1)
    m.fail("at t = " + std::to_string(t) + " s, " + std::to_string(visible.size()) +
           " mesh nodes are visible; frameAt expects one");
  const int n = visible[0];
  const json& mesh = meshes[nodes[size_t(n)]["mesh"].get<size_t>()];
  if (mesh["primitives"].size() != 1) m.fail("frameAt expects meshes of one primitive");
  const json& prim = mesh["primitives"][0];
  const int pos = prim["attributes"]["POSITION"].get<int>();
  const int64_t nv = m.accessors[size_t(pos)].count;
  std::vector<double> P = m.read(pos), Nrm;
  const bool hasNormals = prim["attributes"].contains("NORMAL");
  if (hasNormals) Nrm = m.read(prim["attributes"]["NORMAL"].get<int>());
  const std::vector<double>& w = W[size_t(n)];
  if (prim.contains("targets"))
    for (size_t k = 0; k < prim["targets"].size() && k < w.size(); ++k) {
      if (w[k] == 0) continue;
      const json& target = prim["targets"][k];
      if (target.contains("POSITION")) {
        std::vector<double> d = m.read(target["POSITION"].get<int>());
        for (size_t i = 0; i < d.size(); ++i) P[i] += w[k] * d[i];
      }
      if (hasNormals && target.contains("NORMAL")) {
        std::vector<double> d = m.read(target["NORMAL"].get<int>());
        for (size_t i = 0; i < d.size(); ++i) Nrm[i] += w[k] * d[i];
      }
    }
  const Eigen::Matrix4d& X = world[size_t(n)];
  const Eigen::Matrix3d normalMatrix = X.block<3, 3>(0, 0).inverse().transpose();
  GlbFrame frame;
  frame.V.resize(nv, 3);
  for (int64_t i = 0; i < nv; ++i) {
    Eigen::Vector4d p(P[size_t(3 * i)], P[size_t(3 * i + 1)], P[size_t(3 * i + 2)], 1.0);
    frame.V.row(i) = (X * p).head<3>().transpose();
  }
  if (hasNormals) {
    frame.N.resize(nv, 3);
    for (int64_t i = 0; i < nv; ++i) {
      Eigen::Vector3d q = normalMatrix * Eigen::Vector3d(Nrm[size_t(3 * i)], Nrm[size_t(3 * i + 1)],
                                                         Nrm[size_t(3 * i + 2)]);
      const double len = q.norm();
      frame.N.row(i) = (len > 0 ? q / len : q).transpose();
    }
  } else {  // viewers compute normals themselves; these are smooth ones
    Faces F;
    if (prim.contains("indices")) {
      std::vector<double> idx = m.read(prim["indices"].get<int>());
      F.resize(Eigen::Index(idx.size() / 3), 3);
      for (size_t c = 0; c < idx.size(); ++c)
        F(Eigen::Index(c / 3), Eigen::Index(c % 3)) = int(idx[c]);
    } else {
      F.resize(nv / 3, 3);
      for (int64_t c = 0; c < nv - nv % 3; ++c) F(c / 3, c % 3) = int(c);
    }
    frame.N = vertexNormals(frame.V, F);
  }
  return frame;
}

GltfSummary inspectGlb(const std::string& path) { return GlbAnimation(path).summary(); }

}  // namespace trj
