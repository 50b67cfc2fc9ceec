#include "trj/io/zip_archive.hpp"

#include <zip.h>

#include <algorithm>
#include <cerrno>
#include <ostream>

#include "trj/core/error.hpp"

namespace trj {
namespace {

// Deflate cannot expand data by more than 1032:1 (a 258-byte match per 2 bits).
constexpr uint64_t kDeflateRatio = 1032;
// CPython's zipfile (and so numpy) writes "version needed" 2.0 for plain members.
constexpr uint8_t kVersionNeeded = 20;

std::string zipMessage(const zip_error_t* e) {
  zip_error_t copy;
  zip_error_init(&copy);
  zip_error_set(&copy, zip_error_code_zip(e), zip_error_code_system(e));
  std::string s = zip_error_strerror(&copy);
  zip_error_fini(&copy);
  return s;
}

bool startsWith(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

/// Why libzip found no archive in `zip`: libzip says "not a zip archive" alike for
/// files that are something else, that were cut before their end record and whose end
/// record is damaged; the first bytes and a look for the end record's signature tell
/// them apart.
std::string notAZipArchive(std::string_view zip) {
  if (startsWith(zip, std::string_view("\x93NUMPY", 6))) return "not a zip archive (it is a single .npy array)";
  if (!startsWith(zip, "PK")) return "not a zip archive";
  const std::string_view tail = zip.substr(zip.size() - std::min<size_t>(zip.size(), 22 + 0xFFFF));
  const size_t end = tail.rfind("PK\x05\x06");
  if (end == std::string_view::npos || tail.size() - end < 22)
    return "truncated zip archive (the end-of-central-directory record is missing)";
  return "corrupt zip archive (its end records are invalid)";
}

/// The message for a libzip error met while opening or checking an archive.
std::string archiveProblem(int code, const std::string& libzip) {
  switch (code) {
    case ZIP_ER_MULTIDISK: return "split (multi-disk) zip archives are not supported";
    case ZIP_ER_INCONS:
      return "the central directory disagrees with a local header or the end records (corrupt archive)";
    case ZIP_ER_NOZIP: return "member data runs into the central directory (truncated or corrupt archive)";
    case ZIP_ER_EXISTS: return "a member name appears twice (corrupt archive)";
    case ZIP_ER_SEEK: case ZIP_ER_READ: case ZIP_ER_EOF:
      return "records point outside the file (truncated or corrupt archive: " + libzip + ")";
    default: return "cannot read the zip archive (" + libzip + ")";
  }
}

/// The message for a libzip error met while reading a member's data.
std::string memberProblem(int code, const std::string& libzip) {
  switch (code) {
    case ZIP_ER_CRC: return "CRC mismatch (corrupt archive)";
    case ZIP_ER_ZLIB: case ZIP_ER_COMPRESSED_DATA: return "corrupt compressed data (" + libzip + ")";
    case ZIP_ER_EOF: return "data runs past the end of the file (truncated archive)";
    case ZIP_ER_INCONS: return "data and sizes disagree (corrupt archive)";
    case ZIP_ER_NOZIP: return "local header is missing (truncated or corrupt archive)";
    default: return "cannot read the member (" + libzip + ", corrupt archive)";
  }
}

[[noreturn]] void throwMemory(const std::string& where) { throw RuntimeFailure(where + ": out of memory in libzip"); }

zip_t* openBuffer(std::string_view zip, int flags, zip_error_t* error) {
  zip_source_t* src = zip_source_buffer_create(zip.data(), zip.size(), 0, error);
  if (src == nullptr) return nullptr;
  zip_t* za = zip_open_from_source(src, flags | ZIP_RDONLY, error);
  if (za == nullptr) zip_source_free(src);
  return za;
}

// ---- writing --------------------------------------------------------------------

/// A libzip source whose data is the concatenation of `parts`. It does not report
/// its size when ZIP64 is forced: libzip then reserves the ZIP64 extra field in the
/// local header.
struct MemberSource {
  const ZipWriteMember* member = nullptr;
  bool forceZip64 = false;
  std::time_t mtime = 0;
  size_t part = 0, at = 0;
  zip_error_t error;

  static zip_int64_t callback(void* self, void* data, zip_uint64_t len, zip_source_cmd_t cmd) {
    return static_cast<MemberSource*>(self)->run(data, len, cmd);
  }

  zip_int64_t run(void* data, zip_uint64_t len, zip_source_cmd_t cmd) {
    switch (cmd) {
      case ZIP_SOURCE_OPEN:
        part = at = 0;
        return 0;
      case ZIP_SOURCE_READ: {
        auto* out = static_cast<char*>(data);
        zip_uint64_t n = 0;
        while (n < len && part < member->parts.size()) {
          const std::string_view p = member->parts[part];
          const size_t k = size_t(std::min<uint64_t>(len - n, p.size() - at));
          std::copy_n(p.data() + at, k, out + n);
          n += k;
          at += k;
          if (at == p.size()) {
            ++part;
            at = 0;
          }
        }
        return zip_int64_t(n);
      }
      case ZIP_SOURCE_CLOSE: return 0;
      case ZIP_SOURCE_STAT: {
        auto* st = ZIP_SOURCE_GET_ARGS(zip_stat_t, data, len, &error);
        if (st == nullptr) return -1;
        uint64_t size = 0;
        for (std::string_view p : member->parts) size += p.size();
        if (!forceZip64) {
          st->size = size;
          st->valid |= ZIP_STAT_SIZE;
        }
        st->mtime = mtime;
        st->comp_method = ZIP_CM_STORE;
        st->encryption_method = ZIP_EM_NONE;
        st->valid |= ZIP_STAT_MTIME | ZIP_STAT_COMP_METHOD | ZIP_STAT_ENCRYPTION_METHOD;
        return sizeof(zip_stat_t);
      }
      case ZIP_SOURCE_GET_FILE_ATTRIBUTES: {
        auto* a = ZIP_SOURCE_GET_ARGS(zip_file_attributes_t, data, len, &error);
        if (a == nullptr) return -1;
        a->host_system = ZIP_OPSYS_UNIX;
        a->external_file_attributes = uint32_t(0600) << 16;  // a regular file, rw-------
        a->version_needed = kVersionNeeded;
        a->valid |= ZIP_FILE_ATTRIBUTES_HOST_SYSTEM | ZIP_FILE_ATTRIBUTES_EXTERNAL_FILE_ATTRIBUTES |
                    ZIP_FILE_ATTRIBUTES_VERSION_NEEDED;
        return sizeof(zip_file_attributes_t);
      }
      case ZIP_SOURCE_ERROR: return zip_error_to_data(&error, data, len);
      case ZIP_SOURCE_FREE: return 0;  // owned by writeZip
      case ZIP_SOURCE_SUPPORTS:
        return zip_source_make_command_bitmap(ZIP_SOURCE_OPEN, ZIP_SOURCE_READ, ZIP_SOURCE_CLOSE, ZIP_SOURCE_STAT,
                                              ZIP_SOURCE_ERROR, ZIP_SOURCE_FREE, ZIP_SOURCE_GET_FILE_ATTRIBUTES, -1);
      default:
        zip_error_set(&error, ZIP_ER_OPNOTSUPP, 0);
        return -1;
    }
  }
};

/// The archive libzip writes, as a libzip source over `out`: a new, empty archive
/// (stat says "no such file") that accepts writes, seeks and tells.
struct StreamSink {
  std::ostream* out = nullptr;
  uint64_t pos = 0, end = 0;
  zip_error_t error;

  static zip_int64_t callback(void* self, void* data, zip_uint64_t len, zip_source_cmd_t cmd) {
    return static_cast<StreamSink*>(self)->run(data, len, cmd);
  }

  zip_int64_t failed(int code) {
    zip_error_set(&error, code, errno);
    return -1;
  }

  zip_int64_t run(void* data, zip_uint64_t len, zip_source_cmd_t cmd) {
    switch (cmd) {
      case ZIP_SOURCE_STAT:  // the archive does not exist yet
        zip_error_set(&error, ZIP_ER_READ, ENOENT);
        return -1;
      case ZIP_SOURCE_BEGIN_WRITE:
        pos = end = 0;
        return 0;
      case ZIP_SOURCE_WRITE:
        out->write(static_cast<const char*>(data), std::streamsize(len));
        if (!*out) return failed(ZIP_ER_WRITE);
        pos += len;
        end = std::max(end, pos);
        return zip_int64_t(len);
      case ZIP_SOURCE_SEEK_WRITE: {
        const zip_int64_t to = zip_source_seek_compute_offset(pos, end, data, len, &error);
        if (to < 0) return -1;
        out->seekp(std::streamoff(to));
        if (!*out) return failed(ZIP_ER_SEEK);
        pos = uint64_t(to);
        return 0;
      }
      case ZIP_SOURCE_TELL_WRITE: return zip_int64_t(pos);
      case ZIP_SOURCE_COMMIT_WRITE:
        out->flush();
        return *out ? 0 : failed(ZIP_ER_WRITE);
      case ZIP_SOURCE_ROLLBACK_WRITE: return 0;  // writeFileAtomic removes the temporary
      case ZIP_SOURCE_REMOVE: return 0;
      case ZIP_SOURCE_ERROR: return zip_error_to_data(&error, data, len);
      case ZIP_SOURCE_FREE: return 0;  // owned by writeZip
      case ZIP_SOURCE_SUPPORTS:
        return zip_source_make_command_bitmap(
            ZIP_SOURCE_OPEN, ZIP_SOURCE_READ, ZIP_SOURCE_CLOSE, ZIP_SOURCE_STAT, ZIP_SOURCE_ERROR, ZIP_SOURCE_FREE,
            ZIP_SOURCE_SEEK, ZIP_SOURCE_TELL, ZIP_SOURCE_SUPPORTS, ZIP_SOURCE_BEGIN_WRITE, ZIP_SOURCE_COMMIT_WRITE,
            ZIP_SOURCE_ROLLBACK_WRITE, ZIP_SOURCE_WRITE, ZIP_SOURCE_SEEK_WRITE, ZIP_SOURCE_TELL_WRITE,
            ZIP_SOURCE_REMOVE, -1);
      default:  // reading: never asked of an archive that does not exist yet
        zip_error_set(&error, ZIP_ER_OPNOTSUPP, 0);
        return -1;
    }
  }
};

}  // namespace

// ---- ZipReader ----------------------------------------------------------------------

struct ZipReader::Archive {
  zip_t* za = nullptr;
  ~Archive() {
    if (za) zip_discard(za);
  }
};

ZipReader::ZipReader(std::string_view zip, std::string where)
    : where_(std::move(where)), zipSize_(zip.size()), archive_(std::make_unique<Archive>()) {
  if (zip.empty()) throw InputError(where_, "empty file (not a zip archive)");
  zip_error_t strict, lenient;
  zip_error_init(&strict);
  zip_error_init(&lenient);
  archive_->za = openBuffer(zip, ZIP_CHECKCONS, &strict);
  // Where the checks fail, open again without them: if that works, only the records'
  // agreement failed, and the members can still be listed (and the one at fault named).
  if (archive_->za == nullptr) archive_->za = openBuffer(zip, 0, &lenient);
  const zip_error_t* failed = archive_->za == nullptr ? &lenient : &strict;
  const int code = zip_error_code_zip(failed);
  const std::string libzip = code == ZIP_ER_OK ? "" : zipMessage(failed);
  zip_error_fini(&strict);
  zip_error_fini(&lenient);
  if (code == ZIP_ER_MEMORY) throwMemory(where_);
  if (archive_->za == nullptr)
    throw InputError(where_, code == ZIP_ER_NOZIP ? notAZipArchive(zip) : archiveProblem(code, libzip));
  if (code != ZIP_ER_OK) inconsistency_ = archiveProblem(code, libzip);

  const zip_int64_t n = zip_get_num_entries(archive_->za, 0);
  members_.reserve(size_t(std::max<zip_int64_t>(n, 0)));
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    if (zip_stat_index(archive_->za, zip_uint64_t(i), ZIP_FL_ENC_RAW, &st) != 0)
      throw InputError(where_, "cannot read central-directory record " + std::to_string(i + 1) + " (" +
                                   zip_strerror(archive_->za) + ", corrupt archive)");
    ZipMember m;
    m.index = zip_uint64_t(i);
    m.name = st.name ? st.name : "";
    m.method = st.comp_method;
    m.encrypted = st.encryption_method != ZIP_EM_NONE;
    m.compressedSize = st.comp_size;
    m.size = st.size;
    members_.push_back(std::move(m));
  }
}

ZipReader::~ZipReader() = default;

void ZipReader::checkMember(const ZipMember& m, const std::string& where) const {
  if (m.encrypted) throw InputError(where, "encrypted zip entries are not supported");
  if (m.method != ZIP_CM_STORE && m.method != ZIP_CM_DEFLATE)
    throw InputError(where, "zip compression method " + std::to_string(m.method) +
                                " is not supported (only stored and deflated)");
  if (m.compressedSize > zipSize_)
    throw InputError(where, "claims " + std::to_string(m.compressedSize) + " bytes of data in a file of " +
                                std::to_string(zipSize_) + " (truncated or corrupt archive)");
  if (m.method == ZIP_CM_STORE && m.compressedSize != m.size)
    throw InputError(where, "stored entry has " + std::to_string(m.compressedSize) + " bytes but claims " +
                                std::to_string(m.size) + " (corrupt archive)");
  if (m.method == ZIP_CM_DEFLATE && m.size > kDeflateRatio * m.compressedSize + 64)
    throw InputError(where, "claims " + std::to_string(m.size) + " bytes from " + std::to_string(m.compressedSize) +
                                " compressed bytes, more than deflate can produce (corrupt archive)");
}

void ZipReader::checkConsistent() const {
  if (!inconsistency_.empty()) throw InputError(where_, inconsistency_);
}

std::string ZipReader::read(const ZipMember& m, const std::string& where) const {
  checkConsistent();
  checkMember(m, where);
  zip_file_t* f = zip_fopen_index(archive_->za, m.index, 0);
  if (f == nullptr) {
    const zip_error_t* e = zip_get_error(archive_->za);
    if (zip_error_code_zip(e) == ZIP_ER_MEMORY) throwMemory(where);
    throw InputError(where, memberProblem(zip_error_code_zip(e), zipMessage(e)));
  }
  std::unique_ptr<zip_file_t, int (*)(zip_file_t*)> file(f, zip_fclose);
  auto fail = [&]() {
    const zip_error_t* e = zip_file_get_error(f);
    if (zip_error_code_zip(e) == ZIP_ER_MEMORY) throwMemory(where);
    throw InputError(where, memberProblem(zip_error_code_zip(e), zipMessage(e)));
  };

  // The buffer grows with the data actually produced (stored sizes are already
  // bounded by the file), so a false size claim cannot force a huge allocation.
  std::string out;
  out.resize(size_t(m.method == ZIP_CM_STORE ? m.size : std::min<uint64_t>(m.size, 4 * m.compressedSize + (1u << 20))));
  uint64_t have = 0;
  for (;;) {
    if (have == out.size() && out.size() < m.size) out.resize(size_t(std::min<uint64_t>(m.size, 2 * out.size())));
    if (have == out.size()) {
      // All the claimed bytes are in: one more read reaches the end (where libzip
      // checks the CRC-32) or finds data the archive does not account for.
      char extra;
      const zip_int64_t n = zip_fread(f, &extra, 1);
      if (n < 0) fail();
      if (n > 0)
        throw InputError(where, "holds more than the " + std::to_string(m.size) +
                                    " bytes the archive says (corrupt archive)");
      break;
    }
    const zip_int64_t n = zip_fread(f, out.data() + have, out.size() - have);
    if (n < 0) fail();
    if (n == 0) break;
    have += uint64_t(n);
  }
  if (have != m.size)
    throw InputError(where, "holds " + std::to_string(have) + " bytes, the archive says " + std::to_string(m.size) +
                                " (corrupt archive)");
  return out;
}

// ---- writing ------------------------------------------------------------------------

void writeZip(std::ostream& out, const std::vector<ZipWriteMember>& members, bool deflate, bool forceZip64,
              std::time_t mtime) {
  if (members.empty()) {  // the end-of-central-directory record of an empty archive
    out.write("PK\x05\x06", 4);
    const char zeros[18] = {};
    out.write(zeros, sizeof zeros);
    return;
  }
  std::vector<MemberSource> sources(members.size());
  StreamSink sink;
  sink.out = &out;
  zip_error_init(&sink.error);
  for (size_t i = 0; i < members.size(); ++i) {
    TRJ_ASSERT(!members[i].name.empty() && members[i].name.size() <= 0xFFFF,
               "zip member name must have 1 to 65535 bytes");
    sources[i].member = &members[i];
    sources[i].forceZip64 = forceZip64;
    sources[i].mtime = mtime;
    zip_error_init(&sources[i].error);
  }
  struct Cleanup {
    std::vector<MemberSource>& s;
    zip_error_t& e;
    ~Cleanup() {
      for (MemberSource& m : s) zip_error_fini(&m.error);
      zip_error_fini(&e);
    }
  } cleanup{sources, sink.error};

  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* dst = zip_source_function_create(&StreamSink::callback, &sink, &error);
  zip_t* za = dst ? zip_open_from_source(dst, ZIP_CREATE | ZIP_TRUNCATE, &error) : nullptr;
  if (za == nullptr) {
    const std::string message = zipMessage(&error);
    zip_error_fini(&error);
    if (dst) zip_source_free(dst);
    throw RuntimeFailure("libzip: cannot start an archive: " + message);
  }
  zip_error_fini(&error);
  std::unique_ptr<zip_t, void (*)(zip_t*)> archive(za, zip_discard);
  auto fail = [&](const std::string& what) {
    throw RuntimeFailure("libzip: " + what + ": " + zip_strerror(za));
  };
  for (size_t i = 0; i < members.size(); ++i) {
    zip_source_t* src = zip_source_function_create(&MemberSource::callback, &sources[i], nullptr);
    if (src == nullptr) throw RuntimeFailure("libzip: out of memory");
    const zip_int64_t index = zip_file_add(za, members[i].name.c_str(), src, ZIP_FL_ENC_UTF_8);
    if (index < 0) {
      zip_source_free(src);
      fail("cannot add '" + members[i].name + "'");
    }
    // Level 6 is zlib's default, what numpy's zipfile uses.
    if (zip_set_file_compression(za, zip_uint64_t(index), deflate ? ZIP_CM_DEFLATE : ZIP_CM_STORE, deflate ? 6 : 0) != 0)
      fail("cannot set the compression of '" + members[i].name + "'");
  }
  if (zip_close(za) != 0) fail("cannot write the archive");
  archive.release();  // zip_close freed it
}

}  // namespace trj
