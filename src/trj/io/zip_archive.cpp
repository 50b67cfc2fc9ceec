#include "trj/io/zip_archive.hpp"

#include <zlib.h>

#include <algorithm>
#include <ctime>
#include <ostream>

#include "trj/core/error.hpp"
#include "trj/io/little_endian.hpp"

namespace trj {
namespace {

// Record signatures and limits (APPNOTE.TXT sections 4.3.7-4.3.16).
constexpr uint32_t kLocalSig = 0x04034b50;
constexpr uint32_t kCentralSig = 0x02014b50;
constexpr uint32_t kEndSig = 0x06054b50;
constexpr uint32_t kEnd64Sig = 0x06064b50;
constexpr uint32_t kLocator64Sig = 0x07064b50;
constexpr uint64_t kMax32 = 0xFFFFFFFFu;
constexpr uint64_t kNone = ~uint64_t(0);
// CPython's zipfile switches to ZIP64 above 2^31 - 1, which also keeps readers that
// treat 32-bit sizes as signed working; we do the same.
constexpr uint64_t kZip64Limit = 0x7FFFFFFFu;
constexpr uint16_t kVersion20 = 20, kVersion45 = 45;
constexpr uint16_t kMadeByUnix = 3 << 8;
// zlib takes 32-bit lengths; feed it at most this much at a time.
constexpr uint64_t kChunk = uint64_t(1) << 30;

// Little-endian fields at byte offset `at` of the archive, and appended to it.
const unsigned char* at_(std::string_view s, uint64_t at) { return reinterpret_cast<const unsigned char*>(s.data()) + at; }
uint16_t rd16(std::string_view s, uint64_t at) { return little_endian::loadU16(at_(s, at)); }
uint32_t rd32(std::string_view s, uint64_t at) { return little_endian::loadU32(at_(s, at)); }
uint64_t rd64(std::string_view s, uint64_t at) { return little_endian::loadU64(at_(s, at)); }
void put16(std::string& s, uint64_t v) { little_endian::appendU16(s, v); }
void put32(std::string& s, uint64_t v) { little_endian::appendU32(s, v); }
void put64(std::string& s, uint64_t v) { little_endian::appendU64(s, v); }

bool startsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.compare(0, prefix.size(), prefix) == 0;
}

std::string entryWhere(const std::string& where, const std::string& name) {
  return where + ": entry '" + name + "'";
}

// Replaces the saturated 32-bit fields of a central-directory record with the values
// of its ZIP64 extra field (id 1), which holds exactly those fields, in this order.
void applyZip64Extra(std::string_view extra, ZipEntry& e, uint64_t& diskStart,
                     const std::string& where) {
  uint64_t x = 0;
  while (extra.size() - x >= 4) {
    uint16_t id = rd16(extra, x), len = rd16(extra, x + 2);
    x += 4;
    if (len > extra.size() - x)
      throw InputError(entryWhere(where, e.name), "corrupt extra field (corrupt archive)");
    if (id == 1) {
      std::string_view f = extra.substr(x, len);
      uint64_t at = 0;
      auto take8 = [&](uint64_t& v) {
        if (f.size() - at < 8)
          throw InputError(entryWhere(where, e.name), "ZIP64 extra field is too short (corrupt archive)");
        v = rd64(f, at);
        at += 8;
      };
      if (e.size == kMax32) take8(e.size);
      if (e.compressedSize == kMax32) take8(e.compressedSize);
      if (e.localOffset == kMax32) take8(e.localOffset);
      if (diskStart == 0xFFFF) {
        if (f.size() - at < 4)
          throw InputError(entryWhere(where, e.name), "ZIP64 extra field is too short (corrupt archive)");
        diskStart = rd32(f, at);
      }
    }
    x += len;
  }
}

struct InflateStream {
  z_stream zs{};
  InflateStream() {
    if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) throw RuntimeFailure("zlib: cannot start inflate (out of memory?)");
  }
  ~InflateStream() { inflateEnd(&zs); }
};

struct DeflateStream {
  z_stream zs{};
  DeflateStream() {
    // Level 6 (Z_DEFAULT_COMPRESSION), raw deflate, default memory: what zipfile uses.
    if (deflateInit2(&zs, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK)
      throw RuntimeFailure("zlib: cannot start deflate (out of memory?)");
  }
  ~DeflateStream() { deflateEnd(&zs); }
};

// Inflates `raw` into `out`, which ends up exactly `size` bytes long. The buffer grows
// with the data actually produced, so a false size claim cannot force a huge allocation.
void inflateInto(std::string_view raw, uint64_t size, std::string& out, const std::string& where) {
  InflateStream s;
  z_stream& zs = s.zs;
  uint64_t inPos = 0, outPos = 0;
  out.resize(std::min<uint64_t>(size, 4 * uint64_t(raw.size()) + (uint64_t(1) << 20)));
  for (;;) {
    if (zs.avail_in == 0 && inPos < raw.size()) {
      uint64_t n = std::min<uint64_t>(raw.size() - inPos, kChunk);
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data() + inPos));
      zs.avail_in = uInt(n);
      inPos += n;
    }
    if (outPos == out.size() && out.size() < size)
      out.resize(std::min<uint64_t>(size, 2 * uint64_t(out.size())));
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + outPos);
    zs.avail_out = uInt(std::min<uint64_t>(out.size() - outPos, kChunk));
    const uInt room = zs.avail_out;
    int ret = inflate(&zs, Z_NO_FLUSH);
    outPos += room - zs.avail_out;
    if (ret == Z_STREAM_END) break;
    if (ret == Z_OK) continue;
    if (ret == Z_BUF_ERROR) {  // no progress possible
      if (zs.avail_in == 0 && inPos == raw.size())
        throw InputError(where, "compressed data is truncated (corrupt archive)");
      if (outPos == size)
        throw InputError(where, "inflates to more than the " + std::to_string(size) +
                                    " bytes the archive says (corrupt archive)");
      throw InputError(where, "inflate made no progress (corrupt archive)");
    }
    if (ret == Z_DATA_ERROR)
      throw InputError(where, std::string("corrupt compressed data (") +
                                  (zs.msg ? zs.msg : "invalid deflate stream") + ")");
    if (ret == Z_MEM_ERROR) throw RuntimeFailure(where + ": out of memory while inflating");
    throw RuntimeFailure(where + ": zlib inflate failed with code " + std::to_string(ret));
  }
  if (outPos != size)
    throw InputError(where, "inflates to " + std::to_string(outPos) + " bytes, the archive says " +
                                std::to_string(size) + " (corrupt archive)");
  out.resize(outPos);
}

void deflateParts(const std::vector<std::string_view>& parts, uint64_t size, std::string& out) {
  DeflateStream s;
  z_stream& zs = s.zs;
  out.resize(size_t(deflateBound(&zs, uLong(size))) + 64);
  uint64_t outPos = 0;
  auto run = [&](int flush) {
    for (;;) {
      if (outPos == out.size()) out.resize(2 * out.size());
      zs.next_out = reinterpret_cast<Bytef*>(out.data() + outPos);
      zs.avail_out = uInt(std::min<uint64_t>(out.size() - outPos, kChunk));
      const uInt room = zs.avail_out;
      int ret = deflate(&zs, flush);
      outPos += room - zs.avail_out;
      if (ret == Z_STREAM_ERROR) throw RuntimeFailure("zlib: deflate failed");
      if (flush == Z_FINISH ? ret == Z_STREAM_END : (zs.avail_in == 0 && zs.avail_out != 0)) return;
    }
  };
  for (std::string_view p : parts) {
    for (uint64_t at = 0; at < p.size(); at += kChunk) {
      uint64_t n = std::min<uint64_t>(p.size() - at, kChunk);
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(p.data() + at));
      zs.avail_in = uInt(n);
      run(Z_NO_FLUSH);
    }
  }
  zs.avail_in = 0;
  run(Z_FINISH);
  out.resize(outPos);
}

uint16_t nameFlags(const std::string& name) {
  // Bit 11: the name is UTF-8 (set only when it is not plain ASCII, as zipfile does).
  for (unsigned char c : name)
    if (c >= 0x80) return 0x0800;
  return 0;
}

}  // namespace

uint32_t zipCrc32(std::string_view data, uint32_t crc) {
  if (data.empty()) return crc;  // zlib treats a null buffer as "return the initial value"
  return uint32_t(crc32_z(crc, reinterpret_cast<const Bytef*>(data.data()), data.size()));
}

std::vector<ZipEntry> listZipEntries(std::string_view zip, const std::string& where) {
  const uint64_t n = zip.size();
  if (n == 0) throw InputError(where, "empty file (not a zip archive)");

  // The end-of-central-directory record: the last 22 bytes, or earlier by the length
  // of an archive comment (at most 65535 bytes).
  uint64_t eocd = kNone;
  if (n >= 22) {
    const uint64_t lowest = n - 22 > 0xFFFF ? n - 22 - 0xFFFF : 0;
    for (uint64_t p = n - 22 + 1; p-- > lowest;) {
      if (rd32(zip, p) == kEndSig && p + 22 + rd16(zip, p + 20) <= n) {
        eocd = p;
        break;
      }
    }
  }
  if (eocd == kNone) {
    if (startsWith(zip, "PK\x03\x04"))
      throw InputError(where, "truncated zip archive (the end-of-central-directory record is missing)");
    if (startsWith(zip, "\x93NUMPY")) throw InputError(where, "not a zip archive (it is a single .npy array)");
    throw InputError(where, "not a zip archive");
  }

  uint64_t disk = rd16(zip, eocd + 4), cdDisk = rd16(zip, eocd + 6);
  uint64_t count = rd16(zip, eocd + 10), cdSize = rd32(zip, eocd + 12), cdOffset = rd32(zip, eocd + 16);
  uint64_t cdLimit = eocd;  // the central directory must end before this
  if (eocd >= 20 && rd32(zip, eocd - 20) == kLocator64Sig) {
    const uint64_t loc = eocd - 20;
    const uint64_t e64 = rd64(zip, loc + 8);
    if (rd32(zip, loc + 4) != 0 || rd32(zip, loc + 16) > 1)
      throw InputError(where, "split (multi-disk) zip archives are not supported");
    if (e64 > loc || loc - e64 < 56 || rd32(zip, e64) != kEnd64Sig)
      throw InputError(where, "corrupt ZIP64 end-of-central-directory record (truncated or corrupt archive)");
    disk = rd32(zip, e64 + 16);
    cdDisk = rd32(zip, e64 + 20);
    count = rd64(zip, e64 + 32);
    cdSize = rd64(zip, e64 + 40);
    cdOffset = rd64(zip, e64 + 48);
    cdLimit = e64;
  }
  if (disk != 0 || cdDisk != 0) throw InputError(where, "split (multi-disk) zip archives are not supported");
  if (cdOffset > cdLimit || cdSize > cdLimit - cdOffset)
    throw InputError(where, "the central directory lies outside the file (truncated or corrupt archive)");
  if (count > cdSize / 46)
    throw InputError(where, "the central directory is too small for its " + std::to_string(count) +
                                " entries (corrupt archive)");

  std::vector<ZipEntry> entries;
  entries.reserve(size_t(count));
  const std::string_view cd = zip.substr(cdOffset, cdSize);
  uint64_t q = 0;
  for (uint64_t i = 0; i < count; ++i) {
    if (cd.size() - q < 46 || rd32(cd, q) != kCentralSig)
      throw InputError(where, "corrupt central directory at record " + std::to_string(i + 1) +
                                  " (corrupt archive)");
    ZipEntry e;
    e.flags = rd16(cd, q + 8);
    e.method = rd16(cd, q + 10);
    e.crc = rd32(cd, q + 16);
    e.compressedSize = rd32(cd, q + 20);
    e.size = rd32(cd, q + 24);
    const uint64_t nameLen = rd16(cd, q + 28), extraLen = rd16(cd, q + 30), commentLen = rd16(cd, q + 32);
    uint64_t diskStart = rd16(cd, q + 34);
    e.localOffset = rd32(cd, q + 42);
    if (46 + nameLen + extraLen + commentLen > cd.size() - q)
      throw InputError(where, "corrupt central directory at record " + std::to_string(i + 1) +
                                  " (corrupt archive)");
    e.name = std::string(cd.substr(q + 46, nameLen));
    applyZip64Extra(cd.substr(q + 46 + nameLen, extraLen), e, diskStart, where);
    if (diskStart != 0) throw InputError(where, "split (multi-disk) zip archives are not supported");
    q += 46 + nameLen + extraLen + commentLen;
    entries.push_back(std::move(e));
  }
  return entries;
}

uint64_t checkZipLocalHeader(std::string_view zip, const ZipEntry& e, const std::string& where) {
  const uint64_t n = zip.size(), lo = e.localOffset;
  if (lo > n || n - lo < 30 || rd32(zip, lo) != kLocalSig)
    throw InputError(where, "local header is missing (truncated or corrupt archive)");
  const uint64_t nameLen = rd16(zip, lo + 26), extraLen = rd16(zip, lo + 28);
  const uint64_t data = lo + 30 + nameLen + extraLen;
  if (data > n) throw InputError(where, "local header runs past the end of the file (truncated archive)");
  if (zip.substr(lo + 30, nameLen) != e.name)
    throw InputError(where, "local header and central directory disagree on the name (corrupt archive)");
  if (e.compressedSize > n - data)
    throw InputError(where, "data runs past the end of the file (truncated archive)");
  return data;
}

std::string_view zipEntryData(std::string_view zip, const ZipEntry& e, std::string& scratch,
                              const std::string& where) {
  if (e.flags & 1) throw InputError(where, "encrypted zip entries are not supported");
  if (e.method != 0 && e.method != 8)
    throw InputError(where, "zip compression method " + std::to_string(e.method) +
                                " is not supported (only stored and deflated)");
  const uint64_t data = checkZipLocalHeader(zip, e, where);
  const std::string_view raw = zip.substr(data, e.compressedSize);

  std::string_view out;
  if (e.method == 0) {
    if (e.compressedSize != e.size)
      throw InputError(where, "stored entry has " + std::to_string(e.compressedSize) +
                                  " bytes but claims " + std::to_string(e.size) + " (corrupt archive)");
    out = raw;
  } else {
    // Deflate cannot expand data by more than 1032:1 (a 258-byte match per 2 bits).
    if (e.size > 1032 * e.compressedSize + 64)
      throw InputError(where, "claims " + std::to_string(e.size) + " bytes from " +
                                  std::to_string(e.compressedSize) +
                                  " compressed bytes, more than deflate can produce (corrupt archive)");
    inflateInto(raw, e.size, scratch, where);
    out = scratch;
  }
  if (zipCrc32(out) != e.crc) throw InputError(where, "CRC mismatch (corrupt archive)");
  return out;
}

ZipWriter::ZipWriter(std::ostream& out, bool forceZip64) : out_(out), forceZip64_(forceZip64) {
  std::time_t now = std::time(nullptr);
  std::tm t{};
  localtime_r(&now, &t);
  const int year = std::clamp(t.tm_year + 1900, 1980, 2107);
  dosTime_ = uint16_t((t.tm_hour << 11) | (t.tm_min << 5) | (t.tm_sec / 2));
  dosDate_ = uint16_t(((year - 1980) << 9) | ((t.tm_mon + 1) << 5) | t.tm_mday);
}

void ZipWriter::write(const std::string& bytes) { write(std::string_view(bytes)); }

void ZipWriter::write(std::string_view bytes) {
  // Stream failures are reported by the caller (writeFileAtomic checks the stream).
  out_.write(bytes.data(), std::streamsize(bytes.size()));
  offset_ += bytes.size();
}

void ZipWriter::add(const std::string& name, const std::vector<std::string_view>& parts, bool deflate) {
  TRJ_ASSERT(!finished_, "ZipWriter::add after finish");
  TRJ_ASSERT(!name.empty() && name.size() <= 0xFFFF, "zip member name must have 1 to 65535 bytes");
  uint64_t size = 0;
  uint32_t crc = 0;
  for (std::string_view p : parts) {
    size += p.size();
    crc = zipCrc32(p, crc);
  }
  std::string packed;
  if (deflate) deflateParts(parts, size, packed);
  const uint64_t compressedSize = deflate ? packed.size() : size;
  const bool zip64 = forceZip64_ || size > kZip64Limit || compressedSize > kZip64Limit;

  Record r{name, uint16_t(deflate ? 8 : 0), crc, compressedSize, size, offset_};
  std::string h;
  put32(h, kLocalSig);
  put16(h, zip64 ? kVersion45 : kVersion20);
  put16(h, nameFlags(name));
  put16(h, r.method);
  put16(h, dosTime_);
  put16(h, dosDate_);
  put32(h, crc);
  put32(h, zip64 ? kMax32 : compressedSize);
  put32(h, zip64 ? kMax32 : size);
  put16(h, name.size());
  put16(h, zip64 ? 20 : 0);
  h += name;
  if (zip64) {  // a local ZIP64 field holds both sizes (APPNOTE 4.5.3)
    put16(h, 1);
    put16(h, 16);
    put64(h, size);
    put64(h, compressedSize);
  }
  write(h);
  if (deflate) {
    write(packed);
  } else {
    for (std::string_view p : parts) write(p);
  }
  records_.push_back(std::move(r));
}

void ZipWriter::finish() {
  TRJ_ASSERT(!finished_, "ZipWriter::finish called twice");
  finished_ = true;
  const uint64_t cdOffset = offset_;
  for (const Record& r : records_) {
    const bool bigSizes = forceZip64_ || r.size > kZip64Limit || r.compressedSize > kZip64Limit;
    const bool bigOffset = forceZip64_ || r.localOffset > kZip64Limit;
    std::string extra;
    if (bigSizes || bigOffset) {
      put16(extra, 1);
      put16(extra, 8 * ((bigSizes ? 2 : 0) + (bigOffset ? 1 : 0)));
      if (bigSizes) {
        put64(extra, r.size);
        put64(extra, r.compressedSize);
      }
      if (bigOffset) put64(extra, r.localOffset);
    }
    const uint16_t version = extra.empty() ? kVersion20 : kVersion45;
    std::string h;
    put32(h, kCentralSig);
    put16(h, kMadeByUnix | version);
    put16(h, version);
    put16(h, nameFlags(r.name));
    put16(h, r.method);
    put16(h, dosTime_);
    put16(h, dosDate_);
    put32(h, r.crc);
    put32(h, bigSizes ? kMax32 : r.compressedSize);
    put32(h, bigSizes ? kMax32 : r.size);
    put16(h, r.name.size());
    put16(h, extra.size());
    put16(h, 0);                 // comment length
    put16(h, 0);                 // disk number start
    put16(h, 0);                 // internal attributes
    put32(h, uint64_t(0600) << 16);  // external attributes: a regular file, rw-------
    put32(h, bigOffset ? kMax32 : r.localOffset);
    h += r.name;
    h += extra;
    write(h);
  }
  const uint64_t cdSize = offset_ - cdOffset, count = records_.size();
  std::string h;
  if (forceZip64_ || count >= 0xFFFF || cdSize > kZip64Limit || cdOffset > kZip64Limit) {
    const uint64_t e64 = offset_;
    put32(h, kEnd64Sig);
    put64(h, 44);  // size of the rest of this record
    put16(h, kMadeByUnix | kVersion45);
    put16(h, kVersion45);
    put32(h, 0);  // this disk
    put32(h, 0);  // disk with the central directory
    put64(h, count);
    put64(h, count);
    put64(h, cdSize);
    put64(h, cdOffset);
    put32(h, kLocator64Sig);
    put32(h, 0);  // disk with the ZIP64 end record
    put64(h, e64);
    put32(h, 1);  // total number of disks
  }
  put32(h, kEndSig);
  put16(h, 0);
  put16(h, 0);
  put16(h, std::min<uint64_t>(count, 0xFFFF));
  put16(h, std::min<uint64_t>(count, 0xFFFF));
  put32(h, std::min<uint64_t>(cdSize, kMax32));
  put32(h, std::min<uint64_t>(cdOffset, kMax32));
  put16(h, 0);  // comment length
  write(h);
}

}  // namespace trj
