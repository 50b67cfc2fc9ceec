// SHA-256 (FIPS 180-4) of bytes and files: the checksums of the shipped models'
// manifest (models/manifest.json), so that `trj models` can tell a model file that
// changed or broke from the one the manifest describes.
#pragma once

#include <string>
#include <string_view>

namespace trj {

/// The digest of `bytes` as 64 lower-case hex digits.
std::string sha256Hex(std::string_view bytes);

/// The digest of the file at `path`. Throws InputError naming it if it cannot be read.
std::string sha256OfFile(const std::string& path);

}  // namespace trj
