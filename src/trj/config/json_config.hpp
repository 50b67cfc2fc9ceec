// JSON configs parsed into plain structs, in one place.
//
// A struct describes its fields once, in a `visit(ConfigVisitor&)` member:
//   void visit(ConfigVisitor& v) {
//     v.field("lr", lr, "learning rate", Range{0, 1});
//     v.section("model", model);
//   }
// The same description reads JSON (unknown keys are errors with a did-you-mean
// hint; wrong types and out-of-range values name the full key), writes the
// resolved config back to JSON, and documents every key.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "trj/core/error.hpp"

namespace trj {

/// Closed interval for numeric fields; either side may be open-ended.
struct Range {
  std::optional<double> min, max;
  bool minExclusive = false;
};
inline Range positive() { return Range{0.0, std::nullopt, true}; }
inline Range nonNegative() { return Range{0.0, std::nullopt}; }
inline Range unitInterval() { return Range{0.0, 1.0}; }

class ConfigVisitor {
 public:
  enum class Mode { read, write };
  /// Reads from `json` (an object) or writes into it. `origin` names the source in
  /// errors ("configs/demo.json").
  ConfigVisitor(Mode mode, nlohmann::json& json, std::string origin, std::string prefix = "");

  void field(const std::string& key, bool& value, const char* help);
  void field(const std::string& key, int& value, const char* help, Range range = {});
  void field(const std::string& key, int64_t& value, const char* help, Range range = {});
  void field(const std::string& key, double& value, const char* help, Range range = {});
  void field(const std::string& key, std::string& value, const char* help,
             const std::vector<std::string>& choices = {});
  void field(const std::string& key, std::vector<std::string>& value, const char* help);
  void field(const std::string& key, std::vector<double>& value, const char* help);
  void field(const std::string& key, std::vector<int>& value, const char* help);

  /// A nested struct with its own visit().
  template <typename T>
  void section(const std::string& key, T& value) {
    nlohmann::json& sub = child(key);
    ConfigVisitor v(mode_, sub, origin_, fullKey(key) + ".");
    value.visit(v);
    v.finish();
  }

  /// An array of nested structs, each with its own visit(); errors name the
  /// element ("axes[1].levels[0].name"). A missing key keeps `values` as it is.
  template <typename T>
  void sections(const std::string& key, std::vector<T>& values) {
    nlohmann::json* array = childArray(key);
    if (!array) return;
    if (mode_ == Mode::read) values.assign(array->size(), T{});
    for (size_t i = 0; i < values.size(); ++i) {
      if (mode_ == Mode::write) array->push_back(nlohmann::json::object());
      ConfigVisitor v(mode_, (*array)[i], origin_, fullKey(key) + "[" + std::to_string(i) + "].");
      values[i].visit(v);
      v.finish();
    }
  }

  /// After all fields: in read mode, throws InputError for any key not visited.
  void finish();
  std::string fullKey(const std::string& key) const { return prefix_ + key; }
  bool reading() const { return mode_ == Mode::read; }
  const std::string& origin() const { return origin_; }

 private:
  nlohmann::json& child(const std::string& key);
  /// The array at `key`: nullptr when reading and it is missing, an empty array
  /// when writing; InputError when it is not an array.
  nlohmann::json* childArray(const std::string& key);
  const nlohmann::json* find(const std::string& key);
  [[noreturn]] void typeError(const std::string& key, const char* expected, const nlohmann::json& got) const;
  void checkRange(const std::string& key, double v, const Range& r) const;

  Mode mode_;
  nlohmann::json& json_;
  std::string origin_, prefix_;
  std::vector<std::string> known_;
};

/// Parses text as JSON; InputError names `origin` and the line/column.
nlohmann::json parseJsonText(const std::string& text, const std::string& origin);
/// Reads and parses a JSON file; InputError names the path.
nlohmann::json readJsonFile(const std::string& path);

/// Applies "a.b.c=value" overrides (the CLI's --set): value is parsed as JSON
/// when it can be (numbers, true, [1,2], "quoted"), else taken as a string.
/// Missing intermediate objects are created; an unknown final key is caught by
/// the parse that follows. Throws UsageError for a malformed override.
void applyOverride(nlohmann::json& config, const std::string& assignment);

/// Reads `T` from `json`, all keys checked. `origin` names the source in errors.
template <typename T>
T parseConfig(const nlohmann::json& json, const std::string& origin) {
  if (!json.is_object()) throw InputError(origin, "config must be a JSON object");
  nlohmann::json copy = json;
  T value;
  ConfigVisitor v(ConfigVisitor::Mode::read, copy, origin);
  value.visit(v);
  v.finish();
  return value;
}

/// What the CLI's --config, --set and --out give: the file at `path` with each
/// "a.b=value" of `overrides` applied and, unless `out` is empty, its "out" key set
/// to it, read as `T`. Throws InputError naming the file, UsageError for a
/// malformed override.
template <typename T>
T loadConfig(const std::string& path, const std::vector<std::string>& overrides, const std::string& out = "") {
  nlohmann::json j = readJsonFile(path);
  for (const auto& o : overrides) applyOverride(j, o);
  if (!out.empty()) j["out"] = out;
  return parseConfig<T>(j, path);
}

/// The resolved config (every field, defaults included) as JSON.
template <typename T>
nlohmann::json configToJson(const T& value) {
  nlohmann::json j = nlohmann::json::object();
  T copy = value;
  ConfigVisitor v(ConfigVisitor::Mode::write, j, "");
  copy.visit(v);
  return j;
}

/// Closest candidate by edit distance, or "" when nothing is close.
std::string didYouMean(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace trj
