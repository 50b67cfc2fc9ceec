#include "trj/io/gltf.hpp"

#include <unistd.h>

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
constexpr int kUShort = 5123, kUInt = 5125, kFloat = 5126;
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

}  // namespace trj
