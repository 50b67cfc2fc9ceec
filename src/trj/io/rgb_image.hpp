// The 8-bit RGB image every renderer, plot and preview file shares, and the few
// pixel operations on it (copy, fill, resize). No file format here: see png.hpp,
// gif.hpp and video.hpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace trj {

/// One 8-bit sRGB colour.
struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

/// An 8-bit RGB image: `rgb` holds width * height * 3 bytes, rows top to bottom,
/// pixels left to right.
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;

  Image() = default;
  /// A width by height image filled with `fill`. Throws InputError for negative
  /// sizes or more than 2^28 pixels.
  Image(int width, int height, Rgb fill = {});

  /// Resizes to width by height (contents unspecified; keeps the allocation when it
  /// is large enough, so a reused Image costs no new pages). Throws as the
  /// constructor.
  void resize(int width, int height);
  /// Sets every pixel to `c`.
  void fill(Rgb c);
  /// The pixel at column x (0..width-1), row y (0..height-1); not range-checked.
  Rgb at(int x, int y) const {
    const uint8_t* p = &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3];
    return {p[0], p[1], p[2]};
  }
  /// Sets the pixel at (x, y); not range-checked.
  void set(int x, int y, Rgb c) {
    uint8_t* p = &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3];
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
  bool empty() const { return width == 0 || height == 0; }
};

/// Copies `src` into `dst` with its top-left corner at (x, y); parts outside `dst`
/// are clipped.
void blit(Image& dst, const Image& src, int x, int y);

/// Sets the w by h rectangle at (x, y) to `c`, clipped to the image.
void fillRect(Image& img, int x, int y, int w, int h, Rgb c);

/// `src` scaled to width by height (both >= 1): each output pixel is the mean of the
/// source pixels whose centres fall in its footprint (the nearest one when none
/// does), so shrinking does not alias. Throws InputError for an empty `src` or a
/// non-positive size.
Image resizeImage(const Image& src, int width, int height);

}  // namespace trj
