#include "trj/core/outputs.hpp"

#include <filesystem>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"

namespace fs = std::filesystem;

namespace trj {

bool outputExists(const std::string& path) {
  std::error_code ec;
  const fs::file_status s = fs::status(path, ec);
  if (ec || !fs::exists(s)) return false;
  if (!fs::is_directory(s)) return true;
  return fs::directory_iterator(path, ec) != fs::directory_iterator();
}

void refuseToReplace(const std::string& path, bool overwrite, const std::string& what, const std::string& how) {
  if (!overwrite && outputExists(path)) throw OutputExists(path, what + " (" + how + ")");
}

void replaceFolder(const std::string& staged, const std::string& final) {
  std::error_code ec;
  if (fs::exists(final, ec)) {
    // Out of the way first (a rename, so a failure leaves the old result whole),
    // then deleted.
    const std::string old = temporaryPathFor(final) + ".old";
    fs::rename(final, old, ec);
    if (ec) throw RuntimeFailure(final + ": cannot replace the earlier result: " + ec.message());
    fs::rename(staged, final, ec);
    if (ec) {
      std::error_code back;
      fs::rename(old, final, back);
      throw RuntimeFailure(final + ": cannot write the result: " + ec.message());
    }
    fs::remove_all(old, ec);
    return;
  }
  fs::rename(staged, final, ec);
  if (ec) throw RuntimeFailure(final + ": cannot write the result: " + ec.message());
}

}  // namespace trj
