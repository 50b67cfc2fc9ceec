#include "trj/core/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "trj/core/error.hpp"

namespace fs = std::filesystem;

namespace trj {

std::string temporaryPathFor(const std::string& path) {
  static std::atomic<uint64_t> counter{0};
  return path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

void writeFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write,
                     bool binary) {
  fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw RuntimeFailure(path + ": cannot create folder: " + ec.message());
  }
  std::string tmp = temporaryPathFor(path);
  try {
    std::ofstream out(tmp, binary ? std::ios::binary : std::ios::out);
    if (!out) throw RuntimeFailure(path + ": cannot write: " + std::strerror(errno));
    write(out);
    out.flush();
    if (!out) throw RuntimeFailure(path + ": write failed (disk full?)");
    out.close();
    fs::rename(tmp, target, ec);
    if (ec) throw RuntimeFailure(path + ": cannot rename temporary file: " + ec.message());
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
}

void writeFileAtomic(const std::string& path, const std::string& content) {
  writeFileAtomic(path, [&](std::ostream& o) { o.write(content.data(), content.size()); });
}

std::string readFile(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a folder, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace trj
