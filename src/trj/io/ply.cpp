#include "trj/io/ply.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>
#include <vector>

#include "trj/core/error.hpp"

namespace trj {

namespace {

enum class Type { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

bool typeOf(const std::string& name, Type& t) {
  static const std::map<std::string, Type> types = {
      {"char", Type::int8},     {"int8", Type::int8},       {"uchar", Type::uint8},   {"uint8", Type::uint8},
      {"short", Type::int16},   {"int16", Type::int16},     {"ushort", Type::uint16}, {"uint16", Type::uint16},
      {"int", Type::int32},     {"int32", Type::int32},     {"uint", Type::uint32},   {"uint32", Type::uint32},
      {"float", Type::float32}, {"float32", Type::float32}, {"double", Type::float64}, {"float64", Type::float64}};
  const auto it = types.find(name);
  if (it == types.end()) return false;
  t = it->second;
  return true;
}

size_t sizeOf(Type t) {
  switch (t) {
    case Type::int8: case Type::uint8: return 1;
    case Type::int16: case Type::uint16: return 2;
    case Type::int32: case Type::uint32: case Type::float32: return 4;
    case Type::float64: return 8;
  }
  return 1;
}

struct Property {
  std::string name;
  bool list = false;
  Type countType = Type::uint8;  ///< lists: the count's type
  Type type = Type::float32;     ///< the value's (a list's items')
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

enum class Format { ascii, little, big };

/// Values in the file's body, in order, whatever its format.
class Body {
 public:
  Body(std::string_view data, Format format, const std::string& where) : data_(data), format_(format), where_(where) {}

  /// The next value, of type `t`, as a double; `what` names it in errors.
  double next(Type t, const std::string& what) {
    if (format_ == Format::ascii) return nextText(what);
    const size_t n = sizeOf(t);
    if (data_.size() - at_ < n) throw InputError(where_, "the data ends inside " + what);
    unsigned char b[8];
    for (size_t i = 0; i < n; ++i) b[i] = static_cast<unsigned char>(data_[at_ + (format_ == Format::little ? i : n - 1 - i)]);
    at_ += n;
    switch (t) {
      case Type::int8: return double(int8_t(b[0]));
      case Type::uint8: return double(b[0]);
      case Type::int16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::uint16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::int32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::uint32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::float32: { float v; std::memcpy(&v, b, 4); return v; }
      case Type::float64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0;
  }

  /// Bytes (binary) or characters (ascii) not yet read: a bound on what can still come.
  size_t left() const { return data_.size() - at_; }

 private:
  double nextText(const std::string& what) {
    while (at_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[at_]))) ++at_;
    if (at_ == data_.size()) throw InputError(where_, "the data ends before " + what);
    size_t end = at_;
    while (end < data_.size() && !std::isspace(static_cast<unsigned char>(data_[end]))) ++end;
    const std::string token(data_.substr(at_, end - at_));
    at_ = end;
    if (token.size() > 64) throw InputError(where_, what + ": '" + token.substr(0, 20) + "...' is not a number");
    char* stop = nullptr;
    const double v = std::strtod(token.c_str(), &stop);
    if (stop != token.c_str() + token.size()) throw InputError(where_, what + ": '" + token + "' is not a number");
    return v;
  }

  std::string_view data_;
  size_t at_ = 0;
  Format format_;
  const std::string& where_;
};

}  // namespace

Mesh parsePly(std::string_view bytes, const std::string& where) {
  // ---- the header ------------------------------------------------------------------
  auto fail = [&](int line, const std::string& what) {
    throw InputError(where + ":" + std::to_string(line), "not a valid PLY header: " + what);
  };
  std::vector<Element> elements;
  Format format = Format::ascii;
  bool sawFormat = false;
  size_t at = 0;
  int lineNo = 0;
  while (true) {
    const size_t nl = bytes.find('\n', at);
    if (nl == std::string_view::npos || nl > 1 << 20) fail(lineNo + 1, "no end_header line");
    std::string line(bytes.substr(at, nl - at));
    at = nl + 1;
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream in(line);
    std::vector<std::string> w;
    for (std::string t; in >> t;) w.push_back(t);
    if (lineNo == 1) {
      if (line != "ply") fail(1, "the first line is not 'ply'");
      continue;
    }
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format") {
      if (w.size() != 3) fail(lineNo, "'format' needs a kind and a version");
      if (w[1] == "ascii") format = Format::ascii;
      else if (w[1] == "binary_little_endian") format = Format::little;
      else if (w[1] == "binary_big_endian") format = Format::big;
      else fail(lineNo, "format '" + w[1] + "' is not ascii, binary_little_endian or binary_big_endian");
      sawFormat = true;
    } else if (w[0] == "element") {
      if (w.size() != 3 || w[2].empty() || w[2].size() > 12 || w[2].find_first_not_of("0123456789") != std::string::npos)
        fail(lineNo, "'element' needs a name and a count");
      elements.push_back({w[1], std::stoull(w[2]), {}});
    } else if (w[0] == "property") {
      if (elements.empty()) fail(lineNo, "a property before any element");
      Property p;
      if (w.size() == 5 && w[1] == "list" && typeOf(w[2], p.countType) && typeOf(w[3], p.type)) {
        p.list = true;
        p.name = w[4];
      } else if (w.size() == 3 && typeOf(w[1], p.type)) {
        p.name = w[2];
      } else {
        fail(lineNo, "'property' needs a known type and a name");
      }
      elements.back().properties.push_back(p);
    } else if (w[0] == "end_header") {
      if (!sawFormat) fail(lineNo, "no 'format' line");
      break;
    } else {
      fail(lineNo, "unknown header line '" + line.substr(0, 40) + "'");
    }
  }
  // Each entry takes a byte at least: counts beyond the data are refused before anything is allocated.
  uint64_t entries = 0;
  for (const Element& e : elements) entries += e.count;
  const std::string_view data = bytes.substr(at);
  if (entries > data.size())
    throw InputError(where, "its elements count " + std::to_string(entries) + " entries, more than the data's " +
                                std::to_string(data.size()) + " bytes can hold");

  // ---- the body ----------------------------------------------------------------------
  Body body(data, format, where);
  std::vector<double> V;
  std::vector<int> F;
  int64_t vertexCount = -1;
  for (const Element& e : elements) {
    const bool isVertex = e.name == "vertex", isFace = e.name == "face";
    int xyz[3] = {-1, -1, -1};
    int indices = -1;
    for (size_t k = 0; k < e.properties.size(); ++k) {
      const Property& p = e.properties[k];
      if (isVertex && !p.list && (p.name == "x" || p.name == "y" || p.name == "z")) xyz[p.name[0] - 'x'] = int(k);
      if (isFace && p.list && (p.name == "vertex_indices" || p.name == "vertex_index")) indices = int(k);
    }
    if (isVertex) {
      if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) throw InputError(where, "element 'vertex' lacks an x, y or z property");
      vertexCount = int64_t(e.count);
      if (e.count > uint64_t(std::numeric_limits<int>::max() / 4)) throw InputError(where, "more vertices than trj can index");
      V.reserve(3 * e.count);
    }
    if (isFace && indices < 0) throw InputError(where, "element 'face' lacks a vertex_indices list");
    for (uint64_t i = 0; i < e.count; ++i) {
      const std::string entry = "element '" + e.name + "' entry " + std::to_string(i + 1);
      double pos[3] = {0, 0, 0};
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const Property& p = e.properties[k];
        if (!p.list) {
          const double v = body.next(p.type, entry);
          for (int d = 0; d < 3; ++d)
            if (isVertex && int(k) == xyz[d]) pos[d] = v;
          continue;
        }
        const double n = body.next(p.countType, entry + " (a list's length)");
        if (!(n >= 0) || n != std::floor(n) || n > double(body.left()))
          throw InputError(where, entry + ": a list length of " +
                                      (std::abs(n) < 1e15 ? std::to_string(int64_t(n)) : std::to_string(n)) +
                                      " items, more than the data holds or not a count");
        std::vector<double> items(static_cast<size_t>(n));
        for (double& x : items) x = body.next(p.type, entry);
        if (isFace && int(k) == indices && items.size() >= 3) {
          for (double x : items)
            if (!(x >= 0) || x != std::floor(x) || x >= double(std::max<int64_t>(vertexCount, 0)))
              throw InputError(where, entry + " uses vertex " + (std::abs(x) < 1e15 ? std::to_string(int64_t(x)) : std::to_string(x)) +
                                          ", but the file has " +
                                          std::to_string(std::max<int64_t>(vertexCount, 0)) + " vertices (before its faces)");
          appendFan(F, std::vector<int>(items.begin(), items.end()));
        }
      }
      if (isVertex) {
        for (int d = 0; d < 3; ++d)
          if (!std::isfinite(pos[d])) throw InputError(where, "vertex " + std::to_string(i + 1) + " has a non-finite coordinate");
        V.insert(V.end(), pos, pos + 3);
      }
    }
  }
  if (V.empty()) throw InputError(where, "no vertices (element 'vertex')");
  if (F.empty()) throw InputError(where, "no faces with three corners or more (element 'face')");
  return meshFromFlat(V, F);
}

}  // namespace trj
