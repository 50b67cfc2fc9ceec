// Images for tests of the image files, generated in code.
#pragma once

#include <random>
#include <vector>

#include "trj/io/rgb_image.hpp"

namespace trj::test {

/// A w by h image of uniform random bytes (seeded): the worst case for compression
/// and quantisation.
inline Image noiseImage(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  Image img(w, h);
  for (auto& b : img.rgb) b = uint8_t(rng() & 255);
  return img;
}

/// A picture with few colours (`colours`, in diagonal bands 7 pixels wide and 5
/// high, shifted by `phase` pixels) and large flat areas, like a rendered frame.
inline Image stripes(int w, int h, int phase, const std::vector<Rgb>& colours) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.set(x, y, colours[size_t(((x + phase) / 7 + y / 5) % colours.size())]);
  return img;
}

}  // namespace trj::test
