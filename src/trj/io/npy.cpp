#include "trj/io/npy.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>
#include <ostream>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/io/zip_archive.hpp"

// The data is kept as the file's little-endian bytes and read with memcpy.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "trj's .npy code assumes a little-endian host");

namespace trj {
namespace {

constexpr std::string_view kMagic("\x93NUMPY", 6);
constexpr int kMaxDims = 64;  // numpy's NPY_MAXDIMS

// ---- small helpers ----------------------------------------------------------

bool isStringType(DType t) { return t == DType::unicode || t == DType::bytes; }

/// Bytes per element of a numeric dtype (0 for strings, whose width varies).
int64_t fixedItemsize(DType t) {
  switch (t) {
    case DType::f8: case DType::i8: case DType::u8: return 8;
    case DType::f4: case DType::i4: case DType::u4: return 4;
    case DType::i1: case DType::u1: case DType::b1: return 1;
    case DType::unicode: case DType::bytes: return 0;
  }
  return 0;
}

/// The descr numpy writes for this dtype ('<f8', '|u1', '<U6', '|S6').
std::string descrString(DType t, int64_t itemsize) {
  switch (t) {
    case DType::f4: return "<f4";
    case DType::f8: return "<f8";
    case DType::i1: return "|i1";
    case DType::i4: return "<i4";
    case DType::i8: return "<i8";
    case DType::u1: return "|u1";
    case DType::u4: return "<u4";
    case DType::u8: return "<u8";
    case DType::b1: return "|b1";
    case DType::unicode: return "<U" + std::to_string(itemsize / 4);
    case DType::bytes: return "|S" + std::to_string(itemsize);
  }
  return "?";
}

template <class T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
void store(uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

/// Printable excerpt of untrusted text for an error message.
std::string excerpt(std::string_view s, size_t max = 100) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\n' || s.back() == '\r' || s.back() == '\t'))
    s.remove_suffix(1);
  std::string out;
  for (size_t i = 0; i < s.size() && i < max; ++i) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7F) {
      out.push_back(char(c));
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  if (s.size() > max) out += "...";
  return out;
}

std::string numberString(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

// ---- the header dict: a tiny reader of the Python literals numpy writes ------

struct PyValue {
  enum class Kind { str, integer, boolean, none, tuple, list } kind = Kind::none;
  std::string text;        // str; the digits of an integer
  int64_t integer = 0;     // integer
  bool overflow = false;   // integer beyond int64
  bool boolean = false;    // boolean
  std::vector<PyValue> items;  // tuple, list
};

class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& where) : s_(text), where_(where) {}

  /// The dict's (key, value) pairs in file order; trailing whitespace is padding.
  std::vector<std::pair<std::string, PyValue>> dict() {
    std::vector<std::pair<std::string, PyValue>> out;
    space();
    expect('{');
    space();
    while (peek() != '}') {
      PyValue key = value(0);
      if (key.kind != PyValue::Kind::str) fail("keys must be strings");
      space();
      expect(':');
      out.emplace_back(key.text, value(0));
      space();
      if (peek() == ',') {
        ++pos_;
        space();
      } else if (peek() != '}') {
        fail("expected ',' or '}'");
      }
    }
    ++pos_;
    space();
    if (pos_ != s_.size()) fail("unexpected text after the dictionary");
    return out;
  }

 private:
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void space() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r'))
      ++pos_;
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(where_, "malformed .npy header (" + what + " at character " +
                                 std::to_string(pos_ + 1) + "): " + excerpt(s_));
  }

  PyValue value(int depth) {
    if (depth > 8) fail("nested too deeply");
    space();
    char c = peek();
    if (c == '\'' || c == '"') return string();
    if (c == '(' || c == '[') return sequence(depth);
    if (c == '-' || (c >= '0' && c <= '9')) return integer();
    if (std::isalpha(static_cast<unsigned char>(c))) {
      size_t start = pos_;
      while (std::isalnum(static_cast<unsigned char>(peek())) || peek() == '_') ++pos_;
      std::string_view word = s_.substr(start, pos_ - start);
      PyValue v;
      if ((word == "u" || word == "b" || word == "U" || word == "B") && (peek() == '\'' || peek() == '"'))
        return string();  // Python 2 u'...' or b'...'
      if (word == "True" || word == "False") {
        v.kind = PyValue::Kind::boolean;
        v.boolean = word == "True";
        return v;
      }
      if (word == "None") return v;
      pos_ = start;
      fail("unexpected name '" + std::string(word) + "'");
    }
    fail("unexpected character");
  }

  PyValue string() {
    const char quote = s_[pos_++];
    PyValue v;
    v.kind = PyValue::Kind::str;
    for (;;) {
      if (pos_ >= s_.size()) fail("unterminated string");
      char c = s_[pos_++];
      if (c == quote) break;
      if (c == '\\') {
        if (pos_ >= s_.size()) fail("unterminated string");
        c = s_[pos_++];
      }
      v.text.push_back(c);
    }
    return v;
  }

  PyValue integer() {
    PyValue v;
    v.kind = PyValue::Kind::integer;
    bool negative = false;
    if (peek() == '-') {
      negative = true;
      ++pos_;
    }
    if (!(peek() >= '0' && peek() <= '9')) fail("expected a digit");
    uint64_t mag = 0;
    if (negative) v.text = "-";
    while (peek() >= '0' && peek() <= '9') {
      v.text.push_back(s_[pos_]);
      const unsigned d = unsigned(s_[pos_++] - '0');
      if (mag > (uint64_t(std::numeric_limits<int64_t>::max()) - d) / 10) v.overflow = true;
      else mag = mag * 10 + d;
    }
    if (peek() == 'L' || peek() == 'l') ++pos_;  // Python 2 long
    v.integer = negative ? -int64_t(mag) : int64_t(mag);
    return v;
  }

  PyValue sequence(int depth) {
    const char close = s_[pos_] == '(' ? ')' : ']';
    PyValue v;
    v.kind = close == ')' ? PyValue::Kind::tuple : PyValue::Kind::list;
    ++pos_;
    space();
    while (peek() != close) {
      v.items.push_back(value(depth + 1));
      space();
      if (peek() == ',') {
        ++pos_;
        space();
      } else if (peek() != close) {
        fail(std::string("expected ',' or '") + close + "'");
      }
    }
    ++pos_;
    return v;
  }

  std::string_view s_;
  const std::string& where_;
  size_t pos_ = 0;
};

struct Descr {
  DType dtype;
  int64_t itemsize;
};

Descr parseDescr(const std::string& d, const std::string& where) {
  const std::string supported = " (supported: f4 f8 i1 i4 i8 u1 u4 u8 b1 U S)";
  std::string_view rest(d);
  char order = '=';
  if (!rest.empty() && std::strchr("<>=|", rest[0]) != nullptr) {
    order = rest[0];
    rest.remove_prefix(1);
  }
  if (rest.empty()) throw InputError(where, "dtype '" + excerpt(d) + "' is not a dtype");
  const char kind = rest[0];
  rest.remove_prefix(1);
  if (kind == 'O')
    throw InputError(where, "object arrays ('" + excerpt(d) +
                                "') are not supported: they hold pickled Python objects");
  int64_t n = 0;
  bool ok = !rest.empty() && rest.size() <= 9;  // at most 9 digits: n cannot overflow
  for (size_t i = 0; ok && i < rest.size(); ++i) {
    if (rest[i] < '0' || rest[i] > '9') ok = false;
    else n = n * 10 + (rest[i] - '0');
  }
  if (!ok) throw InputError(where, "dtype '" + excerpt(d) + "' is not supported" + supported);
  Descr out{DType::f8, 0};
  int64_t unit = n;  // bytes per byte-order unit
  switch (kind) {
    case 'f':
      if (n != 4 && n != 8) ok = false;
      out = {n == 4 ? DType::f4 : DType::f8, n};
      break;
    case 'i':
      if (n != 1 && n != 4 && n != 8) ok = false;
      out = {n == 1 ? DType::i1 : n == 4 ? DType::i4 : DType::i8, n};
      break;
    case 'u':
      if (n != 1 && n != 4 && n != 8) ok = false;
      out = {n == 1 ? DType::u1 : n == 4 ? DType::u4 : DType::u8, n};
      break;
    case 'b':
      if (n != 1) ok = false;
      out = {DType::b1, 1};
      break;
    case 'U':
      if (n < 1) ok = false;
      out = {DType::unicode, 4 * n};
      unit = 4;
      break;
    case 'S':
    case 'a':
      if (n < 1) ok = false;
      out = {DType::bytes, n};
      unit = 1;
      break;
    default:
      ok = false;
  }
  if (!ok) throw InputError(where, "dtype '" + excerpt(d) + "' is not supported" + supported);
  if (order == '>' && unit > 1)
    throw InputError(where, "big-endian '" + d + "' is not supported");
  return out;
}

/// Copies Fortran-order (first index fastest) elements of `shape` into C order.
void fortranToC(const uint8_t* src, uint8_t* dst, const std::vector<int64_t>& shape, int64_t width) {
  const int d = int(shape.size());
  std::vector<int64_t> stride(static_cast<size_t>(d)), idx(static_cast<size_t>(d), 0);
  int64_t numel = 1;
  for (int k = 0; k < d; ++k) {
    stride[size_t(k)] = numel;
    numel *= shape[size_t(k)];
  }
  if (numel == 0) return;
  auto run = [&](auto copy) {
    int64_t s = 0;
    for (int64_t c = 0; c < numel; ++c) {
      copy(dst + c * width, src + s * width);
      for (int k = d - 1; k >= 0; --k) {
        const size_t kk = size_t(k);
        if (++idx[kk] < shape[kk]) {
          s += stride[kk];
          break;
        }
        s -= (shape[kk] - 1) * stride[kk];
        idx[kk] = 0;
      }
    }
  };
  switch (width) {
    case 1: run([](uint8_t* o, const uint8_t* i) { *o = *i; }); break;
    case 4: run([](uint8_t* o, const uint8_t* i) { std::memcpy(o, i, 4); }); break;
    case 8: run([](uint8_t* o, const uint8_t* i) { std::memcpy(o, i, 8); }); break;
    default: run([width](uint8_t* o, const uint8_t* i) { std::memcpy(o, i, size_t(width)); });
  }
}

NpyArray parseNpyView(std::string_view b, const std::string& where) {
  if (b.empty()) throw InputError(where, "empty, not a .npy array");
  if (b.substr(0, kMagic.size()) != kMagic) {
    if (b.size() < kMagic.size() && kMagic.substr(0, b.size()) == b)
      throw InputError(where, "truncated .npy header");
    if (static_cast<unsigned char>(b[0]) == 0x80)
      throw InputError(where, "is a Python pickle, not a .npy array (pickles are not supported)");
    if (b.substr(0, 4) == std::string_view("PK\x03\x04", 4))
      throw InputError(where, "is a zip archive (.npz), not a .npy array");
    throw InputError(where, "not a .npy array (bad magic)");
  }
  if (b.size() < 10) throw InputError(where, "truncated .npy header");
  const int major = static_cast<unsigned char>(b[6]), minor = static_cast<unsigned char>(b[7]);
  if (!((major == 1 || major == 2 || major == 3) && minor == 0))
    throw InputError(where, ".npy format version " + std::to_string(major) + "." + std::to_string(minor) +
                                " is not supported (1.0, 2.0 and 3.0 are)");
  const auto* u = reinterpret_cast<const unsigned char*>(b.data());
  uint64_t headerLen, start;
  if (major == 1) {
    headerLen = uint64_t(u[8]) | (uint64_t(u[9]) << 8);
    start = 10;
  } else {
    if (b.size() < 12) throw InputError(where, "truncated .npy header");
    headerLen = uint64_t(u[8]) | (uint64_t(u[9]) << 8) | (uint64_t(u[10]) << 16) | (uint64_t(u[11]) << 24);
    start = 12;
  }
  if (headerLen > b.size() - start)
    throw InputError(where, "truncated .npy header (it claims " + std::to_string(headerLen) + " bytes, " +
                                std::to_string(b.size() - start) + " remain)");

  // v1.0/2.0 headers are latin-1, 3.0 UTF-8; everything we accept is ASCII.
  const std::string_view header = b.substr(start, headerLen);
  const PyValue* descr = nullptr;
  const PyValue* fortran = nullptr;
  const PyValue* shape = nullptr;
  auto pairs = HeaderParser(header, where).dict();
  for (const auto& [key, value] : pairs) {
    if (key == "descr") descr = &value;
    else if (key == "fortran_order") fortran = &value;
    else if (key == "shape") shape = &value;
    else throw InputError(where, "unexpected key '" + excerpt(key) + "' in the .npy header");
  }
  if (descr == nullptr) throw InputError(where, ".npy header has no 'descr'");
  if (fortran == nullptr) throw InputError(where, ".npy header has no 'fortran_order'");
  if (shape == nullptr) throw InputError(where, ".npy header has no 'shape'");

  if (descr->kind == PyValue::Kind::list)
    throw InputError(where, "structured (record) dtypes are not supported");
  if (descr->kind == PyValue::Kind::tuple) throw InputError(where, "sub-array dtypes are not supported");
  if (descr->kind != PyValue::Kind::str) throw InputError(where, "'descr' in the .npy header is not a string");
  if (fortran->kind != PyValue::Kind::boolean)
    throw InputError(where, "'fortran_order' in the .npy header is not True or False");
  if (shape->kind != PyValue::Kind::tuple) throw InputError(where, "'shape' in the .npy header is not a tuple");
  const Descr dt = parseDescr(descr->text, where);

  NpyArray a;
  a.dtype = dt.dtype;
  a.itemsize = dt.itemsize;
  if (shape->items.size() > size_t(kMaxDims))
    throw InputError(where, "shape has " + std::to_string(shape->items.size()) + " dimensions (at most 64)");
  bool tooLarge = false;
  int64_t numel = 1;
  std::string shapeText = "(";
  for (const PyValue& d : shape->items)
    shapeText += (shapeText.size() > 1 ? ", " : "") + excerpt(d.text, 40);
  shapeText += shape->items.size() == 1 ? ",)" : ")";
  for (const PyValue& d : shape->items) {
    if (d.kind != PyValue::Kind::integer) throw InputError(where, "shape holds a value that is not an integer");
    if (d.overflow) {
      tooLarge = true;
      continue;
    }
    if (d.integer < 0) throw InputError(where, "shape has a negative dimension " + std::to_string(d.integer));
    a.shape.push_back(d.integer);
    if (d.integer != 0 && numel > std::numeric_limits<int64_t>::max() / d.integer) tooLarge = true;
    else numel *= d.integer;
  }
  if (!tooLarge && numel != 0 && a.itemsize > std::numeric_limits<int64_t>::max() / numel) tooLarge = true;
  if (tooLarge) throw InputError(where, "shape " + shapeText + " " + dtypeName(a.dtype, a.itemsize) + " is too large");

  const uint64_t dataStart = start + headerLen;
  const uint64_t have = b.size() - dataStart, want = uint64_t(numel) * uint64_t(a.itemsize);
  if (have != want)
    throw InputError(where, "data is " + std::to_string(have) + " bytes, header says " + shapeString(a.shape) +
                                " " + dtypeName(a.dtype, a.itemsize) + " = " + std::to_string(want));

  const auto* src = reinterpret_cast<const uint8_t*>(b.data() + dataStart);
  if (fortran->boolean && a.shape.size() >= 2) {
    a.data.resize(size_t(want));
    fortranToC(src, a.data.data(), a.shape, a.itemsize);
  } else {
    a.data.assign(src, src + want);
  }
  return a;
}

/// Checks the invariants a writer relies on; a failure is a bug in the caller.
void checkConsistent(const NpyArray& a) {
  const int64_t fixed = fixedItemsize(a.dtype);
  if (fixed != 0) TRJ_ASSERT(a.itemsize == fixed, "NpyArray itemsize does not match its dtype");
  if (a.dtype == DType::unicode) TRJ_ASSERT(a.itemsize > 0 && a.itemsize % 4 == 0, "bad '<U' itemsize");
  if (a.dtype == DType::bytes) TRJ_ASSERT(a.itemsize > 0, "bad '|S' itemsize");
  TRJ_ASSERT(a.shape.size() <= size_t(kMaxDims), "NpyArray has more than 64 dimensions");
  for (int64_t d : a.shape) TRJ_ASSERT(d >= 0, "NpyArray has a negative dimension");
  TRJ_ASSERT(a.data.size() == uint64_t(a.numel()) * uint64_t(a.itemsize),
             "NpyArray data size does not match shape x itemsize");
}

/// The magic, version, length and padded header dict, as numpy 1.23+ writes them.
std::string npyHeader(const NpyArray& a) {
  checkConsistent(a);
  std::string dict = "{'descr': '" + descrString(a.dtype, a.itemsize) +
                     "', 'fortran_order': False, 'shape': " + shapeString(a.shape) + ", }";
  // numpy leaves room to grow the first axis in place (GROWTH_AXIS_MAX_DIGITS = 21).
  if (!a.shape.empty()) dict.append(21 - std::min<size_t>(21, std::to_string(a.shape[0]).size()), ' ');
  const uint64_t hlen = dict.size() + 1;  // with the final '\n'
  int major = 1;
  uint64_t prefix = 10;
  uint64_t pad = 64 - (prefix + hlen) % 64;
  if (hlen + pad > 0xFFFF) {
    major = 2;
    prefix = 12;
    pad = 64 - (prefix + hlen) % 64;
  }
  const uint64_t len = hlen + pad;
  std::string out(kMagic);
  out.push_back(char(major));
  out.push_back('\0');
  for (uint64_t i = 0; i < prefix - 8; ++i) out.push_back(char((len >> (8 * i)) & 0xFF));
  out += dict;
  out.append(size_t(pad), ' ');
  out.push_back('\n');
  return out;
}

/// The whole file in one allocation. Throws InputError naming `path`.
std::string readBinaryFile(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a folder, expected a file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  const std::streamoff size = in.tellg();
  if (size < 0) return readFile(path);  // not seekable: let the generic reader stream it
  std::string bytes(size_t(size), '\0');
  in.seekg(0);
  in.read(bytes.data(), size);
  if (in.gcount() != size) throw InputError(path, "read failed (the file changed while reading?)");
  return bytes;
}

/// The code point starting at s[i]; advances i. Clears `ok` on malformed UTF-8.
uint32_t decodeUtf8(std::string_view s, size_t& i, bool& ok) {
  const auto c = static_cast<unsigned char>(s[i]);
  size_t n;
  uint32_t cp;
  if (c < 0x80) {
    ++i;
    return c;
  } else if ((c >> 5) == 0x6) {
    n = 1, cp = c & 0x1F;
  } else if ((c >> 4) == 0xE) {
    n = 2, cp = c & 0x0F;
  } else if ((c >> 3) == 0x1E) {
    n = 3, cp = c & 0x07;
  } else {
    ok = false;
    ++i;
    return 0;
  }
  if (s.size() - i - 1 < n) {
    ok = false;
    i = s.size();
    return 0;
  }
  for (size_t k = 1; k <= n; ++k) {
    const auto cc = static_cast<unsigned char>(s[i + k]);
    if ((cc >> 6) != 0x2) ok = false;
    cp = (cp << 6) | (cc & 0x3F);
  }
  static const uint32_t minimum[4] = {0, 0x80, 0x800, 0x10000};
  if (cp < minimum[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) ok = false;
  i += n + 1;
  return cp;
}

void appendUtf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out.push_back(char(cp));
  } else if (cp < 0x800) {
    out.push_back(char(0xC0 | (cp >> 6)));
    out.push_back(char(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out.push_back(char(0xE0 | (cp >> 12)));
    out.push_back(char(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(char(0x80 | (cp & 0x3F)));
  } else {
    out.push_back(char(0xF0 | (cp >> 18)));
    out.push_back(char(0x80 | ((cp >> 12) & 0x3F)));
    out.push_back(char(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(char(0x80 | (cp & 0x3F)));
  }
}

/// Calls f(i, value-as-T) for every element of a numeric array.
template <class F>
void forEachNumeric(const NpyArray& a, F&& f) {
  const uint8_t* p = a.data.data();
  const int64_t n = a.numel();
  switch (a.dtype) {
    case DType::f4: for (int64_t i = 0; i < n; ++i) f(i, load<float>(p + 4 * i)); break;
    case DType::f8: for (int64_t i = 0; i < n; ++i) f(i, load<double>(p + 8 * i)); break;
    case DType::i1: for (int64_t i = 0; i < n; ++i) f(i, load<int8_t>(p + i)); break;
    case DType::i4: for (int64_t i = 0; i < n; ++i) f(i, load<int32_t>(p + 4 * i)); break;
    case DType::i8: for (int64_t i = 0; i < n; ++i) f(i, load<int64_t>(p + 8 * i)); break;
    case DType::u1: for (int64_t i = 0; i < n; ++i) f(i, load<uint8_t>(p + i)); break;
    case DType::u4: for (int64_t i = 0; i < n; ++i) f(i, load<uint32_t>(p + 4 * i)); break;
    case DType::u8: for (int64_t i = 0; i < n; ++i) f(i, load<uint64_t>(p + 8 * i)); break;
    case DType::b1: for (int64_t i = 0; i < n; ++i) f(i, bool(p[i] != 0)); break;
    case DType::unicode: case DType::bytes: TRJ_ASSERT(false, "forEachNumeric on a string array");
  }
}

void requireNumeric(const NpyArray& a, const std::string& where) {
  if (isStringType(a.dtype)) throw InputError(where, "expected a numeric array, got " + describe(a));
  TRJ_ASSERT(a.data.size() == uint64_t(a.numel()) * uint64_t(a.itemsize),
             "NpyArray data size does not match shape x itemsize");
}

NpyArray makeNumeric(DType dtype, std::vector<int64_t> shape, size_t count) {
  TRJ_ASSERT(!isStringType(dtype), "fromDoubles/fromInt64 need a numeric dtype");
  NpyArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  a.itemsize = fixedItemsize(dtype);
  for (int64_t d : a.shape) TRJ_ASSERT(d >= 0, "negative dimension");
  TRJ_ASSERT(uint64_t(a.numel()) == count, "value count does not match the shape");
  a.data.resize(count * size_t(a.itemsize));
  return a;
}

[[noreturn]] void cannotHold(const std::string& value, DType dtype) {
  throw InputError("array", "value " + value + " cannot be stored as " + dtypeName(dtype, fixedItemsize(dtype)));
}

/// Stores integer `v` as element `i` of `a`, checking the dtype's range.
void storeInteger(NpyArray& a, size_t i, int64_t v) {
  uint8_t* p = a.data.data() + i * size_t(a.itemsize);
  auto range = [&](int64_t lo, int64_t hi) {
    if (v < lo || v > hi) cannotHold(std::to_string(v), a.dtype);
  };
  switch (a.dtype) {
    case DType::f4: store(p, float(v)); break;
    case DType::f8: store(p, double(v)); break;
    case DType::i1: range(-128, 127); store(p, int8_t(v)); break;
    case DType::i4: range(INT32_MIN, INT32_MAX); store(p, int32_t(v)); break;
    case DType::i8: store(p, v); break;
    case DType::u1: range(0, 255); store(p, uint8_t(v)); break;
    case DType::u4: range(0, UINT32_MAX); store(p, uint32_t(v)); break;
    case DType::u8: range(0, INT64_MAX); store(p, uint64_t(v)); break;
    case DType::b1: *p = v != 0; break;
    case DType::unicode: case DType::bytes: TRJ_ASSERT(false, "storeInteger on a string array");
  }
}

}  // namespace

// ---- NpyArray ------------------------------------------------------------------

int64_t NpyArray::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

std::vector<double> NpyArray::toDoubles(const std::string& where) const {
  requireNumeric(*this, where);
  std::vector<double> out(static_cast<size_t>(numel()));
  forEachNumeric(*this, [&](int64_t i, auto v) { out[size_t(i)] = double(v); });
  return out;
}

std::vector<int64_t> NpyArray::toInt64(const std::string& where) const {
  requireNumeric(*this, where);
  std::vector<int64_t> out(static_cast<size_t>(numel()));
  forEachNumeric(*this, [&](int64_t i, auto v) {
    using T = decltype(v);
    if constexpr (std::is_floating_point_v<T>) {
      // [-2^63, 2^63) is exactly representable at both ends.
      if (!(std::isfinite(v) && v == std::trunc(v) && v >= -9223372036854775808.0 && v < 9223372036854775808.0))
        throw InputError(where, "element " + std::to_string(i) + " is " + numberString(double(v)) +
                                    ", expected a whole number");
      out[size_t(i)] = int64_t(v);
    } else if constexpr (std::is_same_v<T, uint64_t>) {
      if (v > uint64_t(INT64_MAX))
        throw InputError(where, "element " + std::to_string(i) + " is " + std::to_string(v) +
                                    ", which does not fit in int64");
      out[size_t(i)] = int64_t(v);
    } else {
      out[size_t(i)] = int64_t(v);
    }
  });
  return out;
}

std::string NpyArray::toString(const std::string& where) const {
  if (!isStringType(dtype)) throw InputError(where, "expected a string, got " + describe(*this));
  if (numel() != 1) throw InputError(where, "expected a single string, got " + describe(*this));
  TRJ_ASSERT(data.size() == size_t(itemsize), "NpyArray data size does not match its itemsize");
  if (dtype == DType::bytes) {
    size_t n = data.size();
    while (n > 0 && data[n - 1] == 0) --n;
    return std::string(reinterpret_cast<const char*>(data.data()), n);
  }
  size_t n = data.size() / 4;
  while (n > 0 && load<uint32_t>(data.data() + 4 * (n - 1)) == 0) --n;
  std::string out;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t cp = load<uint32_t>(data.data() + 4 * i);
    if (cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
      throw InputError(where, "string holds an invalid code point " + std::to_string(cp));
    appendUtf8(out, cp);
  }
  return out;
}

Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> NpyArray::toMatrix(
    const std::string& where) const {
  if (ndim() != 2) throw InputError(where, "expected a 2-d array, got " + describe(*this));
  requireNumeric(*this, where);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(shape[0], shape[1]);
  double* out = m.data();
  forEachNumeric(*this, [&](int64_t i, auto v) { out[i] = double(v); });
  return m;
}

NpyArray NpyArray::fromDoubles(const std::vector<double>& v, std::vector<int64_t> shape, DType dtype) {
  NpyArray a = makeNumeric(dtype, std::move(shape), v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const double x = v[i];
    uint8_t* p = a.data.data() + i * size_t(a.itemsize);
    if (dtype == DType::f8) {
      store(p, x);
    } else if (dtype == DType::f4) {
      store(p, float(x));
    } else if (dtype == DType::b1) {
      *p = x != 0;
    } else if (dtype == DType::u8) {
      if (!(x >= 0 && x < 18446744073709551616.0 && x == std::trunc(x))) cannotHold(numberString(x), dtype);
      store(p, uint64_t(x));
    } else {
      if (!(x >= -9223372036854775808.0 && x < 9223372036854775808.0 && x == std::trunc(x)))
        cannotHold(numberString(x), dtype);
      storeInteger(a, i, int64_t(x));
    }
  }
  return a;
}

NpyArray NpyArray::fromInt64(const std::vector<int64_t>& v, std::vector<int64_t> shape, DType dtype) {
  NpyArray a = makeNumeric(dtype, std::move(shape), v.size());
  for (size_t i = 0; i < v.size(); ++i) storeInteger(a, i, v[i]);
  return a;
}

NpyArray NpyArray::fromString(const std::string& s, bool unicode) {
  NpyArray a;
  a.dtype = unicode ? DType::unicode : DType::bytes;
  if (!unicode) {
    a.itemsize = std::max<int64_t>(1, int64_t(s.size()));
    a.data.assign(size_t(a.itemsize), 0);
    std::memcpy(a.data.data(), s.data(), s.size());
    return a;
  }
  std::vector<uint32_t> cps;
  bool ok = true;
  for (size_t i = 0; i < s.size();) cps.push_back(decodeUtf8(s, i, ok));
  if (!ok) throw InputError("string '" + excerpt(s) + "'", "is not valid UTF-8");
  a.itemsize = 4 * std::max<int64_t>(1, int64_t(cps.size()));
  a.data.assign(size_t(a.itemsize), 0);
  for (size_t i = 0; i < cps.size(); ++i) store(a.data.data() + 4 * i, cps[i]);
  return a;
}

// ---- names -----------------------------------------------------------------------

std::string dtypeName(DType dtype, int64_t itemsize) {
  switch (dtype) {
    case DType::f4: return "float32";
    case DType::f8: return "float64";
    case DType::i1: return "int8";
    case DType::i4: return "int32";
    case DType::i8: return "int64";
    case DType::u1: return "uint8";
    case DType::u4: return "uint32";
    case DType::u8: return "uint64";
    case DType::b1: return "bool";
    case DType::unicode: case DType::bytes: return descrString(dtype, itemsize);
  }
  return "?";
}

std::string shapeString(const std::vector<int64_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

std::string describe(const NpyArray& a) { return dtypeName(a.dtype, a.itemsize) + " " + shapeString(a.shape); }

// ---- .npy --------------------------------------------------------------------------

NpyArray parseNpy(const std::string& bytes, const std::string& where) { return parseNpyView(bytes, where); }

std::string serializeNpy(const NpyArray& a) {
  std::string out = npyHeader(a);
  out.append(reinterpret_cast<const char*>(a.data.data()), a.data.size());
  return out;
}

NpyArray readNpy(const std::string& path) {
  const std::string bytes = readBinaryFile(path);
  if (bytes.empty()) throw InputError(path, "empty file, not a .npy array");
  return parseNpyView(bytes, path);
}

void writeNpy(const std::string& path, const NpyArray& a) {
  const std::string header = npyHeader(a);
  writeFileAtomic(path, [&](std::ostream& out) {
    out.write(header.data(), std::streamsize(header.size()));
    out.write(reinterpret_cast<const char*>(a.data.data()), std::streamsize(a.data.size()));
  });
}

// ---- .npz --------------------------------------------------------------------------

NpzArchive readNpz(const std::string& path) { return parseNpz(readBinaryFile(path), path); }

NpzArchive parseNpz(const std::string& bytes, const std::string& path) {
  const ZipReader zip(bytes, path);
  // Every name is checked first, so that the member at fault is named even when
  // libzip's consistency check failed too.
  std::set<std::string> names;
  std::vector<std::pair<std::string, const ZipMember*>> arrays;
  for (const ZipMember& m : zip.members()) {
    const std::string& name = m.name;
    const bool isArray = name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0 &&
                         name.rfind("__MACOSX/", 0) != 0;  // not a macOS resource fork
    const std::string key = isArray ? name.substr(0, name.size() - 4) : name;
    const std::string where = path + (isArray ? ": entry '" : ": member '") + excerpt(key, 200) + "'";
    if (!names.insert(name).second) throw InputError(where, "appears twice in the archive");
    if (!isArray) continue;  // other members are still checked by libzip's consistency checks
    zip.checkMember(m, where);
    arrays.emplace_back(key, &m);
  }
  zip.checkConsistent();
  NpzArchive out;
  for (const auto& [key, m] : arrays) {
    const std::string where = path + ": entry '" + excerpt(key, 200) + "'";
    try {
      out.emplace(key, parseNpyView(zip.read(*m, where), where));
    } catch (const std::bad_alloc&) {
      throw RuntimeFailure(where + ": out of memory (" + std::to_string(m->size) + " bytes)");
    }
  }
  return out;
}

void writeNpz(const std::string& path, const NpzArchive& entries, bool compress, bool zip64) {
  std::vector<std::string> headers;
  std::vector<ZipWriteMember> members;
  headers.reserve(entries.size());
  members.reserve(entries.size());
  for (const auto& [name, a] : entries) {
    TRJ_ASSERT(!name.empty(), "writeNpz: an entry has an empty name");
    headers.push_back(npyHeader(a));
    members.push_back({name + ".npy",
                       {headers.back(), std::string_view(reinterpret_cast<const char*>(a.data.data()), a.data.size())}});
  }
  const std::time_t now = std::time(nullptr);
  writeFileAtomic(path, [&](std::ostream& out) {
    try {
      writeZip(out, members, compress, zip64, now);
    } catch (const RuntimeFailure& e) {
      throw RuntimeFailure(path + ": " + e.what());
    }
  });
}

const NpyArray& npzEntry(const NpzArchive& a, const std::string& name, const std::string& path) {
  auto it = a.find(name);
  if (it != a.end()) return it->second;
  std::string have;
  for (const auto& [key, value] : a) have += (have.empty() ? "" : ", ") + key;
  throw InputError(path, "missing entry '" + name + "' (the archive has: " + (have.empty() ? "nothing" : have) + ")");
}

// ---- NpzReader ------------------------------------------------------------------

NpzShapes::NpzShapes(std::initializer_list<std::initializer_list<int64_t>> alternatives) {
  for (const auto& shape : alternatives) alternatives_.emplace_back(shape);
}

bool NpzShapes::accepts(const std::vector<int64_t>& shape) const {
  for (const std::vector<int64_t>& want : alternatives_) {
    bool ok = want.size() == shape.size();
    for (size_t i = 0; ok && i < want.size(); ++i) ok = want[i] == NpzReader::kAny || want[i] == shape[i];
    if (ok) return true;
  }
  return false;
}

std::string NpzShapes::describe() const {
  std::string out;
  for (const std::vector<int64_t>& want : alternatives_) {
    std::string s = "(";
    for (size_t i = 0; i < want.size(); ++i)
      s += (i > 0 ? ", " : "") + (want[i] == NpzReader::kAny ? std::string("any") : std::to_string(want[i]));
    s += want.size() == 1 ? ",)" : ")";
    out += (out.empty() ? "" : " or ") + s;
  }
  return out;
}

NpzReader::NpzReader(const std::string& path) : entries_(readNpz(path)), path_(path) {}

NpzReader::NpzReader(NpzArchive entries, std::string path) : entries_(std::move(entries)), path_(std::move(path)) {}

std::string NpzReader::where(const std::string& name) const { return path_ + ": entry '" + name + "'"; }

const NpyArray& NpzReader::entry(const std::string& name) const { return npzEntry(entries_, name, path_); }

const NpyArray& NpzReader::entry(const std::string& name, const NpzShapes& shapes, const std::string& expected) const {
  const NpyArray& e = entry(name);
  if (!shapes.accepts(e.shape))
    throw InputError(where(name), "has shape " + shapeString(e.shape) + ", expected " +
                                      (expected.empty() ? shapes.describe() : expected));
  return e;
}

const NpyArray& NpzReader::numeric(const NpyArray& e, const std::string& name) const {
  if (isStringType(e.dtype) || e.dtype == DType::b1)
    throw InputError(where(name), "has dtype " + dtypeName(e.dtype, e.itemsize) +
                                      (e.dtype == DType::b1 ? "" : " (a string array)") + ", expected numbers");
  TRJ_ASSERT(e.data.size() == uint64_t(e.numel()) * uint64_t(e.itemsize),
             "NpyArray data size does not match shape x itemsize");
  return e;
}

namespace {

/// "[0, 17]": the index of element `i` (C order) of an array of `shape`.
std::string indexString(const std::vector<int64_t>& shape, int64_t i) {
  std::vector<int64_t> index(shape.size());
  for (size_t k = shape.size(); k-- > 0;) {
    index[k] = shape[k] > 0 ? i % shape[k] : 0;
    i = shape[k] > 0 ? i / shape[k] : 0;
  }
  std::string out = "[";
  for (size_t k = 0; k < index.size(); ++k) out += (k > 0 ? ", " : "") + std::to_string(index[k]);
  return out + "]";
}

[[noreturn]] void nonFinite(const NpyArray& e, const std::string& where, int64_t i, double v) {
  std::ostringstream o;
  o << v << " at " << indexString(e.shape, i);  // v is nan, inf, or beyond float's range
  throw InputError(where, "contains a non-finite value (" + o.str() + ")");
}

/// Converts every element of numeric array `e` to double into `out` (numel() values),
/// refusing non-finite ones.
void finiteInto(const NpyArray& e, double* out, const std::string& where) {
  forEachNumeric(e, [&](int64_t i, auto v) {
    const double x = double(v);
    if (!std::isfinite(x)) nonFinite(e, where, i, x);
    out[i] = x;
  });
}

}  // namespace

NpzReader::RowMatrix NpzReader::matrix(const std::string& name, const NpzShapes& shapes,
                                       const std::string& expected) const {
  for (const std::vector<int64_t>& s : shapes.alternatives())
    TRJ_ASSERT(s.size() >= 2, "NpzReader::matrix needs shapes of 2 or more dimensions");
  const NpyArray& e = numeric(entry(name, shapes, expected), name);
  int64_t rows = 1;
  for (size_t i = 0; i + 1 < e.shape.size(); ++i) rows *= e.shape[i];
  RowMatrix m(rows, e.shape.back());
  finiteInto(e, m.data(), where(name));
  return m;
}

std::vector<double> NpzReader::doubles(const std::string& name, const NpzShapes& shapes,
                                       const std::string& expected) const {
  const NpyArray& e = numeric(entry(name, shapes, expected), name);
  std::vector<double> out(size_t(e.numel()));
  finiteInto(e, out.data(), where(name));
  return out;
}

std::vector<float> NpzReader::floats(const std::string& name, const NpzShapes& shapes,
                                     const std::string& expected) const {
  const NpyArray& e = numeric(entry(name, shapes, expected), name);
  const std::string w = where(name);
  std::vector<float> out(size_t(e.numel()));
  forEachNumeric(e, [&](int64_t i, auto v) {
    const float x = float(double(v));
    if (!std::isfinite(x)) nonFinite(e, w, i, double(v));
    out[size_t(i)] = x;
  });
  return out;
}

std::vector<int64_t> NpzReader::integers(const std::string& name, const NpzShapes& shapes,
                                         const std::string& expected) const {
  return numeric(entry(name, shapes, expected), name).toInt64(where(name));
}

double NpzReader::number(const std::string& name) const {
  const NpyArray& e = entry(name);
  if (e.numel() != 1) throw InputError(where(name), "has shape " + shapeString(e.shape) + ", expected one number");
  double x = 0;
  finiteInto(numeric(e, name), &x, where(name));
  return x;
}

std::string NpzReader::text(const std::string& name) const {
  const NpyArray& e = entry(name);
  if (!isStringType(e.dtype) || e.numel() != 1)
    throw InputError(where(name), "is " + describe(e) + ", expected a string ('<U' or '|S')");
  return e.toString(where(name));
}

}  // namespace trj
