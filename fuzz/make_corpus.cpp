// The seed corpora of the fuzzing harnesses, from the tests' own generators
// (tests/support: meshes, random body models, the AMASS walk, the tiny configs) and
// the configs shipped in configs/. Writes <out>/<reader>/seed-<name> for every entry
// point of entry_points.hpp and prints how many seeds each reader got and how many
// of them it accepts (a seed the reader refuses explores only its error paths).
// Usage: trj_fuzz_make_corpus <out folder> [a BVH file to take the hierarchy of]
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "entry_points.hpp"
#include "support/assimp_scenes.hpp"
#include "support/motions.hpp"
#include "support/tiny_configs.hpp"
#include "trj/core/atomic_file.hpp"

namespace fs = std::filesystem;
using namespace trj;

namespace {

std::map<std::string, std::map<std::string, std::string>> seeds;  // reader -> name -> bytes

void add(const std::string& reader, const std::string& name, const std::string& bytes) { seeds[reader][name] = bytes; }

/// The bytes writeNpz writes for `a`.
std::string npzBytes(const NpzArchive& a, bool compress = false, bool zip64 = false) {
  const std::string path = (fuzz::scratch() / "seed.npz").string();
  writeNpz(path, a, compress, zip64);
  return readFile(path);
}

/// A .npy blob written by hand: `dict` as the header (padded), then `data`.
std::string npyByHand(const std::string& dict, const std::string& data, int major = 1) {
  const size_t prefix = major == 1 ? 10 : 12;
  std::string header = dict;
  while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = "\x93NUMPY";
  out += char(major);
  out += '\0';
  const size_t n = header.size();
  out += char(n & 0xff);
  out += char((n >> 8) & 0xff);
  if (major != 1) out += std::string("\0\0", 2);
  return out + header + data;
}

template <typename T>
std::string rawBytes(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

void objSeeds() {
  add("obj", "icosphere", objText(test::icosphere(0)));
  add("obj", "grid", objText(test::grid(2), "a grid\nof the unit square"));
  add("obj", "two-parts", objText(test::concat({test::icosphere(0), test::jitter(test::grid(1), 0.1, 3)})));
  add("obj", "polygons",
      "# quads, a pentagon, negative indices, normals and texture coordinates\r\n"
      "mtllib none.mtl\r\no thing\r\ng part\r\nv 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\nv 0.5 1.5 0 1.0\r\n"
      "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\nvn 0 0 1\r\ns off\r\nusemtl none\r\n"
      "f 1/1/1 2/2/1 3/3/1 4//1\r\nf -5 -4 -3 -1 -2\r\nl 1 2\r\np 3\r\n");
  add("obj", "exponents", "v 1e-3 -2.5E+2 .5\nv 3 4 5\nv\t6\t7\t8\nf 1 2 3\n");
}

void npySeeds() {
  add("npy", "f8-2x3", serializeNpy(NpyArray::fromDoubles({1, 2, 3, 4, 5, 6.5}, {2, 3})));
  add("npy", "f4", serializeNpy(NpyArray::fromDoubles({1.5, -2, 1e30, 0}, {4}, DType::f4)));
  add("npy", "i4", serializeNpy(NpyArray::fromInt64({1, -2, 3, 2147483647}, {2, 2}, DType::i4)));
  add("npy", "i8-0d", serializeNpy(NpyArray::fromInt64({-9}, {}, DType::i8)));
  add("npy", "u1-i1-b1", serializeNpy(NpyArray::fromInt64({0, 255, 7}, {3}, DType::u1)));
  add("npy", "i1", serializeNpy(NpyArray::fromInt64({-128, 127}, {2}, DType::i1)));
  add("npy", "b1", serializeNpy(NpyArray::fromInt64({0, 1, 1}, {3}, DType::b1)));
  add("npy", "u4", serializeNpy(NpyArray::fromInt64({4294967295LL, 0}, {2}, DType::u4)));
  add("npy", "u8", serializeNpy(NpyArray::fromInt64({1, 2}, {1, 2}, DType::u8)));
  add("npy", "unicode", serializeNpy(NpyArray::fromString("male")));
  add("npy", "bytes", serializeNpy(NpyArray::fromString("female", false)));
  add("npy", "empty-rows", serializeNpy(NpyArray::fromDoubles({}, {0, 3})));
  add("npy", "3d", serializeNpy(NpyArray::fromDoubles({1, 2, 3, 4, 5, 6, 7, 8}, {2, 2, 2}, DType::f4)));
  const std::vector<double> six = {1, 2, 3, 4, 5, 6};
  add("npy", "fortran", npyByHand("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }", rawBytes(six)));
  add("npy", "version2", npyByHand("{'descr': '<f8', 'fortran_order': False, 'shape': (6,), }", rawBytes(six), 2));
  add("npy", "version3-python2",
      npyByHand("{'shape': (3L, 2L), 'fortran_order': False, 'descr': '<f8'}", rawBytes(six), 3));
  add("npy", "no-byte-order", npyByHand("{'descr': '=i4', 'fortran_order': False, 'shape': (1,)}", std::string(4, '\1')));
}

NpzArchive mixedArchive() {
  NpzArchive a;
  a["poses"] = NpyArray::fromDoubles({0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, {2, 3});
  a["betas"] = NpyArray::fromDoubles({1, 2}, {2}, DType::f4);
  a["ids"] = NpyArray::fromInt64({1, 2, 3}, {3}, DType::i4);
  a["gender"] = NpyArray::fromString("neutral");
  a["rate"] = NpyArray::fromDoubles({120}, {});
  return a;
}

void npzAndZipSeeds() {
  const NpzArchive a = mixedArchive();
  add("npz", "stored", npzBytes(a));
  add("npz", "deflated", npzBytes(a, true));
  add("npz", "zip64", npzBytes(a, false, true));
  add("npz", "empty", npzBytes({}));
  add("zip", "npz-stored", npzBytes(a));
  add("zip", "npz-deflated-zip64", npzBytes(a, true, true));
  // Members that are not arrays: a folder, a text file, a macOS resource fork.
  const std::string npy = serializeNpy(NpyArray::fromDoubles({1, 2}, {2}));
  for (bool deflate : {false, true}) {
    std::ostringstream out;
    writeZip(out,
             {{"dir/", {}}, {"notes.txt", {"not an array"}}, {"__MACOSX/._x.npy", {"\0\5"}}, {"x.npy", {npy}}},
             deflate, false, 0);
    add(deflate ? "zip" : "npz", deflate ? "other-members-deflated" : "other-members", out.str());
  }
}

void bodyModelSeeds() {
  const BodyModel small = test::randomModel(6, {-1, 0, 1}, 2, 2, 7);
  const auto save = [](const BodyModel& m, const BodyModelFileOptions& o) {
    const std::string path = (fuzz::scratch() / "model.npz").string();
    saveBodyModel(m, path, o);
    return readFile(path);
  };
  add("body_model", "f8-i8", save(small, {false, DType::i8, false}));
  add("body_model", "f4-i4", save(small, {true, DType::i4, false}));
  add("body_model", "u4-root", save(small, {false, DType::u4, false}));
  add("body_model", "deflated", save(small, {true, DType::i8, true}));
  // SMPL's 24-joint tree (joint names by J), 4 vertices, float32.
  add("body_model", "smpl-tree", save(test::randomModel(4, smplSkeleton().parents, 1, 0, 3, 2, true), {true, DType::i4, false}));

  BodyModel d = fuzz::dmplBaseModel();
  d.dmpl_eigvec = test::randomModel(6, {-1, 0, 1}, 3, 3, 5).dmpl_eigvec;
  const std::string path = (fuzz::scratch() / "dmpl.npz").string();
  saveDmpl(d, path, /*compress=*/false);
  add("dmpl", "stored", readFile(path));
  saveDmpl(d, path, /*compress=*/true);
  add("dmpl", "deflated", readFile(path));
  NpzArchive f4;
  f4["eigvec"] = NpyArray::fromDoubles(std::vector<double>(6 * 3 * 1, 0.01), {6, 3, 1}, DType::f4);
  add("dmpl", "f4", npzBytes(f4));
}

void amassSeeds() {
  const std::string path = (fuzz::scratch() / "motion.npz").string();
  Motion walk = test::amassWalk(3, 30);
  saveAmass(walk, path, /*compressed=*/false);
  add("amass", "walk", readFile(path));
  walk.dmpls = RowMatrixXd::Constant(walk.numFrames(), 8, 0.01);
  walk.gender = "female";
  saveAmass(walk, path, /*compressed=*/true);
  add("amass", "walk-dmpls-deflated", readFile(path));
  // SMPL-X layout: 165 pose columns, (1, S) betas, 'mocap_frame_rate', gender as bytes.
  NpzArchive x;
  x["poses"] = NpyArray::fromDoubles(std::vector<double>(2 * 165, 0.05), {2, 165}, DType::f4);
  x["trans"] = NpyArray::fromDoubles({0, 0, 1, 0, 0.1, 1}, {2, 3});
  x["betas"] = NpyArray::fromDoubles(std::vector<double>(10, 0.0), {1, 10});
  x["mocap_frame_rate"] = NpyArray::fromDoubles({60}, {});
  x["gender"] = NpyArray::fromString("b'male'", false);
  add("amass", "smplx", npzBytes(x));
}

void bvhSeeds(const std::string& bvhFile) {
  add("bvh", "smpl-tree", formatBvh(fuzz::jointMapClip()));
  add("bvh", "small",
      "HIERARCHY\r\nROOT Hips\r\n{\r\n  OFFSET 0 0 0\r\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n"
      "  JOINT Spine\r\n  {\r\n    OFFSET 0 1 0\r\n    CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\r\n"
      "    End Site\r\n    {\r\n      OFFSET 0 1 0\r\n    }\r\n  }\r\n  joint Leg leg\r\n  {\r\n    OFFSET 1 -1 0\r\n"
      "    CHANNELS 1 Xrotation\r\n    End Site\r\n    {\r\n      OFFSET 0 -1 0\r\n    }\r\n  }\r\n}\r\n"
      "MOTION\r\nFrames: 2\r\nFrame Time: 0.0083333\r\n0 1 0 0 0 0 0 1 0 0 0 0 0\r\n0.1 1 0 5 -5 90 0 1 0 1 2 3 4\r\n");
  add("bvh", "no-frames", "HIERARCHY\nROOT r\n{\nOFFSET 1 2 3\nCHANNELS 0\n}\nMOTION\nFrames: 0\nFrame Time: 1\n");
  if (bvhFile.empty()) return;
  // A real clip's hierarchy and its first two frames.
  std::ifstream in(bvhFile);
  std::string text, line;
  int frames = -1;
  while (std::getline(in, line)) {
    if (line.rfind("Frames:", 0) == 0) {
      text += "Frames: 2\n";
      continue;
    }
    text += line + "\n";
    if (line.rfind("Frame Time:", 0) == 0) frames = 0;
    else if (frames >= 0 && ++frames == 2) break;
  }
  if (frames == 2) add("bvh", fs::path(bvhFile).stem().string(), text);
}

void jointMapSeeds() {
  add("joint_map", "cmu", readFile(std::string(TRJ_SOURCE_DIR) + "/configs/joint_maps/cmu.json"));
  add("joint_map", "small-z-up",
      R"({"description": "x", "scale": 0.01, "up": "z", "joints": {"pelvis": "Hips", "left_hip": ["A", "LeftUpLeg"], "spine2": null, "head": "Head"}})");
  add("joint_map", "bad-root", R"({"scale": 1, "joints": {"left_hip": "LeftUpLeg"}})");
}

void pc2Seeds() {
  PointCache c;
  c.startFrame = 1;
  c.sampleRate = 0.5;
  const Mesh ico = test::icosphere(0);
  for (int k = 0; k < 2; ++k) c.frames.push_back(test::turnDriftSquash(ico.V, k));
  add("pc2", "icosphere", serializePc2(c));
  PointCache one;
  one.frames.push_back(Vertices::Constant(1, 3, 2.5));
  add("pc2", "one-point", serializePc2(one));
  add("pc2", "empty", serializePc2(PointCache{}));
}

/// The kind of config `text` parses as (the first of configKinds()), or "".
std::string configKind(const std::string& text) {
  for (const auto& [kind, parse] : fuzz::configKinds())
    if (parse(text, {})) return kind;
  return "";
}

void configSeeds() {
  const fs::path configs = fs::path(TRJ_SOURCE_DIR) / "configs";
  for (const auto& e : fs::recursive_directory_iterator(configs)) {
    if (e.path().extension() != ".json" || e.path().parent_path().filename() == "joint_maps") continue;
    const std::string text = readFile(e.path().string());
    std::string kind = configKind(text);
    if (kind.empty()) kind = "train";
    std::string name = fs::relative(e.path(), configs).string();
    std::replace(name.begin(), name.end(), '/', '-');
    add("config", kind + "-" + name, kind + "\n" + text);
  }
  add("config", "train-tiny", "train\n" + test::tinyTrainJson("trj", 3, 8).dump(1));
  add("config", "train-tiny-set",
      "train\nset optim.lr=0.002\nset model.posing_hidden=[8,8]\nset max_steps=5\n" + test::tinyTrainJson("njf", 3, 8).dump());
  add("config", "model-tiny", "model\n" + test::tinyTrainJson("vertex_ode", 3, 8)["model"].dump());
  add("config", "dataset-tiny", "dataset\n" + test::tinyDatasetJson({"walk", "hop"}).dump());
  add("config", "eval-defaults", "eval\n" + configToJson(EvalConfig{}).dump());
  add("config", "retarget-defaults", "retarget\n" + configToJson(RetargetConfig{}).dump());
}

// Mesh files of every format the mesh harness reads, the first byte picking it
// (fuzz::meshHarnessExtensions()); the binary ones written by assimp's exporters.
void meshSeeds() {
  const Mesh ico = test::icosphere(0);
  const auto& exts = fuzz::meshHarnessExtensions();
  auto tagged = [&](const std::string& ext, const std::string& bytes) {
    const size_t k = size_t(std::find(exts.begin(), exts.end(), ext) - exts.begin());
    return std::string(1, char(k)) + bytes;
  };
  std::ostringstream ply, off, stl;
  ply << "ply\nformat ascii 1.0\nelement vertex " << ico.numVertices()
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << ico.numFaces()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  off << "OFF\n" << ico.numVertices() << " " << ico.numFaces() << " 0\n";
  for (int v = 0; v < ico.numVertices(); ++v) {
    ply << ico.V(v, 0) << " " << ico.V(v, 1) << " " << ico.V(v, 2) << "\n";
    off << ico.V(v, 0) << " " << ico.V(v, 1) << " " << ico.V(v, 2) << "\n";
  }
  stl << "solid ico\n";
  for (int f = 0; f < ico.numFaces(); ++f) {
    ply << "3 " << ico.F(f, 0) << " " << ico.F(f, 1) << " " << ico.F(f, 2) << "\n";
    off << "3 " << ico.F(f, 0) << " " << ico.F(f, 1) << " " << ico.F(f, 2) << "\n";
    stl << "facet normal 0 0 1\nouter loop\n";
    for (int j = 0; j < 3; ++j) stl << "vertex " << ico.V(ico.F(f, j), 0) << " " << ico.V(ico.F(f, j), 1) << " " << ico.V(ico.F(f, j), 2) << "\n";
    stl << "endloop\nendfacet\n";
  }
  stl << "endsolid ico\n";
  add("mesh", "ply", tagged(".ply", ply.str()));
  add("mesh", "off", tagged(".off", off.str()));
  add("mesh", "stl", tagged(".stl", stl.str()));
  // GLB, ASCII FBX, Collada, binary PLY and STL: assimp's exporters.
  const auto scene = test::sceneOf({{"ico", ico}});
  Assimp::Exporter exporter;
  for (const auto& [id, ext] : std::vector<std::pair<std::string, std::string>>{
           {"glb2", ".glb"}, {"fbxa", ".fbx"}, {"collada", ".dae"}, {"plyb", ".ply"}, {"stlb", ".stl"}}) {
    const aiExportDataBlob* blob = exporter.ExportToBlob(scene.get(), id);
    if (!blob) throw std::runtime_error("assimp cannot export " + id + ": " + exporter.GetErrorString());
    add("mesh", id, tagged(ext, std::string(static_cast<const char*>(blob->data), blob->size)));
  }
}

void datasetSeeds() {
  const std::string manifest = fuzz::writeTinyDataset((fuzz::scratch() / "dataset").string());
  add("dataset", "tiny", readFile(manifest));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s <out folder> [a BVH file]\n", argv[0]);
    return 1;
  }
  fuzz::initialize();
  try {
    objSeeds();
    npySeeds();
    npzAndZipSeeds();
    bodyModelSeeds();
    amassSeeds();
    bvhSeeds(argc > 2 ? argv[2] : "");
    jointMapSeeds();
    pc2Seeds();
    configSeeds();
    datasetSeeds();
    meshSeeds();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_corpus: %s\n", e.what());
    return 3;
  }
  for (const auto& entry : fuzz::entryPoints()) {
    const fs::path dir = fs::path(argv[1]) / entry.name;
    fs::create_directories(dir);
    int accepted = 0;
    for (const auto& [name, bytes] : seeds[entry.name]) {
      std::ofstream(dir / ("seed-" + name), std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
      accepted += entry.run(bytes);  // a broken contract throws here already
    }
    std::printf("%-11s %3zu seeds, %3d accepted by the reader\n", entry.name, seeds[entry.name].size(), accepted);
  }
  return 0;
}
