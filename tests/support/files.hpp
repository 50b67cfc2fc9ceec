// Files that tests write for the code under test to read.
#pragma once

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace trj::test {

/// Writes `text` to `path` byte for byte (replacing the file) and returns the path.
inline std::string writeTextFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

/// Writes `json` to `path` as indented text and returns the path.
inline std::string writeJsonFile(const std::filesystem::path& path, const nlohmann::json& json) {
  return writeTextFile(path, json.dump(2));
}

}  // namespace trj::test
