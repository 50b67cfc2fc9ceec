#include "trj/io/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <type_traits>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/io/npy.hpp"

namespace fs = std::filesystem;

namespace trj {

Vertices Sequence::frame(int t) const {
  const int V = rest.numVertices();
  Vertices X(V, 3);
  const float* p = vertices.data() + size_t(t) * V * 3;
  for (int i = 0; i < V * 3; ++i) X.data()[i] = p[i];
  return X;
}

std::vector<int> Dataset::select(const std::string& split, const std::string& category) const {
  std::vector<int> out;
  for (size_t i = 0; i < sequences.size(); ++i)
    if ((split.empty() || sequences[i].split == split) && (category.empty() || sequences[i].category == category))
      out.push_back(int(i));
  return out;
}

std::vector<std::string> Dataset::categories() const {
  std::vector<std::string> out;
  for (const auto& s : sequences)
    if (std::find(out.begin(), out.end(), s.category) == out.end()) out.push_back(s.category);
  return out;
}

namespace {
const nlohmann::json& need(const nlohmann::json& j, const std::string& key, const std::string& where) {
  auto it = j.find(key);
  if (it == j.end()) throw InputError(where, "missing key '" + key + "'");
  return *it;
}
// An int, or nothing for what an int cannot hold: nlohmann's get<int> wraps a large
// integer and converts a double out of range with undefined behaviour. Whole-number
// doubles (2.0) are ints; fractions and booleans are not.
std::optional<int> asInt(const nlohmann::json& v) {
  constexpr int lo = std::numeric_limits<int>::min(), hi = std::numeric_limits<int>::max();
  if (v.is_number_unsigned()) return v.get<uint64_t>() <= uint64_t(hi) ? std::optional<int>(int(v.get<uint64_t>())) : std::nullopt;
  if (v.is_number_integer()) {
    const int64_t i = v.get<int64_t>();
    return i >= lo && i <= hi ? std::optional<int>(int(i)) : std::nullopt;
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    return d >= lo && d <= hi && d == std::floor(d) ? std::optional<int>(int(d)) : std::nullopt;
  }
  return std::nullopt;
}
template <typename T>
T get(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto& v = need(j, key, where);
  if constexpr (std::is_same_v<T, int>) {
    if (const auto i = asInt(v)) return *i;
    throw InputError(where, "key '" + key + "' must be a 32-bit integer, got " + v.dump());
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    std::vector<int> out;
    const auto bad = [&] { return InputError(where, "key '" + key + "' must be a list of 32-bit integers, got " + v.dump()); };
    if (!v.is_array()) throw bad();
    for (const auto& e : v) {
      const auto i = asInt(e);
      if (!i) throw bad();
      out.push_back(*i);
    }
    return out;
  } else {
    if constexpr (std::is_same_v<T, double>)
      if (!v.is_number()) throw InputError(where, "key '" + key + "' has the wrong type: " + v.dump());
    try {
      return v.get<T>();
    } catch (const nlohmann::json::exception&) {
      throw InputError(where, "key '" + key + "' has the wrong type: " + v.dump());
    }
  }
}
}  // namespace

Dataset openDataset(const std::string& folder) {
  std::string path = (fs::path(folder) / "manifest.json").string();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(folder, "no such dataset folder");
  if (!fs::exists(path, ec)) throw InputError(folder, "not a trj dataset (no manifest.json)");
  Dataset d;
  d.folder = folder;
  try {
    d.manifest = nlohmann::json::parse(readFile(path));
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for a number such as 1e999
    throw InputError(path, std::string("invalid JSON: ") + e.what());
  }
  const auto& m = d.manifest;
  if (!m.is_object() || !m.contains("format") || m.at("format") != "trj-dataset")
    throw InputError(path, "not a trj dataset manifest (key 'format' must be \"trj-dataset\")");
  int version = get<int>(m, "version", path);
  if (version != kDatasetVersion)
    throw InputError(path, "dataset version " + std::to_string(version) + " is not supported (this trj reads version " +
                               std::to_string(kDatasetVersion) + ")");
  const auto& sk = need(m, "skeleton", path);
  d.skeleton.names = get<std::vector<std::string>>(sk, "names", path + ": skeleton");
  d.skeleton.parents = get<std::vector<int>>(sk, "parents", path + ": skeleton");
  if (d.skeleton.names.size() != d.skeleton.parents.size())
    throw InputError(path, "skeleton names and parents differ in length");
  validateParents(d.skeleton.parents, path + ": skeleton");
  const auto& seqs = need(m, "sequences", path);
  if (!seqs.is_array() || seqs.empty()) throw InputError(path, "key 'sequences' must be a non-empty list");
  for (size_t i = 0; i < seqs.size(); ++i) {
    std::string where = path + ": sequences[" + std::to_string(i) + "]";
    const auto& s = seqs[i];
    SequenceInfo info;
    info.file = get<std::string>(s, "file", where);
    info.name = get<std::string>(s, "name", where);
    info.category = get<std::string>(s, "category", where);
    info.subject = get<std::string>(s, "subject", where);
    info.split = get<std::string>(s, "split", where);
    info.frames = get<int>(s, "frames", where);
    info.vertices = get<int>(s, "vertices", where);
    info.faces = get<int>(s, "faces", where);
    info.fps = get<double>(s, "fps", where);
    if (info.frames < 1 || info.vertices < 3 || info.faces < 1 || !(info.fps > 0))
      throw InputError(where, "frames, vertices, faces and fps must be positive");
    if (info.file.find("..") != std::string::npos || fs::path(info.file).is_absolute())
      throw InputError(where, "file '" + info.file + "' must be a path inside the dataset folder");
    if (!fs::exists(fs::path(folder) / info.file, ec))
      throw InputError(where, "file '" + info.file + "' does not exist");
    d.sequences.push_back(info);
  }
  return d;
}

Sequence loadSequence(const Dataset& d, int index) {
  TRJ_ASSERT(index >= 0 && index < int(d.sequences.size()), "sequence index out of range");
  const SequenceInfo& info = d.sequences[size_t(index)];
  std::string path = (fs::path(d.folder) / info.file).string();
  const NpzReader npz(path);
  const int T = info.frames, V = info.vertices, F = info.faces, J = d.skeleton.numJoints();
  Sequence s;
  s.name = info.name;
  s.category = info.category;
  s.subject = info.subject;
  s.split = info.split;
  s.fps = info.fps;
  s.parents = d.skeleton.parents;
  s.rest.V = npz.matrix("rest_vertices", {V, 3});
  const std::vector<int64_t> f = npz.integers("faces", {F, 3});
  s.rest.F.resize(F, 3);
  for (size_t i = 0; i < f.size(); ++i) {
    if (f[i] < 0 || f[i] >= V)
      throw InputError(npz.where("faces"), "index " + std::to_string(f[i]) + " is out of range (the rest mesh has " +
                                               std::to_string(V) + " vertices)");
    s.rest.F.data()[i] = int(f[i]);
  }
  s.vertices = npz.floats("vertices", {T, V, 3});
  s.poses = npz.matrix("poses", {T, 3 * J});
  s.rootOrient = npz.matrix("root_orient", {T, 3});
  s.trans = npz.matrix("trans", {T, 3});
  const std::vector<double> b = npz.doubles("betas", {NpzReader::kAny});
  s.betas = Eigen::Map<const Eigen::VectorXd>(b.data(), Eigen::Index(b.size()));
  return s;
}

DatasetWriter::DatasetWriter(std::string folder, Skeleton skeleton, nlohmann::json extra, bool overwrite)
    : folder_(std::move(folder)), skeleton_(std::move(skeleton)), extra_(std::move(extra)), overwrite_(overwrite) {
  std::error_code ec;
  if (fs::exists(fs::path(folder_) / "manifest.json", ec) && !overwrite_)
    throw OutputExists(folder_, "already holds a dataset (pass --overwrite to replace it)");
  fs::create_directories(fs::path(folder_) / "sequences", ec);
  if (ec) throw RuntimeFailure(folder_ + ": cannot create folder: " + ec.message());
}

void DatasetWriter::add(const Sequence& s, bool compress) {
  const int T = s.frames(), V = s.rest.numVertices(), F = s.rest.numFaces();
  TRJ_ASSERT(s.vertices.size() == size_t(T) * V * 3, "sequence vertices must be T * V * 3");
  std::string file = "sequences/" + s.name + ".npz";
  NpzArchive a;
  a["rest_vertices"] = NpyArray::fromMatrix(s.rest.V, DType::f4);
  a["faces"] = NpyArray::fromMatrix(s.rest.F, DType::i4);
  std::vector<double> v(s.vertices.begin(), s.vertices.end());
  a["vertices"] = NpyArray::fromDoubles(v, {T, V, 3}, DType::f4);
  a["poses"] = NpyArray::fromMatrix(s.poses);
  a["root_orient"] = NpyArray::fromMatrix(s.rootOrient);
  a["trans"] = NpyArray::fromMatrix(s.trans);
  a["betas"] = NpyArray::fromDoubles(std::vector<double>(s.betas.data(), s.betas.data() + s.betas.size()),
                                     {int64_t(s.betas.size())});
  a["parents"] = NpyArray::fromInt64(std::vector<int64_t>(skeleton_.parents.begin(), skeleton_.parents.end()),
                                     {int64_t(skeleton_.parents.size())}, DType::i4);
  a["fps"] = NpyArray::fromDoubles({s.fps}, {});
  a["category"] = NpyArray::fromString(s.category);
  a["subject"] = NpyArray::fromString(s.subject);
  a["split"] = NpyArray::fromString(s.split);
  writeNpz((fs::path(folder_) / file).string(), a, compress);
  infos_.push_back({file, s.name, s.category, s.subject, s.split, T, V, F, s.fps});
}

std::string DatasetWriter::finish() {
  nlohmann::json m = extra_;
  m["format"] = "trj-dataset";
  m["version"] = kDatasetVersion;
  m["skeleton"] = {{"names", skeleton_.names}, {"parents", skeleton_.parents}};
  m["units"] = "metres";
  m["up"] = "+y";
  m["sequences"] = nlohmann::json::array();
  std::set<std::string> written;
  for (const auto& i : infos_) {
    m["sequences"].push_back({{"file", i.file}, {"name", i.name}, {"category", i.category},
                              {"subject", i.subject}, {"split", i.split}, {"frames", i.frames},
                              {"vertices", i.vertices}, {"faces", i.faces}, {"fps", i.fps}});
    written.insert(fs::path(i.file).filename().string());
  }
  std::string path = (fs::path(folder_) / "manifest.json").string();
  writeFileAtomic(path, m.dump(1) + "\n");
  if (overwrite_) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::path(folder_) / "sequences", ec))
      if (e.path().extension() == ".npz" && !written.count(e.path().filename().string())) fs::remove(e.path(), ec);
  }
  return path;
}

nlohmann::json describeDataset(const Dataset& d) {
  std::map<std::string, std::map<std::string, int>> bySplit;
  std::set<std::string> subjects;
  long frames = 0;
  for (const auto& s : d.sequences) {
    bySplit[s.split][s.category]++;
    subjects.insert(s.subject);
    frames += s.frames;
  }
  const auto source = d.manifest.find("source");  // any JSON in a manifest; a string here
  nlohmann::json j = {{"kind", "dataset"},       {"folder", d.folder},
                      {"version", kDatasetVersion}, {"sequences", d.sequences.size()},
                      {"subjects", subjects.size()}, {"frames", frames},
                      {"joints", d.skeleton.numJoints()},
                      {"source", source != d.manifest.end() && source->is_string() ? source->get<std::string>() : ""}};
  if (!d.sequences.empty()) {
    j["vertices"] = d.sequences[0].vertices;
    j["faces"] = d.sequences[0].faces;
    j["fps"] = d.sequences[0].fps;
  }
  j["splits"] = bySplit;
  return j;
}

}  // namespace trj
