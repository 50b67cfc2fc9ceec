// PNG files of an Image (through Debian's compiled stb_image_write), and reading
// any image file stb_image understands (PNG, JPEG, BMP, TGA, ...).
#pragma once

#include <string>

#include "trj/io/rgb_image.hpp"

namespace trj {

/// The image as PNG file bytes (stb_image_write, with its row filter fixed to "sub",
/// which suits rendered frames). Throws RuntimeFailure if the encoder fails and
/// InputError for an empty image.
std::string encodePng(const Image& img);
/// Writes `img` as a PNG file, atomically. Throws as encodePng and writeFileAtomic.
void writePng(const std::string& path, const Image& img);
/// Decodes PNG (or any format stb_image reads: JPEG, BMP, TGA, ...) bytes to RGB;
/// grey and alpha channels are converted (alpha dropped). Throws InputError(`where`)
/// for bytes that are not a readable image, or an image above 2^28 pixels.
Image decodeImage(const std::string& bytes, const std::string& where);
/// Reads an image file. Throws InputError naming `path`.
Image readImage(const std::string& path);

}  // namespace trj
