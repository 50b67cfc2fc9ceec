// glTF export of animated meshes, read back by a third-party loader (tinygltf,
// through support/gltf.hpp): the animation a viewer would play reproduces every
// frame (and blends neighbours between keys), the container follows the glTF 2.0 /
// GLB rules (also checked here by a raw parse of the JSON and BIN chunks), bad input
// throws and leaves no file, and the writer streams frames to disk. The speed of a
// long export is measured by benchmarks/bench_gltf.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "support/gltf.hpp"
#include "support/meshes.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/geometry/operators.hpp"
#include "trj/io/gltf.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

std::vector<Vertices> motionOf(const Mesh& m, int frames) {
  std::vector<Vertices> out;
  for (int k = 0; k < frames; ++k) out.push_back(turnDriftSquash(m.V, k));
  return out;
}

// Largest |a - b| relative to 1 + |b|, over all entries.
double relError(const Vertices& a, const Vertices& b) {
  EXPECT_EQ(a.rows(), b.rows());
  if (a.rows() != b.rows()) return INFINITY;
  return ((a - b).array().abs() / (1.0 + b.array().abs())).maxCoeff();
}

std::vector<std::string> filesIn(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

uint32_t u32(const std::string& b, size_t at) {
  return uint32_t(uint8_t(b[at])) | uint32_t(uint8_t(b[at + 1])) << 8 |
         uint32_t(uint8_t(b[at + 2])) << 16 | uint32_t(uint8_t(b[at + 3])) << 24;
}
float f32(const std::string& b, size_t at) {
  uint32_t u = u32(b, at);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
void putU32(std::string& b, uint32_t u) {
  for (int i = 0; i < 4; ++i) b.push_back(char((u >> (8 * i)) & 255));
}

// An independent reading of the container, as the GLB section of the spec defines it.
struct RawGlb {
  uint32_t magic = 0, version = 0, length = 0, jsonLength = 0, jsonType = 0, binLength = 0,
           binType = 0;
  std::string jsonChunk, bin;
  json j;
};
RawGlb parseRaw(const std::string& bytes) {
  RawGlb r;
  r.magic = u32(bytes, 0);
  r.version = u32(bytes, 4);
  r.length = u32(bytes, 8);
  r.jsonLength = u32(bytes, 12);
  r.jsonType = u32(bytes, 16);
  r.jsonChunk = bytes.substr(20, r.jsonLength);
  const size_t binAt = 20 + size_t(r.jsonLength);
  r.binLength = u32(bytes, binAt);
  r.binType = u32(bytes, binAt + 4);
  r.bin = bytes.substr(binAt + 8, r.binLength);
  r.j = json::parse(r.jsonChunk);
  return r;
}
// A GLB from a (possibly edited) JSON and BIN, padded as the spec says.
std::string buildGlb(const json& j, std::string bin) {
  std::string text = j.dump();
  while (text.size() % 4) text.push_back(' ');
  while (bin.size() % 4) bin.push_back('\0');
  std::string out;
  putU32(out, 0x46546C67);
  putU32(out, 2);
  putU32(out, uint32_t(12 + 8 + text.size() + 8 + bin.size()));
  putU32(out, uint32_t(text.size()));
  putU32(out, 0x4E4F534A);
  out += text;
  putU32(out, uint32_t(bin.size()));
  putU32(out, 0x004E4942);
  out += bin;
  return out;
}
void writeBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

// The independent check's complaint about `path`, "" if it accepts the file.
std::string refusalOf(const std::string& path) {
  try {
    GlbAnimation check(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Gltf, TheAnimationReproducesEveryFrameAndBlendsBetweenKeys) {
  auto dir = tempDir("gltf-roundtrip");
  const Mesh mesh = icosphere(1);
  const int T = 10;
  const double fps = 30;
  const auto frames = motionOf(mesh, T);
  for (int perMesh : {4, 32}) {
    SCOPED_TRACE("targetsPerMesh " + std::to_string(perMesh));
    const std::string path = (dir / ("anim" + std::to_string(perMesh) + ".glb")).string();
    GltfOptions opt;
    opt.targetsPerMesh = perMesh;
    writeGltfAnimation(path, mesh, frames, fps, opt);

    GlbAnimation anim(path);
    const GltfSummary& s = anim.summary();
    EXPECT_EQ(s.version, "2.0");
    EXPECT_EQ(s.generator, "trj");
    EXPECT_EQ(s.numVertices, mesh.numVertices());
    EXPECT_EQ(s.numFaces, mesh.numFaces());
    EXPECT_EQ(s.F, mesh.F);
    // Chunks [0,3] [3,6] [6,9] share their boundary frames; 32 holds all ten.
    const std::vector<int> chunkTargets =
        perMesh == 4 ? std::vector<int>{4, 4, 4} : std::vector<int>{10};
    EXPECT_EQ(s.targetsPerMesh, chunkTargets);
    EXPECT_EQ(s.weightKeys, chunkTargets);
    EXPECT_FALSE(s.normalTargets);
    ASSERT_EQ(s.keyTimes.size(), size_t(T));
    for (int k = 0; k < T; ++k) EXPECT_EQ(s.keyTimes[size_t(k)], double(float(k / fps)));
    EXPECT_EQ(s.duration, double(float((T - 1) / fps)));

    for (int k = 0; k < T; ++k) {
      const GlbFrame f = anim.frameAt(s.keyTimes[size_t(k)]);
      EXPECT_LT(relError(f.V, frames[size_t(k)]), 1e-6) << "frame " << k;
    }
    for (int k = 0; k + 1 < T; ++k) {  // halfway: the average of the two neighbours
      const double t = 0.5 * (s.keyTimes[size_t(k)] + s.keyTimes[size_t(k) + 1]);
      const Vertices mid = 0.5 * (frames[size_t(k)] + frames[size_t(k) + 1]);
      EXPECT_LT(relError(anim.frameAt(t).V, mid), 1e-6) << "between " << k << " and " << k + 1;
    }
    // Outside the clip the samplers clamp: first and last frame.
    EXPECT_LT(relError(anim.frameAt(-1.0).V, frames.front()), 1e-6);
    EXPECT_LT(relError(anim.frameAt(100.0).V, frames.back()), 1e-6);
  }
  EXPECT_EQ(filesIn(dir), (std::vector<std::string>{"anim32.glb", "anim4.glb"}));
}

TEST(Gltf, TheContainerFollowsTheGlbAndGltfRules) {
  auto dir = tempDir("gltf-layout");
  const Mesh mesh = icosphere(1);
  const int T = 11;
  const auto frames = motionOf(mesh, T);
  const std::string path = (dir / "a.glb").string();
  GltfOptions opt;
  opt.targetsPerMesh = 4;  // chunks [0,3] [3,6] [6,9] [9,10]
  writeGltfAnimation(path, mesh, frames, 24, opt);
  const std::string bytes = readFile(path);
  const RawGlb r = parseRaw(bytes);

  EXPECT_EQ(r.magic, 0x46546C67u);
  EXPECT_EQ(r.version, 2u);
  EXPECT_EQ(r.length, bytes.size());
  EXPECT_EQ(r.jsonType, 0x4E4F534Au);
  EXPECT_EQ(r.binType, 0x004E4942u);
  EXPECT_EQ(r.jsonLength % 4, 0u);
  EXPECT_EQ(r.binLength % 4, 0u);
  EXPECT_EQ(20 + r.jsonLength + 8 + r.binLength, bytes.size());
  const size_t close = r.jsonChunk.find_last_of('}');
  EXPECT_EQ(r.jsonChunk.find_first_not_of(' ', close + 1), std::string::npos)
      << "JSON padding is spaces";

  const json& j = r.j;
  EXPECT_EQ(j["asset"]["version"], "2.0");
  EXPECT_EQ(j["asset"]["generator"], "trj");
  const uint64_t bufferLength = j["buffers"][0]["byteLength"];
  EXPECT_FALSE(j["buffers"][0].contains("uri"));
  EXPECT_LE(bufferLength, r.binLength);
  EXPECT_LT(r.binLength - bufferLength, 4u);
  for (size_t i = bufferLength; i < r.bin.size(); ++i) EXPECT_EQ(r.bin[i], '\0');

  for (const auto& bv : j["bufferViews"]) {
    const uint64_t off = bv.value("byteOffset", 0), len = bv["byteLength"];
    EXPECT_EQ(off % 4, 0u);
    EXPECT_LE(off + len, bufferLength);
  }
  auto sizeOf = [](int ct) { return ct == 5123 ? 2 : ct == 5121 ? 1 : 4; };
  auto compsOf = [](const std::string& t) { return t == "SCALAR" ? 1 : t == "VEC3" ? 3 : 4; };
  for (const auto& a : j["accessors"]) {
    const json& bv = j["bufferViews"][a["bufferView"].get<size_t>()];
    const uint64_t elem = uint64_t(sizeOf(a["componentType"])) * compsOf(a["type"]);
    const uint64_t stride = bv.value("byteStride", elem);
    const uint64_t off = a.value("byteOffset", 0);
    EXPECT_EQ(off % sizeOf(a["componentType"]), 0u);
    EXPECT_LE(off + stride * (a["count"].get<uint64_t>() - 1) + elem,
              bv["byteLength"].get<uint64_t>());
  }
  // Bounds of an accessor recomputed from the BIN chunk.
  auto checkBounds = [&](int index) {
    const json& a = j["accessors"][size_t(index)];
    ASSERT_TRUE(a.contains("min") && a.contains("max")) << "accessor " << index;
    const json& bv = j["bufferViews"][a["bufferView"].get<size_t>()];
    const size_t at = size_t(bv.value("byteOffset", 0)) + size_t(a.value("byteOffset", 0));
    const size_t stride = bv.value("byteStride", 12);
    for (int c = 0; c < 3; ++c) {
      float mn = INFINITY, mx = -INFINITY;
      for (int64_t e = 0; e < a["count"].get<int64_t>(); ++e) {
        float v = f32(r.bin, at + size_t(e) * stride + 4 * size_t(c));
        mn = std::min(mn, v), mx = std::max(mx, v);
      }
      EXPECT_EQ(a["min"][size_t(c)].get<double>(), double(mn));
      EXPECT_EQ(a["max"][size_t(c)].get<double>(), double(mx));
    }
  };

  const json& meshes = j["meshes"];
  ASSERT_EQ(meshes.size(), 4u);
  const int firsts[] = {0, 3, 6, 9}, counts[] = {4, 4, 4, 2};
  for (size_t m = 0; m < meshes.size(); ++m) {
    const json& prim = meshes[m]["primitives"][0];
    EXPECT_EQ(prim.value("mode", 4), 4);
    EXPECT_EQ(j["accessors"][prim["indices"].get<size_t>()]["componentType"], 5123)
        << "UNSIGNED_SHORT";
    const int pos = prim["attributes"]["POSITION"];
    const int64_t nv = j["accessors"][size_t(pos)]["count"];
    EXPECT_EQ(nv, mesh.numVertices());
    checkBounds(pos);
    ASSERT_EQ(prim["targets"].size(), size_t(counts[m]));
    for (const auto& t : prim["targets"]) {
      EXPECT_EQ(j["accessors"][t["POSITION"].get<size_t>()]["count"], nv);
      EXPECT_FALSE(t.contains("NORMAL"));
      checkBounds(t["POSITION"]);
    }
    ASSERT_EQ(meshes[m]["weights"].size(), size_t(counts[m]));
    EXPECT_EQ(meshes[m]["weights"][0], 1.0);
    for (size_t k = 1; k < meshes[m]["weights"].size(); ++k)
      EXPECT_EQ(meshes[m]["weights"][k], 0.0);
    ASSERT_EQ(meshes[m]["extras"]["targetNames"].size(), size_t(counts[m]));
    EXPECT_EQ(meshes[m]["extras"]["targetNames"][0], "frame " + std::to_string(firsts[m]));
  }
  // One weights channel per chunk (LINEAR, n keys, n x n one-hot values) and one STEP
  // scale channel per chunk; the chunks' keys add up to T plus the shared frames.
  const json& anim = j["animations"][0];
  int weightChannels = 0, scaleChannels = 0, keys = 0;
  for (const auto& ch : anim["channels"]) {
    const json& s = anim["samplers"][ch["sampler"].get<size_t>()];
    const json& in = j["accessors"][s["input"].get<size_t>()];
    const json& out = j["accessors"][s["output"].get<size_t>()];
    EXPECT_TRUE(in.contains("min") && in.contains("max"));
    const json& node = j["nodes"][ch["target"]["node"].get<size_t>()];
    const size_t targets = meshes[node["mesh"].get<size_t>()]["primitives"][0]["targets"].size();
    if (ch["target"]["path"] == "weights") {
      ++weightChannels;
      EXPECT_EQ(s.value("interpolation", "LINEAR"), "LINEAR");
      EXPECT_EQ(in["count"].get<size_t>(), targets);
      EXPECT_EQ(out["count"].get<size_t>(), targets * targets);
      keys += in["count"].get<int>();
    } else {
      ++scaleChannels;
      EXPECT_EQ(ch["target"]["path"], "scale");
      EXPECT_EQ(s["interpolation"], "STEP");
      EXPECT_EQ(out["count"], in["count"]);
    }
  }
  EXPECT_EQ(weightChannels, 4);
  EXPECT_EQ(scaleChannels, 4);
  EXPECT_EQ(keys, T + 3);
  // tinygltf agrees, and the animation switches chunks on the shared frames.
  GlbAnimation a(path);
  for (int k = 0; k < T; ++k)
    EXPECT_LT(relError(a.frameAt(a.summary().keyTimes[size_t(k)]).V, frames[size_t(k)]), 1e-6);
}

TEST(Gltf, IndicesAreUnsignedShortUpTo65535Vertices) {
  auto dir = tempDir("gltf-indices");
  for (int nv : {65535, 65536}) {
    Mesh m = grid(254);  // 65025 vertices, plus unreferenced ones up to nv
    const int used = m.numVertices();
    m.V.conservativeResize(nv, 3);
    for (int i = used; i < nv; ++i) m.V.row(i) << 2.0 + i * 1e-5, 0.0, 0.0;
    m.F.row(0) << used - 1, nv - 1, 0;  // the highest index is in use
    const std::string path = (dir / (std::to_string(nv) + ".glb")).string();
    writeGltfAnimation(path, m, {m.V, m.V * 1.5}, 30);
    const RawGlb r = parseRaw(readFile(path));
    const json& prim = r.j["meshes"][0]["primitives"][0];
    EXPECT_EQ(r.j["accessors"][prim["indices"].get<size_t>()]["componentType"],
              nv == 65535 ? 5123 : 5125);
    GlbAnimation a(path);
    EXPECT_EQ(a.summary().F, m.F);
    EXPECT_LT(relError(a.frameAt(a.summary().keyTimes[1]).V, m.V * 1.5), 1e-6);
  }
}

TEST(Gltf, BadFramesThrowInputErrorAndLeaveNoFile) {
  auto dir = tempDir("gltf-badframes");
  const Mesh mesh = icosphere(1);
  const std::string path = (dir / "out.glb").string();
  auto nanFrame = mesh.V;
  nanFrame(7, 1) = std::numeric_limits<double>::quiet_NaN();
  auto infFrame = mesh.V;
  infFrame(3, 0) = INFINITY;
  auto hugeFrame = mesh.V;
  hugeFrame(0, 2) = 1e39;  // beyond float32
  const Vertices shortFrame = mesh.V.topRows(mesh.numVertices() - 1);
  {
    GltfAnimationWriter w(path, mesh, 3, 30);
    w.addFrame(mesh.V);
    const Vertices* bads[] = {&nanFrame, &infFrame, &hugeFrame, &shortFrame};
    for (const Vertices* bad : bads) {
      try {
        w.addFrame(*bad);
        ADD_FAILURE() << "accepted a bad frame";
      } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(path + ": frame 1", 0), 0u) << e.what();
      }
    }
    EXPECT_EQ(w.frames(), 1);
  }  // destroyed without finish(): nothing is left
  EXPECT_TRUE(filesIn(dir).empty());
  EXPECT_THROW(writeGltfAnimation(path, mesh, {mesh.V, nanFrame}, 30), InputError);
  EXPECT_TRUE(filesIn(dir).empty());

  // A rejected frame is not added: the writer goes on and the file is complete.
  GltfAnimationWriter w(path, mesh, 2, 30);
  w.addFrame(mesh.V);
  EXPECT_THROW(w.addFrame(nanFrame), InputError);
  w.addFrame(turnDriftSquash(mesh.V, 1));
  w.finish();
  EXPECT_EQ(filesIn(dir), std::vector<std::string>{"out.glb"});
  EXPECT_EQ(GlbAnimation(path).summary().keyTimes.size(), 2u);
}

TEST(Gltf, BadRestMeshesAndSettingsThrowInputError) {
  auto dir = tempDir("gltf-badrest");
  const std::string path = (dir / "out.glb").string();
  const Mesh good = icosphere(0);
  Mesh nan = good, outOfRange = good, noFaces = good;
  nan.V(2, 2) = std::numeric_limits<double>::quiet_NaN();
  outOfRange.F(4, 1) = good.numVertices();
  noFaces.F.resize(0, 3);
  for (const Mesh* m : {&nan, &outOfRange, &noFaces})
    EXPECT_THROW(GltfAnimationWriter(path, *m, 2, 30), InputError);
  for (double fps : {0.0, -30.0, std::nan(""), double(INFINITY)})
    EXPECT_THROW(GltfAnimationWriter(path, good, 2, fps), InputError) << fps;
  EXPECT_THROW(GltfAnimationWriter(path, good, -1, 30), InputError);
  GltfOptions one;
  one.targetsPerMesh = 1;
  EXPECT_THROW(GltfAnimationWriter(path, good, 2, 30, one), InputError);
  GltfOptions badName;
  badName.name = "\xff\xfe";
  EXPECT_THROW(GltfAnimationWriter(path, good, 2, 30, badName), InputError);
  // More frames than a .glb can hold is refused before any work.
  EXPECT_THROW(GltfAnimationWriter(path, icosphere(4), 200000, 30), InputError);
  EXPECT_TRUE(filesIn(dir).empty());
}

TEST(Gltf, FrameCountMustMatchTheAnnouncedCount) {
  auto dir = tempDir("gltf-count");
  const Mesh mesh = icosphere(0);
  const std::string path = (dir / "out.glb").string();
  writeFileAtomic(path, std::string("previous content"));

  {  // fewer frames than announced: an error, and the old file stays
    GltfAnimationWriter w(path, mesh, 5, 30);
    for (int k = 0; k < 3; ++k) w.addFrame(turnDriftSquash(mesh.V, k));
    EXPECT_THROW(w.finish(), RuntimeFailure);
    EXPECT_THROW(w.finish(), RuntimeFailure);
    EXPECT_THROW(w.addFrame(mesh.V), RuntimeFailure);
  }
  EXPECT_EQ(readFile(path), "previous content");
  EXPECT_EQ(filesIn(dir), std::vector<std::string>{"out.glb"});
  {  // more frames than announced
    GltfAnimationWriter w(path, mesh, 2, 30);
    w.addFrame(mesh.V);
    w.addFrame(mesh.V);
    EXPECT_THROW(w.addFrame(mesh.V), RuntimeFailure);
  }
  {  // no frames at all
    GltfAnimationWriter w(path, mesh, 0, 30);
    EXPECT_THROW(w.finish(), InputError);
  }
  EXPECT_EQ(readFile(path), "previous content");
  EXPECT_EQ(filesIn(dir), std::vector<std::string>{"out.glb"});

  // expectedFrames 0: any count; the file replaces the old one.
  GltfAnimationWriter w(path, mesh, 0, 30);
  for (int k = 0; k < 7; ++k) w.addFrame(turnDriftSquash(mesh.V, k));
  w.finish();
  EXPECT_THROW(w.finish(), RuntimeFailure);
  EXPECT_EQ(GlbAnimation(path).summary().keyTimes.size(), 7u);
  EXPECT_EQ(filesIn(dir), std::vector<std::string>{"out.glb"});
}

TEST(Gltf, AnOutputThatCannotBeCreatedIsARuntimeFailure) {
  auto dir = tempDir("gltf-io");
  writeFileAtomic((dir / "file").string(), std::string("x"));
  const Mesh mesh = icosphere(0);
  // The parent "folder" is a file: neither the folder nor the temporary can be made.
  EXPECT_THROW(GltfAnimationWriter((dir / "file" / "out.glb").string(), mesh, 1, 30),
               RuntimeFailure);
  EXPECT_THROW(writeGltfAnimation((dir / "file" / "out.glb").string(), mesh, {mesh.V}, 30),
               RuntimeFailure);
  EXPECT_EQ(filesIn(dir), std::vector<std::string>{"file"});
}

TEST(Gltf, FramesStreamToATemporaryThatTheDestructorRemoves) {
  auto dir = tempDir("gltf-stream");
  const Mesh mesh = icosphere(4);  // 2562 vertices, 30 KiB a frame
  const std::string path = (dir / "sub" / "out.glb").string();
  GltfAnimationWriter w(path, mesh, 0, 30);
  for (int k = 0; k < 6; ++k) w.addFrame(turnDriftSquash(mesh.V, k));
  const auto names = filesIn(dir / "sub");
  ASSERT_EQ(names.size(), 1u);
  EXPECT_EQ(names[0].rfind("out.glb.frames-", 0), 0u) << names[0];
  // The frames are on disk (all but the stdio buffer), not held by the writer.
  const uint64_t all = uint64_t(6) * 12 * uint64_t(mesh.numVertices());
  const auto size = fs::file_size(dir / "sub" / names[0]);
  EXPECT_LE(size, all);
  EXPECT_GE(size + 65536, all);
  {
    GltfAnimationWriter moved = std::move(w);
    EXPECT_EQ(moved.frames(), 6);
  }
  EXPECT_TRUE(filesIn(dir / "sub").empty());
}

TEST(Gltf, MorphNormalsFollowTheMotion) {
  auto dir = tempDir("gltf-normals");
  const Mesh mesh = icosphere(2);
  const int T = 6;
  const auto frames = motionOf(mesh, T);
  GltfOptions opt;
  opt.morphNormals = true;
  opt.targetsPerMesh = 3;
  const std::string with = (dir / "with.glb").string(), without = (dir / "without.glb").string();
  writeGltfAnimation(with, mesh, frames, 30, opt);
  writeGltfAnimation(without, mesh, frames, 30);
  GlbAnimation a(with), b(without);
  EXPECT_TRUE(a.summary().normalTargets);
  EXPECT_FALSE(b.summary().normalTargets);
  const auto restNormals = vertexNormals(mesh.V, mesh.F);
  for (int k = 0; k < T; ++k) {
    const double t = a.summary().keyTimes[size_t(k)];
    const auto expected = vertexNormals(frames[size_t(k)], mesh.F);
    EXPECT_LT((a.frameAt(t).N - expected).cwiseAbs().maxCoeff(), 1e-5) << "frame " << k;
    EXPECT_LT((b.frameAt(t).N - restNormals).cwiseAbs().maxCoeff(), 1e-5) << "frame " << k;
    EXPECT_LT(relError(a.frameAt(t).V, frames[size_t(k)]), 1e-6);
  }
  // Each normal target doubles the per-frame payload.
  const double perFrame = double(fs::file_size(with) - fs::file_size(without)) / T;
  EXPECT_GT(perFrame, 0.9 * 12 * mesh.numVertices());
}

TEST(Gltf, OneFrameIsAStaticMeshAndLargeChunksGiveOneMesh) {
  auto dir = tempDir("gltf-shapes");
  const Mesh mesh = icosphere(1);
  const std::string one = (dir / "one.glb").string(), single = (dir / "single.glb").string();
  const Vertices f0 = turnDriftSquash(mesh.V, 3);
  writeGltfAnimation(one, mesh, {f0}, 30);
  const RawGlb r = parseRaw(readFile(one));
  EXPECT_FALSE(r.j.contains("animations"));
  GlbAnimation a(one);
  EXPECT_EQ(a.summary().targetsPerMesh, std::vector<int>{1});
  EXPECT_LT(relError(a.frameAt(0).V, f0), 1e-6);  // mesh.weights shows frame 0

  GltfOptions opt;
  opt.targetsPerMesh = 1000;  // one mesh with all 20 frames: 20 x 20 weights
  const auto frames = motionOf(mesh, 20);
  writeGltfAnimation(single, mesh, frames, 50, opt);
  GlbAnimation b(single);
  EXPECT_EQ(b.summary().numMeshes, 1);
  EXPECT_EQ(b.summary().targetsPerMesh, std::vector<int>{20});
  EXPECT_EQ(b.summary().weightKeys, std::vector<int>{20});
  for (int k = 0; k < 20; ++k)
    EXPECT_LT(relError(b.frameAt(b.summary().keyTimes[size_t(k)]).V, frames[size_t(k)]), 1e-6);
}

// The check the tests above rely on is not vacuous: tinygltf and support/gltf.hpp
// refuse files with the defects a writer bug would cause.
TEST(Gltf, TheIndependentCheckRejectsBrokenFiles) {
  auto dir = tempDir("gltf-broken");
  const Mesh mesh = icosphere(1);
  const std::string good = (dir / "good.glb").string();
  GltfOptions opt;
  opt.targetsPerMesh = 3;
  writeGltfAnimation(good, mesh, motionOf(mesh, 5), 30, opt);
  const std::string bytes = readFile(good);
  const RawGlb r = parseRaw(bytes);
  ASSERT_EQ(refusalOf(good), "");
  const std::string bad = (dir / "bad.glb").string();
  auto expectRejected = [&](const std::string& content, const std::string& fragment) {
    writeBytes(bad, content);
    const std::string m = refusalOf(bad);
    EXPECT_NE(m.find(fragment), std::string::npos)
        << "got: '" << m << "', expected '" << fragment << "'";
  };

  std::string s = bytes;
  s[0] = 'X';
  expectRejected(s, "magic");
  expectRejected(bytes.substr(0, bytes.size() - 4), "file size");
  expectRejected(bytes.substr(0, 10), "header");
  s = bytes;
  s[4] = 1;
  expectRejected(s, "version");

  json j = r.j;
  j["asset"]["version"] = "1.0";
  expectRejected(buildGlb(j, r.bin), "asset.version");

  // A POSITION bound that does not match the data.
  j = r.j;
  const size_t pos = j["meshes"][0]["primitives"][0]["attributes"]["POSITION"];
  j["accessors"][pos]["min"][0] = j["accessors"][pos]["min"][0].get<double>() - 0.5;
  expectRejected(buildGlb(j, r.bin), "min/max[0] differ from the data");
  // A morph target's POSITION without bounds.
  j = r.j;
  const size_t target = j["meshes"][0]["primitives"][0]["targets"][1]["POSITION"];
  j["accessors"][target].erase("max");
  expectRejected(buildGlb(j, r.bin), "must define min and max");
  // A target with fewer vertices than the base.
  j = r.j;
  j["accessors"][target]["count"] = mesh.numVertices() - 1;
  j["accessors"][target].erase("min");
  j["accessors"][target].erase("max");
  expectRejected(buildGlb(j, r.bin), "has another vertex count than the base");
  // A dropped target: weights, names and the sampler's output no longer match.
  j = r.j;
  j["meshes"][0]["primitives"][0]["targets"].erase(2);
  expectRejected(buildGlb(j, r.bin), "mesh.weights");
  j["meshes"][0]["weights"].erase(2);
  expectRejected(buildGlb(j, r.bin), "targetNames");
  j["meshes"][0]["extras"]["targetNames"].erase(2);
  expectRejected(buildGlb(j, r.bin), "has 9 outputs for 3 keys");
  // Key times that go backwards: swap frames 3 and 4 (the second chunk is 2, 3, 4;
  // its min and max stay right).
  {
    const size_t input = r.j["animations"][0]["samplers"][0]["input"];
    const size_t view = r.j["accessors"][input]["bufferView"];
    const size_t at = r.j["bufferViews"][view].value("byteOffset", 0);
    std::string b = r.bin;
    std::swap_ranges(b.begin() + std::ptrdiff_t(at + 12), b.begin() + std::ptrdiff_t(at + 16),
                     b.begin() + std::ptrdiff_t(at + 16));
    expectRejected(buildGlb(r.j, b), "strictly increasing");
  }
  // An accessor past the end of its bufferView, a bufferView past its buffer.
  j = r.j;
  j["accessors"][target]["byteOffset"] =
      j["accessors"][target]["byteOffset"].get<uint64_t>() + (uint64_t(1) << 30);
  expectRejected(buildGlb(j, r.bin), "does not fit its bufferView");
  j = r.j;
  j["bufferViews"][0]["byteLength"] = r.bin.size() + 4;
  expectRejected(buildGlb(j, r.bin), "bufferView 0 does not fit its buffer");
  j = r.j;
  j["buffers"][0]["byteLength"] = r.bin.size() - 8;
  expectRejected(buildGlb(j, r.bin), "does not fit its buffer");

  // Data errors in the BIN chunk: an index out of range, a NaN displacement.
  auto atOf = [&](const json& jj, size_t accessor) {
    const json& a = jj["accessors"][accessor];
    return size_t(jj["bufferViews"][a["bufferView"].get<size_t>()].value("byteOffset", 0)) +
           size_t(a.value("byteOffset", 0));
  };
  std::string b = r.bin;
  const size_t indices = r.j["meshes"][0]["primitives"][0]["indices"];
  b[atOf(r.j, indices)] = char(0xFF);
  b[atOf(r.j, indices) + 1] = char(0xFF);  // 65535: the restart value
  expectRejected(buildGlb(r.j, b), "out of range or the restart value");
  b = r.bin;
  const float qnan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&b[atOf(r.j, target) + 8], &qnan, 4);
  expectRejected(buildGlb(r.j, b), "not finite");
}

// A long motion: every frame costs its positions plus less than 1 KiB of JSON and
// weights, and sampled frames come back exactly. How fast it is written is
// benchmarks/bench_gltf.cpp's business.
TEST(Gltf, LargeMotionHasASmallOverheadPerFrame) {
  auto dir = tempDir("gltf-large");
  const Mesh mesh = grid(44);  // 2025 vertices
  ASSERT_EQ(mesh.numVertices(), 2025);
  const int T = 300;
  const std::string path = (dir / "large.glb").string();
  std::vector<Vertices> kept;
  {
    GltfAnimationWriter w(path, mesh, T, 30);
    for (int k = 0; k < T; ++k) {
      Vertices V = turnDriftSquash(mesh.V, k);
      if (k % 37 == 0 || k == T - 1 || k == 31 || k == 32) kept.push_back(V);
      w.addFrame(V);
    }
    w.finish();
  }
  const double perFrame = double(fs::file_size(path)) / T;
  const double payload = 12.0 * mesh.numVertices();
  EXPECT_GT(perFrame, payload);
  EXPECT_LT(perFrame - payload, 1024.0) << "JSON and weights overhead per frame";
  EXPECT_EQ(filesIn(dir), std::vector<std::string>{"large.glb"});

  GlbAnimation a(path);
  const auto& s = a.summary();
  EXPECT_EQ(s.keyTimes.size(), size_t(T));
  EXPECT_EQ(s.numMeshes, 10);  // ceil(299 / 31)
  size_t i = 0;
  for (int k = 0; k < T; ++k)
    if (k % 37 == 0 || k == T - 1 || k == 31 || k == 32)
      EXPECT_LT(relError(a.frameAt(s.keyTimes[size_t(k)]).V, kept[i++]), 1e-6) << "frame " << k;
}
