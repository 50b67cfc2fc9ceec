#include "trj/core/project_file.hpp"

#include <filesystem>

namespace trj {

std::string projectFile(const std::string& relative) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(relative, ec)) return relative;
  return (fs::path(TRJ_SOURCE_DIR) / relative).string();
}

}  // namespace trj
