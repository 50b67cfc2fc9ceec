// The models that ship in the repository (models/, scripts/train-models.sh), listed
// by models/manifest.json: each model's file, the motions it was trained on, how it
// was trained, its held-out metrics and its checksum. `trj retarget` with no
// checkpoint chooses among them by the motion (retarget.hpp, chooseCheckpoint);
// `trj models` lists them.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace trj {

struct ShippedModel {
  std::string name;                     ///< "general", "walk", ...: what --model takes
  std::string file;                     ///< absolute path of the checkpoint
  std::string relativeFile;             ///< as the manifest gives it, below models/
  std::string method;                   ///< "trj", "njf", ...
  std::vector<std::string> categories;  ///< built-in motions trained on; empty: all of them (general)
  std::string description;              ///< one line
  nlohmann::json training;              ///< config, data, steps, time (as the manifest records them)
  nlohmann::json metrics;               ///< held-out metrics (as the manifest records them)
  int64_t bytes = 0;                    ///< file size the manifest records
  std::string sha256;                   ///< digest the manifest records
};

/// models/manifest.json of this trj (core/project_file.hpp).
std::string shippedModelsManifest();

/// Reads a manifest. Relative "file" entries are resolved against the manifest's
/// folder. Throws InputError naming the manifest (and the key) if it is unreadable,
/// not a "trj-models" manifest of version 1, or an entry lacks name, file or sha256,
/// or two entries share a name.
std::vector<ShippedModel> readModelManifest(const std::string& path);

/// The model named `name`; InputError listing the names there are otherwise.
const ShippedModel& findShippedModel(const std::vector<ShippedModel>& models, const std::string& name,
                                     const std::string& manifest);

/// How well a model trained on `categories` (empty: every category, a general model)
/// suits `motion` (a built-in motion's name, "builtin:NAME", or a file); lower is
/// better: trained on the motion's built-in category (the number of categories, so
/// the fewest first), then general (kGeneralFit), then anything else (kOtherFit).
constexpr size_t kGeneralFit = 1'000'000, kOtherFit = 2'000'000;
size_t motionFit(const std::vector<std::string>& categories, const std::string& motion);

/// The checkpoint `trj retarget` takes when it is given none, for `motion` (a
/// built-in motion's name, "builtin:NAME", or a file): the shipped model named
/// `model`; or (`model` empty) the one the manifest lists as trained on the motion's
/// built-in category (the fewest categories first), else a general one (no
/// categories), else any, in manifest order. Only the file taken is read and checked
/// (size and SHA-256): one that does not match is left out with a warning and the
/// next is tried. `fallback` (the general model) when there is no manifest or nothing
/// in it is usable. Throws InputError naming the model or manifest if `model` is not
/// there or its file is not the manifest's, or if there is nothing to use at all.
/// Returns one path (a list, for retarget.hpp's chooseCheckpoint).
std::vector<std::string> shippedCandidates(const std::string& model, const std::string& motion,
                                           const std::string& fallback);

/// "" when `m.file` exists with the manifest's size and SHA-256, else what differs
/// ("missing", "12 bytes, the manifest says 1400000", "checksum differs").
std::string verifyShippedModel(const ShippedModel& m);

}  // namespace trj
