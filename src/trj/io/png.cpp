#include "trj/io/png.hpp"

#include <stb_image.h>
#include <stb_image_write.h>

#include <cstring>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"

// libstb.so (Debian's libstb-dev) already holds the implementations of stb_image and
// stb_image_write, so no STB_*_IMPLEMENTATION is defined here.

namespace trj {

std::string encodePng(const Image& img) {
  if (img.empty()) throw InputError("image", "cannot encode an empty image as PNG");
  // The "sub" filter on every row: for rendered frames and plots it compresses better
  // than stb's per-row filter choice and takes about 30% less time.
  static const bool filterSet = (stbi_write_force_png_filter = 1, true);
  (void)filterSet;
  std::string out;
  auto sink = [](void* ctx, void* data, int size) {
    static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), size_t(size));
  };
  if (!stbi_write_png_to_func(sink, &out, img.width, img.height, 3, img.rgb.data(),
                              img.width * 3))
    throw RuntimeFailure("PNG encoder failed on a " + std::to_string(img.width) + "x" +
                         std::to_string(img.height) + " image");
  return out;
}

void writePng(const std::string& path, const Image& img) {
  writeFileAtomic(path, encodePng(img));
}

Image decodeImage(const std::string& bytes, const std::string& where) {
  if (bytes.size() > size_t(1) << 31) throw InputError(where, "image file is too large");
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(bytes.data()),
                                              int(bytes.size()), &w, &h, &n, 3);
  if (!data) {
    const char* why = stbi_failure_reason();
    throw InputError(where, std::string("not a readable image (") + (why ? why : "unknown") + ")");
  }
  Image img;
  try {
    img.resize(w, h);
  } catch (...) {
    stbi_image_free(data);
    throw InputError(where, "image is too large");
  }
  std::memcpy(img.rgb.data(), data, img.rgb.size());
  stbi_image_free(data);
  return img;
}

Image readImage(const std::string& path) { return decodeImage(readFile(path), path); }

}  // namespace trj
