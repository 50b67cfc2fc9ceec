#include "trj/io/rgb_image.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "trj/core/error.hpp"

namespace trj {

namespace {
constexpr int64_t kMaxPixels = int64_t(1) << 28;

void checkSize(int w, int h) {
  if (w < 0 || h < 0 || int64_t(w) * int64_t(h) > kMaxPixels)
    throw InputError("image", "invalid size " + std::to_string(w) + "x" + std::to_string(h));
}
}  // namespace

Image::Image(int w, int h, Rgb c) {
  resize(w, h);
  fill(c);
}

void Image::resize(int w, int h) {
  checkSize(w, h);
  width = w;
  height = h;
  rgb.resize(size_t(w) * size_t(h) * 3);
}

void Image::fill(Rgb c) {
  for (size_t i = 0; i + 2 < rgb.size(); i += 3) {
    rgb[i] = c.r;
    rgb[i + 1] = c.g;
    rgb[i + 2] = c.b;
  }
}

void blit(Image& dst, const Image& src, int x, int y) {
  int x0 = std::max(0, x), x1 = std::min(dst.width, x + src.width);
  int y0 = std::max(0, y), y1 = std::min(dst.height, y + src.height);
  if (x0 >= x1) return;
  for (int yy = y0; yy < y1; ++yy)
    std::memcpy(&dst.rgb[(size_t(yy) * dst.width + x0) * 3],
                &src.rgb[(size_t(yy - y) * src.width + (x0 - x)) * 3], size_t(x1 - x0) * 3);
}

void fillRect(Image& img, int x, int y, int w, int h, Rgb c) {
  int x0 = std::max(0, x), x1 = std::min(img.width, x + w);
  int y0 = std::max(0, y), y1 = std::min(img.height, y + h);
  for (int yy = y0; yy < y1; ++yy)
    for (int xx = x0; xx < x1; ++xx) img.set(xx, yy, c);
}

Image resizeImage(const Image& src, int w, int h) {
  if (src.empty()) throw InputError("image", "cannot resize an empty image");
  if (w < 1 || h < 1) throw InputError("image", "target size must be positive");
  Image out(w, h);
  const double sx = double(src.width) / w, sy = double(src.height) / h;
  // Source columns [c0[x], c1[x]) whose centres lie in output column x's footprint.
  auto span = [](int i, double scale, int limit, int& a, int& b) {
    a = int(std::ceil(i * scale - 0.5));
    b = int(std::ceil((i + 1) * scale - 0.5));
    a = std::max(0, std::min(a, limit - 1));
    b = std::max(a + 1, std::min(b, limit));
  };
  std::vector<int> c0(static_cast<size_t>(w)), c1(static_cast<size_t>(w));
  for (int x = 0; x < w; ++x) span(x, sx, src.width, c0[size_t(x)], c1[size_t(x)]);
  for (int y = 0; y < h; ++y) {
    int r0, r1;
    span(y, sy, src.height, r0, r1);
    for (int x = 0; x < w; ++x) {
      uint32_t acc[3] = {0, 0, 0}, n = 0;
      for (int yy = r0; yy < r1; ++yy)
        for (int xx = c0[size_t(x)]; xx < c1[size_t(x)]; ++xx, ++n) {
          const uint8_t* p = &src.rgb[(size_t(yy) * src.width + xx) * 3];
          acc[0] += p[0];
          acc[1] += p[1];
          acc[2] += p[2];
        }
      out.set(x, y, {uint8_t((acc[0] + n / 2) / n), uint8_t((acc[1] + n / 2) / n),
                     uint8_t((acc[2] + n / 2) / n)});
    }
  }
  return out;
}

}  // namespace trj
