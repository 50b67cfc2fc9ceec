// What a test looks at in a `trj train` run folder between runs: the temporaries
// writers leave when killed ("<name>.tmp-<pid>-<n>", core/atomic_file.hpp) and the
// lines of metrics.jsonl.
#pragma once

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

namespace trj::test {

/// The temporaries in `run` and `run`/checkpoints/.
inline std::vector<std::filesystem::path> temporariesIn(const std::filesystem::path& run) {
  static const std::regex temporary(R"(.+\.tmp-[0-9]+-[0-9]+)");
  std::vector<std::filesystem::path> found;
  std::error_code ec;
  for (const auto& dir : {run, run / "checkpoints"})
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
      if (std::regex_match(it->path().filename().string(), temporary)) found.push_back(it->path());
  return found;
}

/// The pid in a temporary's name ("latest.pt.tmp-<pid>-<n>"), 0 if none.
inline int temporaryPid(const std::filesystem::path& temporary) {
  static const std::regex pid(R"(.+\.tmp-([0-9]+)-[0-9]+)");
  std::smatch m;
  const std::string name = temporary.filename().string();
  return std::regex_match(name, m, pid) ? std::stoi(m[1].str()) : 0;
}

/// A file's inode (0 when it does not exist): tells a file renamed into place from
/// the one it replaced.
inline ino_t inodeOf(const std::filesystem::path& path) {
  struct stat s{};
  return ::stat(path.c_str(), &s) == 0 ? s.st_ino : 0;
}

/// metrics.jsonl (or any JSON-lines log) as written so far.
struct JsonLines {
  std::vector<nlohmann::json> records;  ///< the whole lines, in order
  int broken = 0;                       ///< lines that end in a newline but do not parse
  bool tornLast = false;                ///< the last line has no newline (a write cut short)
};

inline JsonLines readJsonLines(const std::filesystem::path& path) {
  JsonLines out;
  std::ifstream in(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  size_t begin = 0;
  while (begin < text.size()) {
    const size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      out.tornLast = true;
      break;
    }
    try {
      out.records.push_back(nlohmann::json::parse(text.substr(begin, end - begin)));
    } catch (const nlohmann::json::exception&) {
      ++out.broken;
    }
    begin = end + 1;
  }
  return out;
}

}  // namespace trj::test
