#include "trj/io/gif.hpp"

#include <algorithm>
#include <cmath>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/io/lzw.hpp"

namespace trj {

namespace {
void put16(std::string& s, int v) {
  s.push_back(char(v & 255));
  s.push_back(char((v >> 8) & 255));
}

// Smallest n >= 1 with 2^n >= count.
int bitsFor(int count) {
  int n = 1;
  while ((1 << n) < count) ++n;
  return n;
}
}  // namespace

GifWriter::GifWriter(int width, int height, Palette palette, double fps, bool loop)
    : width_(width), height_(height), loop_(loop), palette_(std::move(palette)) {
  if (width < 1 || height < 1 || width > 65535 || height > 65535)
    throw InputError("GIF", "size must be 1..65535 pixels, got " + std::to_string(width) + "x" +
                                std::to_string(height));
  if (!(fps > 0) || !std::isfinite(fps)) throw InputError("GIF", "fps must be positive");
  if (palette_.size() == 0) throw InputError("GIF", "empty palette");
  delay_ = std::max(2, int(std::lround(100.0 / fps)));
}

std::string GifWriter::encodeFrame(const Image& img) const {
  if (img.width != width_ || img.height != height_)
    throw InputError("GIF", "frame is " + std::to_string(img.width) + "x" +
                                std::to_string(img.height) + ", the animation is " +
                                std::to_string(width_) + "x" + std::to_string(height_));
  std::vector<uint8_t> indices;
  palette_.quantize(img, indices);
  std::string s;
  // Graphic control extension: no transparency, disposal "leave in place", delay.
  s += "\x21\xF9\x04";
  s.push_back(char(1 << 2));
  put16(s, delay_);
  s.push_back(0);
  s.push_back(0);
  // Image descriptor: full frame, no local colour table, not interlaced.
  s.push_back(0x2C);
  put16(s, 0);
  put16(s, 0);
  put16(s, width_);
  put16(s, height_);
  s.push_back(0);
  int minCode = std::max(2, bitsFor(palette_.size()));
  s.push_back(char(minCode));
  std::string lzw = lzwEncode(indices.data(), indices.size(), minCode);
  for (size_t off = 0; off < lzw.size(); off += 255) {
    size_t len = std::min<size_t>(255, lzw.size() - off);
    s.push_back(char(len));
    s.append(lzw, off, len);
  }
  s.push_back(0);  // block terminator
  return s;
}

void GifWriter::addEncodedFrame(std::string frameBytes) { frames_.push_back(std::move(frameBytes)); }

std::string GifWriter::bytes() const {
  std::string s = "GIF89a";
  put16(s, width_);
  put16(s, height_);
  int tableBits = bitsFor(palette_.size());  // global colour table of 2^tableBits entries
  s.push_back(char(0x80 | ((tableBits - 1) << 4) | (tableBits - 1)));
  s.push_back(0);  // background colour index
  s.push_back(0);  // pixel aspect ratio: unspecified
  for (int i = 0; i < (1 << tableBits); ++i) {
    Rgb c = i < palette_.size() ? palette_.colours()[size_t(i)] : Rgb{};
    s.push_back(char(c.r));
    s.push_back(char(c.g));
    s.push_back(char(c.b));
  }
  if (loop_) {
    s += "\x21\xFF\x0BNETSCAPE2.0\x03\x01";
    put16(s, 0);  // loop forever
    s.push_back(0);
  }
  size_t total = s.size();
  for (const auto& f : frames_) total += f.size();
  s.reserve(total + 1);
  for (const auto& f : frames_) s += f;
  s.push_back(0x3B);
  return s;
}

void GifWriter::write(const std::string& path) const { writeFileAtomic(path, bytes()); }

}  // namespace trj
