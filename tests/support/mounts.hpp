// File systems a test mounts for itself: a small tmpfs to run out of space on, a
// read-only tmpfs, a read-only view of a folder. They need root (CAP_SYS_ADMIN);
// where mount(2) is refused (an unprivileged container) the test skips, saying why.
// Each is unmounted when its ScopedMount goes out of scope, also when the test fails.
#pragma once

#include <sys/mount.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

namespace trj::test {

class ScopedMount {
 public:
  /// A tmpfs on `dir` (created if missing) of `size` bytes, read-only if asked.
  static ScopedMount tmpfs(const std::filesystem::path& dir, size_t size, bool readOnly = false) {
    std::filesystem::create_directories(dir);
    ScopedMount m(dir);
    const std::string options = "size=" + std::to_string(size) + ",mode=0755";
    if (::mount("tmpfs", dir.c_str(), "tmpfs", readOnly ? MS_RDONLY : 0, options.c_str()) != 0)
      m.why_ = "mount -t tmpfs on " + dir.string() + ": " + std::strerror(errno);
    else
      m.mounted_ = true;
    return m;
  }

  /// `source` seen read-only at `dir` (created if missing): a bind mount, then
  /// remounted read-only (a bind mount cannot be made read-only in one call).
  static ScopedMount readOnlyView(const std::filesystem::path& source, const std::filesystem::path& dir) {
    std::filesystem::create_directories(dir);
    ScopedMount m(dir);
    if (::mount(source.c_str(), dir.c_str(), nullptr, MS_BIND, nullptr) != 0) {
      m.why_ = "mount --bind " + source.string() + " " + dir.string() + ": " + std::strerror(errno);
      return m;
    }
    m.mounted_ = true;
    if (::mount(nullptr, dir.c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr) != 0) {
      m.why_ = "mount -o remount,bind,ro " + dir.string() + ": " + std::strerror(errno);
      m.unmount();
    }
    return m;
  }

  ScopedMount(ScopedMount&& o) noexcept
      : dir_(std::move(o.dir_)), why_(std::move(o.why_)), mounted_(std::exchange(o.mounted_, false)) {}
  ScopedMount& operator=(ScopedMount&&) = delete;
  ScopedMount(const ScopedMount&) = delete;
  ~ScopedMount() { unmount(); }

  bool mounted() const { return mounted_; }
  /// Why mounting failed ("" when mounted): the message for GTEST_SKIP.
  const std::string& why() const { return why_; }
  const std::filesystem::path& dir() const { return dir_; }

  /// Changes a tmpfs's size (its files are kept); false when refused.
  bool resizeTmpfs(size_t size) {
    const std::string options = "size=" + std::to_string(size);
    return mounted_ && ::mount("tmpfs", dir_.c_str(), "tmpfs", MS_REMOUNT, options.c_str()) == 0;
  }

  /// Lazily detached, so that a file a failed test left open does not keep it.
  void unmount() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    mounted_ = false;
  }

 private:
  explicit ScopedMount(std::filesystem::path dir) : dir_(std::move(dir)) {}
  std::filesystem::path dir_;
  std::string why_;
  bool mounted_ = false;
};

/// Bytes free for an unprivileged writer on the file system holding `path`.
inline size_t freeBytes(const std::filesystem::path& path) {
  struct statvfs s{};
  if (::statvfs(path.c_str(), &s) != 0) return 0;
  return size_t(s.f_bavail) * size_t(s.f_frsize);
}

/// Fills the file system holding `dir` with the file `dir/filler` until `leave`
/// bytes are free (rounded down to its blocks); returns the bytes left free.
inline size_t fillLeaving(const std::filesystem::path& dir, size_t leave) {
  const size_t free = freeBytes(dir);
  if (free > leave) {
    std::ofstream filler(dir / "filler", std::ios::binary);
    const std::string block(1 << 16, 'x');
    for (size_t left = free - leave; left > 0;) {
      const size_t n = std::min(left, block.size());
      filler.write(block.data(), std::streamsize(n));
      left -= n;
    }
  }
  return freeBytes(dir);
}

}  // namespace trj::test
