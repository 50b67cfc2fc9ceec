// trj models: the shipped models (models/manifest.json), what each was trained on,
// its held-out metrics, and whether its file is the one the manifest describes.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "trj/retarget/shipped_models.hpp"

namespace trj::cli {

namespace {

std::string joined(const std::vector<std::string>& v, const std::string& none) {
  std::string out;
  for (const auto& x : v) out += (out.empty() ? "" : ", ") + x;
  return out.empty() ? none : out;
}

std::string number(const nlohmann::json& j, const char* key, const char* format) {
  if (!j.contains(key) || !j[key].is_number()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, j[key].get<double>());
  return buf;
}

}  // namespace

void addModels(CLI::App& app, Runner& run) {
  struct Opts {
    std::string manifest;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("models", "list the shipped models (models/manifest.json): motions, training, held-out metrics, checksum");
  sub->footer(std::string("trj retarget with no --checkpoint takes the model trained on a built-in motion, else the\n"
                          "general one; --model NAME picks one. L2-V and jitter ratio: held-out test bodies, the\n"
                          "model's own motions (the general model: every motion); 'vs general': the general model\n"
                          "on the same sequences. Exits 2 if a model file is missing or differs from its checksum.\n") +
              kExitCodes);
  sub->add_option("--manifest", o->manifest, "manifest to read (default: this trj's models/manifest.json)");
  sub->add_flag("--json", o->json, "print the manifest's entries as JSON, with each file's status");
  sub->callback([&run, o] {
    run = [o] {
      const std::string path = o->manifest.empty() ? shippedModelsManifest() : o->manifest;
      const std::vector<ShippedModel> models = readModelManifest(path);
      int broken = 0;
      nlohmann::json all = nlohmann::json::array();
      std::vector<std::string> problems;
      for (const ShippedModel& m : models) problems.push_back(verifyShippedModel(m)), broken += !problems.back().empty();
      if (o->json) {
        for (size_t i = 0; i < models.size(); ++i) {
          const ShippedModel& m = models[i];
          all.push_back({{"name", m.name}, {"file", m.file}, {"method", m.method}, {"categories", m.categories},
                         {"description", m.description}, {"training", m.training}, {"metrics", m.metrics},
                         {"bytes", m.bytes}, {"sha256", m.sha256}, {"status", problems[i].empty() ? "ok" : problems[i]}});
        }
        std::cout << all.dump(2) << "\n";
      } else {
        std::printf("%s\n\n%-14s %-6s %-24s %7s %9s %7s %11s  %s\n", path.c_str(), "name", "method", "motions", "steps",
                    "L2-V (cm)", "jitter", "vs general", "file");
        for (size_t i = 0; i < models.size(); ++i) {
          const ShippedModel& m = models[i];
          const std::string steps = m.training.contains("steps") ? m.training["steps"].dump() : "-";
          std::printf("%-14s %-6s %-24s %7s %9s %7s %11s  %s (%.1f MB)%s\n", m.name.c_str(), m.method.c_str(),
                      joined(m.categories, "all (general)").c_str(), steps.c_str(), number(m.metrics, "l2v_cm", "%.2f").c_str(),
                      number(m.metrics, "jitter_ratio", "%.2f").c_str(), number(m.metrics, "general_l2v_cm", "%.2f").c_str(),
                      m.relativeFile.c_str(), double(m.bytes) / 1e6, problems[i].empty() ? "" : ("  ** " + problems[i]).c_str());
        }
        for (const ShippedModel& m : models)
          if (!m.description.empty()) std::printf("\n%s: %s", m.name.c_str(), m.description.c_str());
        std::printf("\n");
      }
      if (broken > 0) {
        std::fprintf(stderr, "trj: error: %s: %d model file%s missing or not the one the manifest describes\n", path.c_str(),
                     broken, broken == 1 ? "" : "s");
        return 2;
      }
      return 0;
    };
  });
}

}  // namespace trj::cli
