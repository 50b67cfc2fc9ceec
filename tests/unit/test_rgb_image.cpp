// The Image type and its pixel operations: clipped copies and fills, and resizing
// that averages each output pixel's footprint.
#include <gtest/gtest.h>

#include "trj/core/error.hpp"
#include "trj/io/rgb_image.hpp"

using namespace trj;

TEST(Image, BlitAndFillRectClip) {
  Image dst(10, 10, {1, 2, 3});
  Image src(4, 4, {9, 9, 9});
  blit(dst, src, 8, -2);  // only a 2 x 2 corner lands inside
  int n = 0;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) n += dst.at(x, y) == Rgb{9, 9, 9};
  EXPECT_EQ(n, 4);
  EXPECT_EQ(dst.at(9, 1), (Rgb{9, 9, 9}));
  fillRect(dst, -5, -5, 7, 7, {0, 0, 0});
  EXPECT_EQ(dst.at(1, 1), (Rgb{0, 0, 0}));
  EXPECT_EQ(dst.at(2, 2), (Rgb{1, 2, 3}));
}

TEST(Image, ResizeAveragesFootprints) {
  Image checker(8, 8);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) checker.set(x, y, (x + y) % 2 ? Rgb{200, 100, 0} : Rgb{0, 100, 200});
  Image half = resizeImage(checker, 4, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) EXPECT_EQ(half.at(x, y), (Rgb{100, 100, 100}));
  Image flat(13, 7, {5, 6, 7});
  Image up = resizeImage(flat, 31, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 31; ++x) EXPECT_EQ(up.at(x, y), (Rgb{5, 6, 7}));
  EXPECT_THROW(resizeImage(Image(), 3, 3), InputError);
}
