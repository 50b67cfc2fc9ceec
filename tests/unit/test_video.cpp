// MP4 output through a stand-in ffmpeg (a shell script on PATH): without ffmpeg
// the writer refuses, frames go through the pipe, the file appears only when
// ffmpeg succeeds, and an ffmpeg that dies gives a RuntimeFailure, not a SIGPIPE
// that kills the process, without changing how the process handles SIGPIPE.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sys/stat.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>

#include "support/environment.hpp"
#include "support/meshes.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/io/video.hpp"

using namespace trj;
using namespace trj::test;

namespace {
// A stand-in ffmpeg: a script that swallows stdin and writes its last argument.
std::string fakeFfmpeg(const std::filesystem::path& dir, int exitCode) {
  std::filesystem::create_directories(dir);
  std::string path = (dir / "ffmpeg").string();
  std::ofstream(path) << "#!/bin/sh\n/bin/cat > /dev/null\nfor last; do :; done\n"
                      << "printf fake > \"$last\"\nexit " << exitCode << "\n";
  ::chmod(path.c_str(), 0755);
  return path;
}

// A stand-in ffmpeg that exits at once without reading a byte, as a crashing one.
void deadFfmpeg(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::string path = (dir / "ffmpeg").string();
  std::ofstream(path) << "#!/bin/sh\nexit 1\n";
  ::chmod(path.c_str(), 0755);
}

bool sigpipeBlocked() {
  sigset_t mask;
  pthread_sigmask(SIG_SETMASK, nullptr, &mask);
  return sigismember(&mask, SIGPIPE) == 1;
}
bool sigpipePending() {
  sigset_t pending;
  sigpending(&pending);
  return sigismember(&pending, SIGPIPE) == 1;
}
}  // namespace

TEST(Mp4, WithoutFfmpegItIsARuntimeFailure) {
  auto dir = tempDir("mp4-none");
  PathGuard guard(dir.string());  // a folder without ffmpeg
  EXPECT_FALSE(ffmpegAvailable());
  EXPECT_THROW(Mp4Writer((dir / "a.mp4").string(), 16, 16, 30), RuntimeFailure);
  EXPECT_FALSE(std::filesystem::exists(dir / "a.mp4"));
}

TEST(Mp4, PipesFramesAndRenamesOnlyOnSuccess) {
  auto dir = tempDir("mp4-fake");
  fakeFfmpeg(dir / "ok", 0);
  fakeFfmpeg(dir / "bad", 1);
  {
    PathGuard guard((dir / "ok").string());
    ASSERT_TRUE(ffmpegAvailable());
    Mp4Writer w((dir / "out.mp4").string(), 20, 10, 24);
    for (int k = 0; k < 3; ++k) w.addFrame(Image(20, 10, {uint8_t(k), 0, 0}));
    EXPECT_THROW(w.addFrame(Image(10, 10)), InputError);
    w.finish();
    EXPECT_EQ(readFile((dir / "out.mp4").string()), "fake");
  }
  {
    PathGuard guard((dir / "bad").string());
    Mp4Writer w((dir / "bad.mp4").string(), 20, 10, 24);
    w.addFrame(Image(20, 10));
    EXPECT_THROW(w.finish(), RuntimeFailure);
    EXPECT_FALSE(std::filesystem::exists(dir / "bad.mp4"));
  }
  for (auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST(Mp4, AnFfmpegThatDiesIsARuntimeFailureAndSigpipeKeepsItsDisposition) {
  // SIGPIPE keeps its default action (terminate) in this process: a SIGPIPE that got
  // through would end the test binary, not fail an expectation.
  struct sigaction before {};
  ASSERT_EQ(sigaction(SIGPIPE, nullptr, &before), 0);
  ASSERT_EQ(before.sa_handler, SIG_DFL);
  ASSERT_FALSE(sigpipeBlocked());

  auto dir = tempDir("mp4-dead");
  deadFfmpeg(dir / "dead");
  {
    PathGuard guard((dir / "dead").string());
    Mp4Writer w((dir / "out.mp4").string(), 200, 200, 24);
    // A frame (120 KB) is more than a pipe holds, so a write cannot complete without
    // a reader: it meets the closed pipe as soon as ffmpeg has exited.
    std::string message;
    for (int k = 0; k < 100 && message.empty(); ++k) {
      try {
        w.addFrame(Image(200, 200));
      } catch (const RuntimeFailure& e) {
        message = e.what();
      }
    }
    EXPECT_NE(message.find("out.mp4: ffmpeg stopped accepting frames"), std::string::npos) << message;
    EXPECT_THROW(w.finish(), RuntimeFailure);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out.mp4"));

  struct sigaction after {};
  ASSERT_EQ(sigaction(SIGPIPE, nullptr, &after), 0);
  EXPECT_EQ(after.sa_handler, SIG_DFL) << "the writer changed the process-wide SIGPIPE disposition";
  EXPECT_FALSE(sigpipeBlocked()) << "the thread's signal mask was not restored";
  EXPECT_FALSE(sigpipePending()) << "the SIGPIPE of the failed write was not consumed";
}
