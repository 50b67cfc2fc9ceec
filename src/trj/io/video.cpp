#include "trj/io/video.hpp"

#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"

namespace trj {

namespace {

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

// Blocks SIGPIPE in the calling thread for its lifetime, so that a write to a pipe
// whose reader is gone fails with EPIPE instead of killing the process. SIGPIPE
// from a write is sent to the writing thread, so it stays pending while blocked;
// the destructor consumes it (unless one was already pending before, which is not
// ours to take) and restores the thread's signal mask. The process-wide disposition
// of SIGPIPE is never changed.
class SigpipeBlock {
 public:
  SigpipeBlock() {
    sigemptyset(&pipeSet_);
    sigaddset(&pipeSet_, SIGPIPE);
    sigset_t pending;
    sigemptyset(&pending);
    sigpending(&pending);
    pendingBefore_ = sigismember(&pending, SIGPIPE) == 1;
    pthread_sigmask(SIG_BLOCK, &pipeSet_, &saved_);
  }
  ~SigpipeBlock() {
    if (!pendingBefore_) {
      const timespec zero{0, 0};
      while (sigtimedwait(&pipeSet_, nullptr, &zero) < 0 && errno == EINTR) {
      }
    }
    pthread_sigmask(SIG_SETMASK, &saved_, nullptr);
  }
  SigpipeBlock(const SigpipeBlock&) = delete;
  SigpipeBlock& operator=(const SigpipeBlock&) = delete;

 private:
  sigset_t pipeSet_, saved_;
  bool pendingBefore_ = false;
};

// pclose() with SIGPIPE blocked: it flushes what stdio still buffers.
int closePipe(FILE* pipe) {
  const int savedErrno = errno;
  SigpipeBlock block;
  const int status = ::pclose(pipe);
  errno = savedErrno;
  return status;
}

}  // namespace

bool ffmpegAvailable() {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::string p(path);
  size_t start = 0;
  while (start <= p.size()) {
    size_t end = p.find(':', start);
    if (end == std::string::npos) end = p.size();
    std::string dir = p.substr(start, end - start);
    if (dir.empty()) dir = ".";
    std::string exe = dir + "/ffmpeg";
    struct stat st;
    if (::stat(exe.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(exe.c_str(), X_OK) == 0)
      return true;
    start = end + 1;
  }
  return false;
}

Mp4Writer::Mp4Writer(const std::string& path, int width, int height, double fps)
    : path_(path), width_(width), height_(height) {
  if (width < 1 || height < 1) throw InputError("MP4", "empty frame size");
  if (!(fps > 0) || !std::isfinite(fps)) throw InputError("MP4", "fps must be positive");
  if (!ffmpegAvailable()) throw RuntimeFailure(path + ": ffmpeg is not on PATH, cannot write MP4");
  std::error_code ec;
  std::filesystem::path target(path);
  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path(), ec);
  tmp_ = temporaryPathFor(path);
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.6g", fps);
  std::string cmd = "ffmpeg -loglevel error -y -f rawvideo -pix_fmt rgb24 -s " +
                    std::to_string(width) + "x" + std::to_string(height) + " -r " + rate +
                    " -i - -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -pix_fmt yuv420p "
                    "-movflags +faststart -f mp4 " +
                    shellQuote(tmp_);
  pipe_ = ::popen(cmd.c_str(), "w");
  if (!pipe_) throw RuntimeFailure(path + ": cannot start ffmpeg: " + std::strerror(errno));
  // Frames are large: write them straight to the pipe, so that every write (and its
  // SIGPIPE) happens inside addFrame, not in a later flush.
  std::setvbuf(pipe_, nullptr, _IONBF, 0);
}

Mp4Writer::~Mp4Writer() {
  if (pipe_) {
    closePipe(pipe_);
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void Mp4Writer::addFrame(const Image& img) {
  TRJ_ASSERT(pipe_, "MP4 writer used after finish()");
  if (img.width != width_ || img.height != height_)
    throw InputError("MP4", "frame size differs from the video's");
  size_t written;
  int error;
  {
    SigpipeBlock block;
    errno = 0;
    written = std::fwrite(img.rgb.data(), 1, img.rgb.size(), pipe_);
    error = errno;
  }
  if (written != img.rgb.size())
    throw RuntimeFailure(path_ + ": ffmpeg stopped accepting frames" +
                         (error ? std::string(" (") + std::strerror(error) + ")" : std::string()));
}

void Mp4Writer::finish() {
  TRJ_ASSERT(pipe_, "MP4 writer finished twice");
  int status = closePipe(pipe_);
  pipe_ = nullptr;
  std::error_code ec;
  if (status != 0) {
    std::filesystem::remove(tmp_, ec);
    throw RuntimeFailure(path_ + ": ffmpeg failed (status " + std::to_string(status) + ")");
  }
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::filesystem::remove(tmp_, ec);
    throw RuntimeFailure(path_ + ": cannot rename temporary file: " + ec.message());
  }
}

}  // namespace trj
