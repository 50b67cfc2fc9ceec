#include "trj/retarget/shipped_models.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "trj/body/pose_coverage.hpp"
#include "trj/config/json_config.hpp"
#include "trj/core/error.hpp"
#include "trj/core/project_file.hpp"
#include "trj/core/sha256.hpp"

namespace fs = std::filesystem;

namespace trj {

std::string shippedModelsManifest() { return projectFile("models/manifest.json"); }

std::vector<ShippedModel> readModelManifest(const std::string& path) {
  const nlohmann::json j = readJsonFile(path);
  auto bad = [&](const std::string& what) { return InputError(path, what); };
  if (!j.is_object() || j.value("format", "") != "trj-models") throw bad("not a trj model manifest (key 'format' is not 'trj-models')");
  if (j.value("version", 0) != 1) throw bad("key 'version': this trj reads model manifests of version 1");
  if (!j.contains("models") || !j["models"].is_array()) throw bad("key 'models': expected a list");
  std::vector<ShippedModel> out;
  std::set<std::string> names;
  const fs::path folder = fs::path(path).parent_path();
  for (size_t i = 0; i < j["models"].size(); ++i) {
    const nlohmann::json& e = j["models"][i];
    const std::string key = "models[" + std::to_string(i) + "]";
    try {
      ShippedModel m;
      m.name = e.at("name").get<std::string>();
      m.relativeFile = e.at("file").get<std::string>();
      m.file = (fs::path(m.relativeFile).is_absolute() ? fs::path(m.relativeFile) : folder / m.relativeFile).string();
      m.method = e.value("method", "trj");
      m.categories = e.value("categories", std::vector<std::string>{});
      m.description = e.value("description", "");
      m.training = e.value("training", nlohmann::json::object());
      m.metrics = e.value("metrics", nlohmann::json::object());
      m.bytes = e.at("bytes").get<int64_t>();
      m.sha256 = e.at("sha256").get<std::string>();
      if (m.name.empty()) throw bad("key '" + key + ".name' is empty");
      if (!names.insert(m.name).second) throw bad("key '" + key + ".name': '" + m.name + "' is given twice");
      out.push_back(std::move(m));
    } catch (const nlohmann::json::exception& ex) {
      throw bad("key '" + key + "': " + ex.what() + " (each model needs name, file, bytes and sha256)");
    }
  }
  return out;
}

const ShippedModel& findShippedModel(const std::vector<ShippedModel>& models, const std::string& name,
                                     const std::string& manifest) {
  std::string list;
  for (const ShippedModel& m : models) {
    if (m.name == name) return m;
    list += (list.empty() ? "" : ", ") + m.name;
  }
  throw InputError("--model " + name, "no shipped model of that name (" + manifest + " lists " + (list.empty() ? "none" : list) +
                                          "; trj models describes them)");
}

std::string verifyShippedModel(const ShippedModel& m) {
  std::error_code ec;
  if (!fs::exists(m.file, ec)) return "missing";
  const auto size = fs::file_size(m.file, ec);
  if (ec) return "unreadable: " + ec.message();
  if (int64_t(size) != m.bytes) return std::to_string(size) + " bytes, the manifest says " + std::to_string(m.bytes);
  if (sha256OfFile(m.file) != m.sha256) return "checksum differs from the manifest's";
  return "";
}

size_t motionFit(const std::vector<std::string>& categories, const std::string& motion) {
  const std::string name = motion.rfind("builtin:", 0) == 0 ? motion.substr(8) : motion;
  if (isBuiltinMotion(name) && std::find(categories.begin(), categories.end(), name) != categories.end())
    return categories.size();
  return categories.empty() ? kGeneralFit : kOtherFit;
}

std::vector<std::string> shippedCandidates(const std::string& model, const std::string& motion,
                                           const std::string& fallback) {
  const std::string manifest = shippedModelsManifest();
  std::error_code ec;
  if (fs::exists(manifest, ec)) {
    const std::vector<ShippedModel> models = readModelManifest(manifest);
    if (!model.empty()) {
      const ShippedModel& m = findShippedModel(models, model, manifest);
      const std::string problem = verifyShippedModel(m);
      if (!problem.empty()) throw InputError(m.file, "shipped model '" + m.name + "': " + problem + " (" + manifest + ")");
      return {m.file};
    }
    // By motionFit, manifest order among equals.
    std::vector<const ShippedModel*> order;
    for (const ShippedModel& m : models) order.push_back(&m);
    std::stable_sort(order.begin(), order.end(), [&](auto* a, auto* b) {
      return motionFit(a->categories, motion) < motionFit(b->categories, motion);
    });
    for (const ShippedModel* m : order) {
      const std::string problem = verifyShippedModel(*m);
      if (problem.empty()) return {m->file};
      spdlog::warn("shipped model '{}' ({}) left out: {}", m->name, m->file, problem);
    }
  } else if (!model.empty()) {
    throw InputError(manifest, "no model manifest, so no shipped model '" + model + "'");
  }
  if (!fs::exists(fallback, ec))
    throw InputError("retarget", "no checkpoint given (--checkpoint or key 'checkpoint') and no shipped model (" + manifest +
                                     ", " + fallback + ")");
  return {fallback};
}

}  // namespace trj
