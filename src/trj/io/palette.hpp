// Colour quantisation for indexed formats (GIF): a palette of up to 256 colours,
// built by median cut over sample images or fixed, with a constant-time lookup
// from any colour to its nearest entry.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "trj/io/rgb_image.hpp"

namespace trj {

/// Up to 256 colours, and a lookup from any colour to its nearest entry.
class Palette {
 public:
  Palette() = default;
  /// Uses `colours` (1 to 256 entries; throws InputError otherwise).
  explicit Palette(std::vector<Rgb> colours);

  /// Median cut over the pixels of `samples` (any sizes; null and empty images are
  /// skipped): at most `maxColours` (2..256, else InputError) colours, each the mean
  /// of the pixels of its box. Colours are histogrammed at 5 bits per channel first.
  /// A palette with a single black entry results if every sample is empty.
  static Palette medianCut(const std::vector<const Image*>& samples, int maxColours = 256);
  /// The fixed palette: a 6 x 7 x 6 RGB cube (252 colours) plus 4 greys.
  static Palette fixedCube();

  const std::vector<Rgb>& colours() const { return colours_; }
  int size() const { return int(colours_.size()); }
  /// Index of the entry nearest to `c` (squared RGB distance, evaluated at the
  /// centre of c's 5-bit-per-channel cell). Not on a default-constructed (empty)
  /// palette, which has no lookup table.
  uint8_t nearest(Rgb c) const {
    return lookup_[size_t(((c.r >> 3) << 10) | ((c.g >> 3) << 5) | (c.b >> 3))];
  }
  /// Every pixel of `img` mapped to its nearest entry, row by row (width * height
  /// indices written to `indices`). TRJ_ASSERTs that the palette is not empty.
  void quantize(const Image& img, std::vector<uint8_t>& indices) const;

 private:
  void buildLookup();
  std::vector<Rgb> colours_;
  std::vector<uint8_t> lookup_;  // 32768 entries
};

}  // namespace trj
