// Palettes: median cut keeps a few distinct colours exactly, respects its colour
// limit and stays close to a smooth gradient; the fixed cube has 256 entries.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "support/images.hpp"
#include "trj/core/error.hpp"
#include "trj/io/palette.hpp"

using namespace trj;
using namespace trj::test;

TEST(Palette, MedianCutKeepsFewColoursExactly) {
  // Colours in distinct 5-bit cells survive exactly and map to themselves.
  std::vector<Rgb> colours = {{0, 0, 0},     {255, 255, 255}, {200, 16, 16}, {16, 200, 16},
                              {16, 16, 200}, {120, 120, 120}, {240, 180, 8}};
  Image img = stripes(64, 48, 0, colours);
  Palette pal = Palette::medianCut({&img}, 256);
  EXPECT_EQ(pal.size(), int(colours.size()));
  for (const Rgb& c : colours) EXPECT_EQ(pal.colours()[pal.nearest(c)], c);
}

TEST(Palette, MedianCutRespectsTheLimitAndStaysClose) {
  Image img = noiseImage(128, 128, 7);
  for (int k : {2, 16, 256}) {
    Palette pal = Palette::medianCut({&img}, k);
    EXPECT_LE(pal.size(), k);
    EXPECT_GE(pal.size(), 2);
  }
  // A smooth gradient quantized to 256 colours stays within a few levels.
  Image grad(256, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 256; ++x) grad.set(x, y, {uint8_t(x), uint8_t(255 - x), uint8_t(y * 4)});
  Palette pal = Palette::medianCut({&grad}, 256);
  std::vector<uint8_t> idx;
  pal.quantize(grad, idx);
  int worst = 0;
  for (int i = 0; i < 256 * 64; ++i) {
    Rgb q = pal.colours()[idx[size_t(i)]];
    worst = std::max({worst, std::abs(q.r - grad.rgb[size_t(3 * i)]),
                      std::abs(q.g - grad.rgb[size_t(3 * i + 1)]), std::abs(q.b - grad.rgb[size_t(3 * i + 2)])});
  }
  EXPECT_LE(worst, 24);
  EXPECT_EQ(Palette::fixedCube().size(), 256);
  EXPECT_THROW(Palette::medianCut({&img}, 1), InputError);
  EXPECT_THROW(Palette(std::vector<Rgb>{}), InputError);
}
