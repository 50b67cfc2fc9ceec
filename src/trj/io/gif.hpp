// Animated GIF files, encoded here: GIF89a, one global palette, LZW (lzw.hpp),
// looping.
#pragma once

#include <string>
#include <vector>

#include "trj/io/palette.hpp"
#include "trj/io/rgb_image.hpp"

namespace trj {

/// An animated GIF built frame by frame in memory: GIF89a, one global colour table
/// (`palette`), a NETSCAPE2.0 block so viewers loop forever, every frame full size
/// with the same delay. Typical use: encodeFrame on worker threads (it is const and
/// thread-safe), addEncodedFrame in frame order, then write.
class GifWriter {
 public:
  /// width, height: pixels (1..65535, else InputError); fps > 0 and finite (else
  /// InputError): playback rate, rounded to the GIF's unit of 1/100 s (at least
  /// 2/100 s, since viewers slow shorter delays down to 1/10 s). `palette` must not
  /// be empty (InputError).
  GifWriter(int width, int height, Palette palette, double fps, bool loop = true);

  /// One frame's bytes (graphic control extension, image descriptor, LZW data).
  /// `img` must be width by height (InputError otherwise).
  std::string encodeFrame(const Image& img) const;
  void addEncodedFrame(std::string frameBytes);
  void addFrame(const Image& img) { addEncodedFrame(encodeFrame(img)); }
  int numFrames() const { return int(frames_.size()); }
  /// Delay of each frame in 1/100 s.
  int delayCentiseconds() const { return delay_; }

  /// The complete file: header, logical screen, palette, loop block, frames, trailer.
  std::string bytes() const;
  /// Writes bytes() atomically. Throws RuntimeFailure on I/O errors.
  void write(const std::string& path) const;

 private:
  int width_, height_, delay_;
  bool loop_;
  Palette palette_;
  std::vector<std::string> frames_;
};

}  // namespace trj
