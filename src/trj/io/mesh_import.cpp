#include "trj/io/mesh_import.hpp"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <limits>
#include <map>
#include <utility>

#include <nlohmann/json.hpp>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/core/memory.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/off.hpp"
#include "trj/io/ply.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {

struct Format {
  const char* extension;
  const char* name;
};

// The formats and the names summaries give them.
const Format kFormats[] = {{".obj", "OBJ"},  {".fbx", "FBX"}, {".gltf", "glTF"},   {".glb", "glTF"},
                           {".ply", "PLY"},  {".stl", "STL"}, {".off", "OFF"},     {".dae", "Collada"}};

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

const char* formatOf(const std::string& extension) {
  for (const Format& f : kFormats)
    if (extension == f.extension) return f.name;
  return nullptr;
}

std::string unitName(double metresPerUnit) {
  struct U {
    double m;
    const char* name;
  };
  for (const U& u : {U{1, "metres"}, U{0.01, "centimetres"}, U{0.001, "millimetres"}, U{0.0254, "inches"},
                     U{0.3048, "feet"}, U{0.1, "decimetres"}, U{1000, "kilometres"}})
    if (std::abs(metresPerUnit / u.m - 1) < 1e-6) return u.name;
  char buf[64];
  std::snprintf(buf, sizeof buf, "units of %g m", metresPerUnit);
  return buf;
}

/// The rotation turning `axis` ("+z", ...) to +Y with the least turn (about X for
/// the Z axes, about Z for the X axes), as a matrix on column vectors.
Eigen::Matrix3d rotationToYUp(const std::string& axis) {
  Eigen::Matrix3d R;
  if (axis == "+y") R.setIdentity();
  else if (axis == "-y") R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  else if (axis == "+z") R << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  else if (axis == "-z") R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  else if (axis == "+x") R << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  else R << 0, 1, 0, -1, 0, 0, 0, 0, 1;  // "-x"
  return R;
}

const char* const kAxes[] = {"+y", "-y", "+z", "-z", "+x", "-x"};

std::string normaliseAxis(std::string a) {
  a = lower(a);
  if (a == "x" || a == "y" || a == "z") a = "+" + a;
  return a;
}

/// What the file says about its unit and up axis (FBX's GlobalSettings as assimp's
/// scene metadata gives them). Collada's <unit> and <up_axis> assimp applies itself.
void readFileFrame(const aiScene& scene, const std::string& format, ImportedMesh& out) {
  out.metresPerUnit = 1;
  out.unitsAssumed = true;
  out.upAxis = "+y";
  out.upAxisAssumed = true;
  if (format == "glTF") {
    out.unitsAssumed = out.upAxisAssumed = false;
    out.units = "metres (glTF's unit)";
    out.upAxisSource = "glTF's convention";
    return;
  }
  if (format == "Collada") {
    out.unitsAssumed = out.upAxisAssumed = false;
    out.units = "metres (the file's <unit> converted by the importer)";
    out.upAxisSource = "the file's <up_axis>, turned Y up by the importer";
    return;
  }
  if (format == "FBX" && scene.mMetaData) {
    float cmPerUnit = 0;
    double cmPerUnitD = 0;
    if (scene.mMetaData->Get("UnitScaleFactor", cmPerUnit)) cmPerUnitD = cmPerUnit;
    else scene.mMetaData->Get("UnitScaleFactor", cmPerUnitD);
    if (std::isfinite(cmPerUnitD) && cmPerUnitD > 0) {
      out.metresPerUnit = cmPerUnitD / 100.0;
      out.unitsAssumed = false;
      char buf[48];
      std::snprintf(buf, sizeof buf, " (FBX UnitScaleFactor %g)", cmPerUnitD);
      out.units = unitName(out.metresPerUnit) + buf;
    }
    int32_t up = -1, sign = 1;
    if (scene.mMetaData->Get("UpAxis", up) && up >= 0 && up <= 2) {
      scene.mMetaData->Get("UpAxisSign", sign);
      out.upAxis = std::string(sign < 0 ? "-" : "+") + char('x' + up);
      out.upAxisAssumed = false;
      out.upAxisSource = "FBX GlobalSettings UpAxis " + std::to_string(up) + ", UpAxisSign " + std::to_string(sign);
    }
  }
  if (out.unitsAssumed) out.units = "metres (assumed: the file states no unit; key 'mesh.units' sets it)";
  if (out.upAxisAssumed) out.upAxisSource = "assumed: the file states no up axis; key 'mesh.up_axis' sets it";
}

std::string plural(size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

/// Every triangle mesh the scene graph places, with its world transform applied,
/// merged (or the ones named `name`).
ImportedMesh flattenScene(const aiScene& scene, const std::string& where, const std::string& name) {
  ImportedMesh out;
  struct Item {
    const aiNode* node;
    aiMatrix4x4 world;
    int depth;
  };
  std::vector<Item> stack;
  if (scene.mRootNode) stack.push_back({scene.mRootNode, scene.mRootNode->mTransformation, 0});
  std::vector<std::string> names;  // what the file offers, for the error message
  size_t bones = 0, skipped = 0, parts = 0, visited = 0;
  std::vector<Eigen::RowVector3d> V;
  std::vector<Eigen::RowVector3i> F;
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    if (++visited > 1000000 || it.depth > 10000) throw InputError(where, "a scene graph too large or too deep to be a mesh file");
    const aiNode& node = *it.node;
    const std::string nodeName = node.mName.C_Str();
    for (unsigned k = 0; node.mMeshes && k < node.mNumMeshes; ++k) {
      if (node.mMeshes[k] >= scene.mNumMeshes || !scene.mMeshes || !scene.mMeshes[node.mMeshes[k]])
        throw InputError(where, "node '" + nodeName + "' refers to a mesh the file does not have");
      const aiMesh& m = *scene.mMeshes[node.mMeshes[k]];
      const std::string meshName = m.mName.C_Str();
      const std::string label = !meshName.empty() ? meshName : !nodeName.empty() ? nodeName : "mesh " + std::to_string(node.mMeshes[k]);
      if (std::find(names.begin(), names.end(), label) == names.end()) names.push_back(label);
      if (!name.empty() && name != meshName && name != nodeName) continue;
      if ((m.mNumVertices > 0 && !m.mVertices) || (m.mNumFaces > 0 && !m.mFaces))
        throw InputError(where, label + ": the importer gave a mesh without its vertex or face arrays");
      // Polygons are fanned into triangles here (assimp's own triangulation asserts on
      // some malformed faces and aborts the process: found by fuzzing); points and
      // lines are left out.
      const size_t base = V.size();
      if (base + m.mNumVertices > size_t(std::numeric_limits<int>::max() / 4))
        throw InputError(where, "more vertices than trj can index");
      std::vector<Eigen::RowVector3i> triangles;
      for (unsigned f = 0; f < m.mNumFaces; ++f) {
        const aiFace& face = m.mFaces[f];
        if (face.mNumIndices < 3) continue;
        if (!face.mIndices) throw InputError(where, label + ": a face without its indices");
        for (unsigned j = 0; j < face.mNumIndices; ++j)
          if (face.mIndices[j] >= m.mNumVertices)
            throw InputError(where, label + ": face " + std::to_string(f + 1) + " uses vertex " + std::to_string(face.mIndices[j] + 1) +
                                        ", but the mesh has " + std::to_string(m.mNumVertices));
        for (unsigned j = 1; j + 1 < face.mNumIndices; ++j)
          triangles.emplace_back(int(base + face.mIndices[0]), int(base + face.mIndices[j]), int(base + face.mIndices[j + 1]));
      }
      if (triangles.empty()) {
        ++skipped;
        continue;
      }
      bones += m.mNumBones;
      for (unsigned v = 0; v < m.mNumVertices; ++v) {
        const aiVector3D p = it.world * m.mVertices[v];
        V.emplace_back(p.x, p.y, p.z);
      }
      F.insert(F.end(), triangles.begin(), triangles.end());
      const size_t nTriangles = triangles.size();
      ++parts;
      out.meshesUsed.push_back(label + ": " + plural(m.mNumVertices, "vertex", "vertices") + ", " +
                               plural(nTriangles, "triangle", "triangles"));
    }
    for (unsigned c = node.mChildren ? node.mNumChildren : 0; c-- > 0;)  // children in order: pushed reversed
      if (node.mChildren[c]) stack.push_back({node.mChildren[c], it.world * node.mChildren[c]->mTransformation, it.depth + 1});
  }
  if (!name.empty() && parts == 0) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
    throw InputError(where, "no mesh or node named '" + name + "' with triangles" +
                                (list.empty() ? std::string(" (the file has no meshes)") : " (the file has " + list + ")"));
  }
  if (F.empty()) throw InputError(where, "no triangles (the file holds no surface mesh)");
  if (parts > 1) out.notes.push_back("merged " + std::to_string(parts) + " meshes into one (key 'mesh.name' takes one of them)");
  if (skipped > 0) out.notes.push_back("ignored " + plural(skipped, "mesh", "meshes") + " of points or lines only");
  if (bones > 0)
    out.notes.push_back("the file has a skeleton and skinning weights (" + plural(bones, "bone", "bones") +
                        "): ignored, trj animates without a rig");
  if (scene.mNumAnimations > 0)
    out.notes.push_back("the file has " + plural(scene.mNumAnimations, "animation", "animations") + ": ignored");
  out.mesh.V.resize(Eigen::Index(V.size()), 3);
  for (size_t i = 0; i < V.size(); ++i) {
    out.mesh.V.row(Eigen::Index(i)) = V[i];
    if (!V[i].allFinite()) throw InputError(where, "vertex " + std::to_string(i + 1) + " has a non-finite coordinate");
  }
  out.mesh.F.resize(Eigen::Index(F.size()), 3);
  for (size_t f = 0; f < F.size(); ++f) out.mesh.F.row(Eigen::Index(f)) = F[f];
  return out;
}

ImportedMesh readWithAssimpHere(const std::string* path, std::string_view bytes, const std::string& extension,
                                const std::string& where, const std::string& format, const std::string& name) {
  Assimp::Importer importer;
  // No post-processing: Debian's assimp keeps its assertions, and its triangulation and
  // validation steps abort the process on some malformed scenes. trj triangulates and
  // checks every index itself (flattenScene).
  const unsigned flags = 0;
  const aiScene* scene = nullptr;
  {
    // assimp's crashes are expected here (this runs in the importer's child process):
    // what it or a sanitizer would print goes nowhere while it reads. trj's own code
    // after it (flattenScene) prints as usual.
    struct SilencedStderr {
      int saved = ::dup(2);
      SilencedStderr() {
        if (const int devnull = ::open("/dev/null", O_WRONLY); devnull >= 0) ::dup2(devnull, 2), ::close(devnull);
      }
      ~SilencedStderr() {
        if (saved >= 0) ::dup2(saved, 2), ::close(saved);
      }
    } quiet;
    try {
      scene = path ? importer.ReadFile(*path, flags)
                   : importer.ReadFileFromMemory(bytes.data(), bytes.size(), flags, extension.c_str() + 1);
    } catch (const std::bad_alloc&) {
      throw RuntimeFailure(where + ": out of memory while reading the mesh");
    } catch (const std::exception& e) {
      throw InputError(where, std::string("cannot read it as ") + format + ": " + e.what());
    }
  }
  if (!scene) {
    std::string msg = importer.GetErrorString();
    msg = msg.substr(0, msg.find('\n'));
    throw InputError(where, "cannot read it as " + format + (msg.empty() ? std::string() : ": " + msg));
  }
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)
    throw InputError(where, "the " + format + " importer read an incomplete scene (no usable mesh)");
  ImportedMesh out = flattenScene(*scene, where, name);
  out.format = format;
  readFileFrame(*scene, format, out);
  return out;
}


// ---- assimp in a child process ---------------------------------------------------
//
// assimp's readers are Debian's compiled library, and on malformed files some of them
// loop forever, abort on an assertion or read out of bounds (docs/fuzzing.md lists
// what fuzzing found). trj cannot fix them, so it runs them where they cannot take
// trj down: a forked child reads the file and flattens the scene, and sends the mesh
// back through a pipe. A child that crashes, runs past its time (TRJ_IMPORT_TIMEOUT
// seconds, default 120) or its memory is an InputError naming the file.

void writeAll(int fd, const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t k = ::write(fd, p, n);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) ::_exit(4);
    p += k, n -= size_t(k);
  }
}

/// The child's side: read, flatten, send. Never returns.
[[noreturn]] void importInChild(int fd, const std::string* path, std::string_view bytes, const std::string& extension,
                                const std::string& where, const std::string& format, const std::string& name) {
  nlohmann::json head;
  ImportedMesh m;
  try {
    m = readWithAssimpHere(path, bytes, extension, where, format, name);
    head = {{"ok", true},           {"format", m.format},          {"metres", m.metresPerUnit},
            {"units", m.units},     {"units_assumed", m.unitsAssumed}, {"up", m.upAxis},
            {"up_source", m.upAxisSource}, {"up_assumed", m.upAxisAssumed}, {"meshes", m.meshesUsed},
            {"notes", m.notes},     {"V", m.mesh.numVertices()},   {"F", m.mesh.numFaces()}};
  } catch (const Error& e) {
    head = {{"ok", false}, {"code", int(e.code())}, {"message", e.what()}};
  } catch (const std::bad_alloc&) {
    head = {{"ok", false}, {"code", int(ExitCode::runtime)}, {"message", where + ": out of memory while reading the mesh"}};
  } catch (const std::exception& e) {
    head = {{"ok", false}, {"code", int(ExitCode::bad_input)}, {"message", where + ": cannot read it as " + format + ": " + e.what()}};
  }
  const std::string text = head.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  const uint64_t n = text.size();
  writeAll(fd, &n, sizeof n);
  writeAll(fd, text.data(), text.size());
  if (head["ok"]) {
    writeAll(fd, m.mesh.V.data(), size_t(m.mesh.V.size()) * sizeof(double));
    writeAll(fd, m.mesh.F.data(), size_t(m.mesh.F.size()) * sizeof(int));
  }
  ::close(fd);
  ::_exit(0);
}

ImportedMesh readWithAssimp(const std::string* path, std::string_view bytes, const std::string& extension,
                            const std::string& where, const std::string& format, const std::string& name) {
  double timeout = 120;
  if (const char* t = std::getenv("TRJ_IMPORT_TIMEOUT")) {
    const double v = std::atof(t);
    if (v > 0) timeout = v;
  }
  int fds[2];
  if (::pipe(fds) != 0) throw RuntimeFailure(where + ": cannot start the mesh importer: " + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]), ::close(fds[1]);
    throw RuntimeFailure(where + ": cannot start the mesh importer: " + std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fds[0]);
    // The parent's crash handlers (a sanitizer's, libFuzzer's) are not the child's: a
    // crash in assimp ends the child by its signal, which the parent reports.
    for (int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
    importInChild(fds[1], path, bytes, extension, where, format, name);
  }
  ::close(fds[1]);
  // Everything the child sends, until it closes the pipe or the time is up.
  std::string got;
  const auto start = std::chrono::steady_clock::now();
  bool timedOut = false;
  char buf[65536];
  while (true) {
    const double left = timeout - std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (left <= 0) {
      timedOut = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, int(std::min(left, 1.0) * 1000) + 1);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    const ssize_t k = ::read(fds[0], buf, sizeof buf);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) break;
    got.append(buf, size_t(k));
  }
  ::close(fds[0]);
  if (timedOut) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const std::string reader = "the " + format + " importer (assimp)";
  if (timedOut)
    throw InputError(where, reader + " did not finish in " + std::to_string(int(timeout)) + " s (TRJ_IMPORT_TIMEOUT); the file is malformed or too large");
  if (WIFSIGNALED(status))
    throw InputError(where, reader + " crashed on this file (signal " + std::to_string(WTERMSIG(status)) + "): it is malformed");
  uint64_t n = 0;
  if (got.size() < sizeof n) throw InputError(where, reader + " ended without a result (exit " + std::to_string(WEXITSTATUS(status)) + ")");
  std::memcpy(&n, got.data(), sizeof n);
  if (n > got.size() - sizeof n) throw InputError(where, reader + " sent a truncated result");
  const nlohmann::json head = nlohmann::json::parse(got.substr(sizeof n, n));
  if (!head.at("ok").get<bool>()) {
    const std::string message = head.at("message").get<std::string>();
    if (head.at("code").get<int>() == int(ExitCode::runtime)) throw RuntimeFailure(message);
    throw InputError(message);
  }
  ImportedMesh out;
  out.format = head.at("format").get<std::string>();
  out.metresPerUnit = head.at("metres").get<double>();
  out.units = head.at("units").get<std::string>();
  out.unitsAssumed = head.at("units_assumed").get<bool>();
  out.upAxis = head.at("up").get<std::string>();
  out.upAxisSource = head.at("up_source").get<std::string>();
  out.upAxisAssumed = head.at("up_assumed").get<bool>();
  out.meshesUsed = head.at("meshes").get<std::vector<std::string>>();
  out.notes = head.at("notes").get<std::vector<std::string>>();
  const int64_t nv = head.at("V").get<int64_t>(), nf = head.at("F").get<int64_t>();
  const size_t need = sizeof n + n + size_t(nv) * 3 * sizeof(double) + size_t(nf) * 3 * sizeof(int);
  if (nv < 0 || nf < 0 || got.size() != need) throw InputError(where, reader + " sent a truncated result");
  out.mesh.V.resize(nv, 3);
  out.mesh.F.resize(nf, 3);
  std::memcpy(out.mesh.V.data(), got.data() + sizeof n + n, size_t(nv) * 3 * sizeof(double));
  std::memcpy(out.mesh.F.data(), got.data() + sizeof n + n + size_t(nv) * 3 * sizeof(double), size_t(nf) * 3 * sizeof(int));
  return out;
}

ImportedMesh finish(ImportedMesh out, const MeshImportOptions& o, const std::string& where) {
  if (o.units != "auto") {
    const double m = metresPerUnitOf(o.units);
    if (m <= 0) throw InputError(where, "key 'mesh.units': '" + o.units + "' is not one of auto, m, cm, mm, in, ft");
    out.metresPerUnit = m;
    out.unitsAssumed = false;
    out.units = unitName(m) + " (key 'mesh.units')";
  }
  if (o.upAxis != "auto") {
    const std::string a = normaliseAxis(o.upAxis);
    if (std::find(std::begin(kAxes), std::end(kAxes), a) == std::end(kAxes))
      throw InputError(where, "key 'mesh.up_axis': '" + o.upAxis + "' is not one of auto, +y, -y, +z, -z, +x, -x");
    out.upAxis = a;
    out.upAxisAssumed = false;
    out.upAxisSource = "key 'mesh.up_axis'";
  }
  out.toYUp = rotationToYUp(out.upAxis);
  return out;
}

/// OBJ, PLY and OFF files hold one mesh: a mesh name cannot pick one.
void refuseMeshName(const MeshImportOptions& o, const std::string& where) {
  if (!o.name.empty())
    throw InputError(where, "key 'mesh.name': OBJ, PLY and OFF files are read as one mesh (OBJ groups are not told apart)");
}

/// An OBJ, PLY or OFF read by trj's own reader: one mesh, in the file's vertex order.
ImportedMesh ownImport(Mesh mesh, const std::string& label, const std::string& format) {
  ImportedMesh out;
  out.mesh = std::move(mesh);
  out.format = format;
  out.units = "metres (assumed: " + format + " files state no unit; key 'mesh.units' sets it)";
  out.upAxisSource = "assumed: " + format + " files state no up axis; key 'mesh.up_axis' sets it";
  out.meshesUsed.push_back(label + ": " + plural(size_t(out.mesh.numVertices()), "vertex", "vertices") + ", " +
                           plural(size_t(out.mesh.numFaces()), "triangle", "triangles"));
  return out;
}

std::string extensionOf(const std::string& path) { return lower(fs::path(path).extension().string()); }

const char* requireFormat(const std::string& extension, const std::string& where) {
  const char* format = formatOf(extension);
  if (!format) {
    std::string list;
    for (const auto& e : meshFileExtensions()) list += (list.empty() ? "" : ", ") + e;
    throw InputError(where, "not a mesh file trj reads (" + (extension.empty() ? std::string("no extension") : extension) +
                                "; expected " + list + ")");
  }
  return format;
}

}  // namespace

const std::vector<std::string>& meshFileExtensions() {
  static const std::vector<std::string> list = [] {
    std::vector<std::string> l;
    for (const Format& f : kFormats) l.push_back(f.extension);
    return l;
  }();
  return list;
}

double metresPerUnitOf(const std::string& units) {
  static const std::map<std::string, double> known{{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"in", 0.0254}, {"ft", 0.3048}};
  const auto it = known.find(lower(units));
  return it == known.end() ? 0.0 : it->second;
}

ImportedMesh readMesh(const std::string& path, const MeshImportOptions& options) {
  const std::string extension = extensionOf(path);
  const std::string format = requireFormat(extension, path);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a folder, expected a mesh file");
  ImportedMesh out;
  if (format == "OBJ") {
    refuseMeshName(options, path);
    out = ownImport(readObj(path), fs::path(path).filename().string(), format);
  } else if (format == "PLY" || format == "OFF") {
    refuseMeshName(options, path);
    const std::string bytes = readFile(path);
    out = ownImport(format == "PLY" ? parsePly(bytes, path) : parseOff(bytes, path), fs::path(path).filename().string(), format);
  } else {
    const uintmax_t size = fs::file_size(path, ec);
    // assimp's scene and its post-processing copies: some tens of bytes per byte read
    if (!ec) requireMemory(24.0 * double(size), path, "to read this " + format + " file");
    out = readWithAssimp(&path, {}, extension, path, format, options.name);
  }
  return finish(std::move(out), options, path);
}

ImportedMesh readMeshFromMemory(std::string_view bytes, const std::string& extensionIn, const std::string& where,
                                const MeshImportOptions& options) {
  const std::string extension = lower(extensionIn);
  const std::string format = requireFormat(extension, where);
  requireMemory(24.0 * double(bytes.size()), where, "to read this " + format + " file");
  ImportedMesh out;
  if (format == "OBJ") {
    refuseMeshName(options, where);
    out = ownImport(parseObj(std::string(bytes), where), where, format);
  } else if (format == "PLY" || format == "OFF") {
    refuseMeshName(options, where);
    out = ownImport(format == "PLY" ? parsePly(bytes, where) : parseOff(bytes, where), where, format);
  } else {
    if (bytes.empty()) throw InputError(where, "file is empty");
    out = readWithAssimp(nullptr, bytes, extension, where, format, options.name);
  }
  return finish(std::move(out), options, where);
}

}  // namespace trj
