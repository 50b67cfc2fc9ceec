#include "trj/core/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <regex>
#include <sstream>
#include <streambuf>

#include "trj/core/error.hpp"
#include "trj/core/memory.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {

// write(2) of all `n` bytes, retried on EINTR and short writes; false with errno set
// on failure (ENOSPC, EDQUOT, EIO, ...).
bool writeAll(int fd, const char* data, size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += w;
    n -= size_t(w);
  }
  return true;
}

// A stream buffer over a file descriptor that keeps the first error's errno, so that
// a full disk is reported as "No space left on device" rather than a failed stream.
class FdStreamBuf : public std::streambuf {
 public:
  explicit FdStreamBuf(int fd) : fd_(fd) { setp(buf_, buf_ + sizeof buf_); }
  int error() const { return error_; }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (n < std::streamsize(sizeof buf_)) return std::streambuf::xsputn(s, n);
    if (!drain() || !put(s, size_t(n))) return 0;
    return n;
  }
  int sync() override { return drain() ? 0 : -1; }
  // Seeks and tells (the zip writer patches its local headers).
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
    if (!(which & std::ios_base::out) || !drain()) return pos_type(off_type(-1));
    const int whence = dir == std::ios_base::beg ? SEEK_SET : dir == std::ios_base::cur ? SEEK_CUR : SEEK_END;
    const off_t at = ::lseek(fd_, off_t(off), whence);
    if (at < 0) {
      error_ = errno;
      return pos_type(off_type(-1));
    }
    return pos_type(off_type(at));
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }

 private:
  bool put(const char* s, size_t n) {
    if (error_) return false;
    if (!writeAll(fd_, s, n)) error_ = errno ? errno : EIO;
    return error_ == 0;
  }
  bool drain() {
    const size_t n = size_t(pptr() - pbase());
    setp(buf_, buf_ + sizeof buf_);
    return n == 0 ? error_ == 0 : put(buf_, n);
  }

  int fd_;
  int error_ = 0;
  char buf_[1 << 14];
};

// The failure of writing `path`, with the reason, saying that what was there is kept.
RuntimeFailure writeFailure(const std::string& path, const std::string& doing, int err) {
  std::error_code ec;
  const bool kept = fs::exists(path, ec);
  return RuntimeFailure(path + ": " + doing + ": " + std::strerror(err) +
                        (kept ? " (the file keeps its previous content)" : " (nothing written)"));
}

// Makes a rename in `folder` survive a crash of the machine; best effort (some file
// systems cannot sync a folder, and the data itself is already on disk).
void syncFolder(const fs::path& folder) {
  const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

std::string temporaryPathFor(const std::string& path) {
  static std::atomic<uint64_t> counter{0};
  return path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

void writeFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write,
                     bool /*binary: POSIX makes no difference*/) {
  fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw RuntimeFailure(path + ": cannot create folder: " + ec.message());
  }
  const std::string tmp = temporaryPathFor(path);
  // O_TRUNC, not O_EXCL: a file of this name can only be left by an ended process
  // that had this pid.
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw writeFailure(path, "cannot write", errno);
  auto discard = [&] {
    if (fd >= 0) ::close(fd);
    fd = -1;
    fs::remove(tmp, ec);
  };
  auto failure = [&](const std::string& doing, int err) {
    discard();
    return writeFailure(path, doing, err);
  };
  int err = 0;
  try {
    FdStreamBuf buf(fd);
    std::ostream out(&buf);
    write(out);
    out.flush();
    err = buf.error();
  } catch (...) {
    discard();
    throw;
  }
  if (err) throw failure("cannot write", err);
  // The data on disk before the name points at it: a crash of the machine then
  // leaves the old file or the new one, never the new name over missing blocks.
  if (::fsync(fd) != 0 && errno != EINVAL) throw failure("cannot write", errno);
  const int closed = ::close(fd);
  fd = -1;
  if (closed != 0) throw failure("cannot write", errno);
  if (::rename(tmp.c_str(), path.c_str()) != 0) throw failure("cannot rename temporary file", errno);
  syncFolder(target.parent_path());
}

void writeFileAtomic(const std::string& path, const std::string& content) {
  writeFileAtomic(path, [&](std::ostream& o) { o.write(content.data(), std::streamsize(content.size())); });
}

std::vector<std::string> removeStaleTemporaries(const std::string& folder) {
  // "<name>.tmp-<pid>-<n>", and "<name>.tmp-<pid>-<n>.old" (replaceFolder's earlier
  // result on its way out).
  static const std::regex temporary(R"(.+\.tmp-([0-9]+)-[0-9]+(\.old)?)");
  std::vector<std::string> removed;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    std::smatch m;
    const std::string name = it->path().filename().string();
    const bool file = it->is_regular_file(ec), folder = !file && it->is_directory(ec);
    if (!std::regex_match(name, m, temporary) || !(file || folder)) continue;
    const long pid = std::strtol(m[1].str().c_str(), nullptr, 10);
    // Only a process that has ended: a live one (or one of another user, EPERM) may
    // still be writing it.
    if (pid <= 0 || pid == long(::getpid()) || ::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code removeError;
    if (folder ? fs::remove_all(it->path(), removeError) > 0 && !removeError : fs::remove(it->path(), removeError))
      removed.push_back(it->path().string());
  }
  return removed;
}

std::string readFile(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a folder, expected a file");
  const uintmax_t size = fs::file_size(path, ec);
  if (!ec) requireMemory(double(size), path, "to read (the file's size)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace trj
