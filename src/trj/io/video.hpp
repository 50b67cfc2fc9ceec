// MP4 video: raw RGB frames piped to an `ffmpeg` found on PATH, which encodes
// H.264. trj does not link any codec.
#pragma once

#include <cstdio>
#include <string>

#include "trj/io/rgb_image.hpp"

namespace trj {

/// Whether an executable `ffmpeg` is on PATH.
bool ffmpegAvailable();

/// Streams raw RGB frames into `ffmpeg`, which encodes H.264 (yuv420p, padded to
/// even sizes) into a temporary file renamed to `path` by finish(). Destroying the
/// writer without finish() removes the temporary file. An ffmpeg that dies makes
/// addFrame throw RuntimeFailure instead of killing trj: SIGPIPE is blocked in the
/// calling thread around each write to the pipe (and a SIGPIPE that the write
/// raised is consumed before unblocking), so the process-wide disposition of
/// SIGPIPE is left as it is. Not thread-safe: one thread per writer.
class Mp4Writer {
 public:
  /// width, height >= 1 pixels and fps > 0, finite (else InputError). Creates the
  /// folder of `path`. Throws RuntimeFailure when ffmpeg is not on PATH or cannot
  /// start.
  Mp4Writer(const std::string& path, int width, int height, double fps);
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

  /// `img` must be width by height (InputError otherwise). Throws RuntimeFailure
  /// if ffmpeg no longer reads its input (it exited or crashed).
  void addFrame(const Image& img);
  /// Closes the pipe, waits for ffmpeg and renames its output to `path`. Throws
  /// RuntimeFailure if ffmpeg failed (the temporary is removed, `path` untouched)
  /// or the rename fails.
  void finish();

 private:
  std::string path_, tmp_;
  int width_, height_;
  FILE* pipe_ = nullptr;
};

}  // namespace trj
