// Writing outputs without ever leaving a half-written file or clobbering what the
// user had: write to "<path>.tmp-<pid>-<n>" in the same folder, flush and fsync,
// then rename over `path` (and fsync the folder). A process killed mid-write leaves
// the temporary behind (removeStaleTemporaries cleans it); `path` is always the old
// file or the new one, complete.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace trj {

/// "<path>.tmp-<pid>-<n>": a temporary name beside `path`, unique within this
/// process (n counts up) and across processes (the pid), so that threads writing
/// at once never share one.
std::string temporaryPathFor(const std::string& path);

/// Calls `write(out)` on a temporary file beside `path`, syncs it to disk, then
/// renames it over `path`. Creates missing parent folders. On any failure (a full
/// disk, a read-only folder) the temporary is removed and RuntimeFailure names
/// `path` and the reason ("No space left on device"); exceptions thrown by `write`
/// propagate after the clean-up; `path` keeps its old content either way.
/// `binary` is kept for the callers' sake: on POSIX it changes nothing.
void writeFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write,
                     bool binary = true);

/// Same, for content already in memory.
void writeFileAtomic(const std::string& path, const std::string& content);

/// Removes the temporaries "<name>.tmp-<pid>-<n>" in `folder` (not inside its
/// subfolders), files or staging folders (and replaceFolder's "....old"), whose process
/// has ended: what a writer killed mid-write (SIGKILL, a crash) left.
/// Temporaries of running processes are kept. Returns the paths removed; a folder
/// that cannot be read gives none.
std::vector<std::string> removeStaleTemporaries(const std::string& folder);

/// The whole file as bytes. Throws InputError naming `path` if it cannot be read,
/// RuntimeFailure (before reading) if it is larger than the memory available.
std::string readFile(const std::string& path);

}  // namespace trj
