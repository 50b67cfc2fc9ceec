// PNG files: round trips in memory and on disk (decoded by stb_image), and
// unreadable bytes or files as InputError naming the file.
#include <gtest/gtest.h>

#include <string>

#include "support/images.hpp"
#include "support/meshes.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/io/png.hpp"

using namespace trj;
using namespace trj::test;

TEST(Png, PngRoundTripInMemoryAndOnDisk) {
  Image img = noiseImage(37, 23, 1);
  Image back = decodeImage(encodePng(img), "memory");
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 23);
  EXPECT_EQ(back.rgb, img.rgb);

  auto dir = tempDir("image-png");
  std::string path = (dir / "sub" / "a.png").string();
  writePng(path, img);
  std::string bytes = readFile(path);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  EXPECT_EQ(readImage(path).rgb, img.rgb);
}

TEST(Png, UnreadableImagesAreInputErrors) {
  EXPECT_THROW(decodeImage("definitely not an image", "x.png"), InputError);
  EXPECT_THROW(decodeImage("", "x.png"), InputError);
  try {
    readImage("/nonexistent/dir/x.png");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.png"), std::string::npos);
  }
  EXPECT_THROW(encodePng(Image()), InputError);
}
