#include "trj/data/file_info.hpp"

#include <filesystem>
#include <sstream>

#include "trj/body/amass.hpp"
#include "trj/body/body_model.hpp"
#include "trj/geometry/mesh_info.hpp"
#include "trj/geometry/weld.hpp"
#include "trj/io/bvh.hpp"
#include "trj/io/dataset.hpp"
#include "trj/io/npy.hpp"
#include "trj/io/mesh_import.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

nlohmann::json describeMotion(const Motion& m) {
  return {{"kind", "motion"}, {"frames", m.numFrames()}, {"fps", m.fps},
          {"seconds", m.numFrames() > 1 ? (m.numFrames() - 1) / m.fps : 0.0},
          {"joints", m.numJoints()}, {"betas", m.betas.size()}, {"gender", m.gender},
          {"dmpls", m.dmpls.cols()}};
}

void appendText(std::ostringstream& out, const nlohmann::json& j, const std::string& indent) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.value().is_object()) {
      out << indent << it.key() << ":\n";
      appendText(out, it.value(), indent + "  ");
    } else {
      out << indent << it.key() << ": " << (it.value().is_string() ? it.value().get<std::string>() : it.value().dump())
          << "\n";
    }
  }
}

}  // namespace

nlohmann::json describeFile(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return describeDataset(openDataset(path));
  const std::string ext = lowerExtension(path);
  if (ext == ".bvh") {
    Bvh b = readBvh(path);
    return {{"kind", "bvh motion"}, {"frames", b.numFrames()}, {"fps", b.fps()}, {"joints", b.numJoints()},
            {"channels", b.numChannels()}, {"root", b.joints.empty() ? "" : b.joints[0].name}};
  }
  if (ext == ".pc2") {
    PointCache c = readPc2(path);
    return {{"kind", "point cache"}, {"points", c.numPoints()}, {"samples", c.numSamples()},
            {"start_frame", c.startFrame}, {"sample_rate", c.sampleRate}};
  }
  if (ext == ".npz") {
    NpzArchive a = readNpz(path);
    if (a.count("v_template")) {
      BodyModel m = loadBodyModel(path);
      return {{"kind", "body model"}, {"vertices", m.numVertices()}, {"faces", m.faces.rows()},
              {"joints", m.numJoints()}, {"shape_components", m.numShapes()},
              {"pose_components", m.posedirs.cols()}, {"gender", m.gender}};
    }
    if (a.count("poses")) return describeMotion(loadAmass(path));
    nlohmann::json entries = nlohmann::json::object();
    for (const auto& [name, arr] : a) entries[name] = describe(arr);
    return {{"kind", "npz archive"}, {"entries", entries}};
  }
  if (ext == ".npy") return {{"kind", "npy array"}, {"array", describe(readNpy(path))}};
  const ImportedMesh m = readMesh(path);
  nlohmann::json j = toJson(inspectMesh(m.mesh));
  j["kind"] = "mesh";
  j["format"] = m.format;
  j["units"] = m.units;
  j["up_axis"] = m.upAxis + " (" + m.upAxisSource + ")";
  j["parts"] = m.meshesUsed;
  if (!m.notes.empty()) j["notes"] = m.notes;
  // What trj retarget welds (retarget/target_mesh.hpp): UV seams and split normals.
  j["coincident_vertices"] = weldVertices(m.mesh, 1e-6).merged;
  return j;
}

std::string describeFileText(const std::string& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec) && lowerExtension(path) == ".obj")  // the mesh report reads best as its own text
    return path + " (mesh)\n" + toText(inspectMesh(readObj(path)));
  nlohmann::json j = describeFile(path);
  j["path"] = path;
  std::ostringstream out;
  appendText(out, j, "");
  return out.str();
}

}  // namespace trj
