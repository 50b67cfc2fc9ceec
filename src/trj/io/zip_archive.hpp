// The ZIP container under .npz files, read and written through libzip: a thin
// wrapper that turns libzip's error codes into trj's typed errors and adds the
// checks untrusted input needs. Private to trj/io: the public entry points are
// readNpz / writeNpz in npy.hpp.
#pragma once

#include <cstdint>
#include <ctime>
#include <iosfwd>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace trj {

/// One member of an archive as its central directory describes it. Nothing here is
/// checked beyond what libzip needs to list the member.
struct ZipMember {
  uint64_t index = 0;           ///< position in the central directory
  std::string name;             ///< name as stored (raw bytes), e.g. "poses.npy"
  uint16_t method = 0;          ///< 0 stored, 8 deflated; anything else is rejected on read
  bool encrypted = false;       ///< encrypted members are rejected on read
  uint64_t compressedSize = 0;  ///< bytes of (compressed) data in the archive
  uint64_t size = 0;            ///< bytes once uncompressed, as the archive claims
};

/// A ZIP archive held in memory, opened with libzip. Safe for untrusted input: libzip
/// checks the end records, the central directory and every local header against each
/// other (ZIP_CHECKCONS), and read() allocates only as the data actually arrives, so
/// a false size claim cannot force a large allocation.
class ZipReader {
 public:
  /// Opens the archive `zip`, which must outlive the reader; `where` names it in
  /// errors. Throws InputError if `zip` is empty, not a zip archive (or truncated
  /// before its end-of-central-directory record), split over several disks, or its
  /// central directory cannot be read; RuntimeFailure if libzip runs out of memory.
  /// An archive whose records disagree (local headers against the central directory,
  /// a name given twice, gaps) still opens, so that members() can name the member
  /// at fault, but checkConsistent() and read() throw.
  ZipReader(std::string_view zip, std::string where);
  ~ZipReader();
  ZipReader(const ZipReader&) = delete;
  ZipReader& operator=(const ZipReader&) = delete;

  /// The members in central-directory order.
  const std::vector<ZipMember>& members() const { return members_; }

  /// Throws InputError(`where`, ...) if member `m` cannot be read: encrypted, a
  /// method other than stored or deflated, or sizes that no member of an archive
  /// this long can have (more data than the file holds, a stored member whose two
  /// sizes differ, more than deflate's 1032:1 expansion).
  void checkMember(const ZipMember& m, const std::string& where) const;

  /// Throws InputError naming the archive if libzip's consistency checks failed.
  void checkConsistent() const;

  /// The uncompressed bytes of member `m`, after checkConsistent() and
  /// checkMember(); the CRC-32 and the size are verified. `where` names the member
  /// in errors ("x.npz: entry 'poses'"). Throws InputError for truncated or corrupt
  /// data and CRC mismatches; RuntimeFailure if memory runs out.
  std::string read(const ZipMember& m, const std::string& where) const;

 private:
  struct Archive;
  std::string where_;
  uint64_t zipSize_ = 0;
  std::unique_ptr<Archive> archive_;
  std::string inconsistency_;  ///< why the consistency check failed; empty if it passed
  std::vector<ZipMember> members_;
};

/// A member to write: its name (UTF-8, 1 to 65535 bytes) and its content, the
/// concatenation of `parts` (which must stay valid until writeZip returns).
struct ZipWriteMember {
  std::string name;
  std::vector<std::string_view> parts;
};

/// Writes an archive of `members` to `out` (which must be seekable: libzip rewrites
/// each local header once the member's CRC and size are known), in order, through
/// libzip. Stored, or deflated (zlib level 6) if `deflate`. The layout numpy reads and
/// writes: version 2.0 records (4.5 where ZIP64 is used), Unix permissions 0600,
/// modification time `mtime`. `forceZip64`: every local header gets a ZIP64 extra
/// field, as numpy's savez writes (zipfile's force_zip64); without it, and in the
/// central directory and end records either way, ZIP64 is used only where a size,
/// offset or count needs it. An empty `members` writes the 22-byte end record alone
/// (libzip writes no file then). Throws RuntimeFailure if libzip or the stream fails.
void writeZip(std::ostream& out, const std::vector<ZipWriteMember>& members, bool deflate, bool forceZip64,
              std::time_t mtime);

}  // namespace trj
