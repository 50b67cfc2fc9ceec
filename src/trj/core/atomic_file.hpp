// Writing outputs without ever leaving a half-written file or clobbering what the
// user had: write to "<path>.tmp-<pid>-<n>" in the same folder, flush, then rename.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

namespace trj {

/// "<path>.tmp-<pid>-<n>": a temporary name beside `path`, unique within this
/// process (n counts up) and across processes (the pid), so that threads writing
/// at once never share one.
std::string temporaryPathFor(const std::string& path);

/// Calls `write(out)` on a temporary file beside `path`, then renames it over
/// `path`. Creates missing parent folders. On any failure the temporary is removed
/// and RuntimeFailure names `path`; exceptions thrown by `write` propagate after
/// the clean-up, and `path` keeps its old content.
void writeFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write,
                     bool binary = true);

/// Same, for content already in memory.
void writeFileAtomic(const std::string& path, const std::string& content);

/// The whole file as bytes. Throws InputError naming `path` if it cannot be read.
std::string readFile(const std::string& path);

}  // namespace trj
