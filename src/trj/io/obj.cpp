#include "trj/io/obj.hpp"

#include <filesystem>

#include <tiny_obj_loader.h>

#include <cmath>
#include <string_view>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/core/memory.hpp"

namespace trj {

namespace {

// tinyobjloader silently reads an unparsable number as 0 and does not always
// report out-of-range indices, so positions and face indices are checked here,
// line by line, before it runs: the error can then name the line.
void prevalidate(const std::string& text, const std::string& path) {
  struct FaceRef { int line; long index; long verticesSoFar; };
  std::vector<FaceRef> refs;
  long vertices = 0;
  size_t pos = 0;
  int line = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    ++line;
    const char* s = text.c_str() + pos;
    while (*s == ' ' || *s == '\t') ++s;
    const std::string where = path + ":" + std::to_string(line);
    if (s[0] == 'v' && (s[1] == ' ' || s[1] == '\t')) {
      std::istringstream in(std::string(s + 2, text.c_str() + end));
      for (int k = 0; k < 3; ++k) {
        std::string tok;
        if (!(in >> tok)) throw InputError(where, "vertex has fewer than 3 coordinates");
        char* stop = nullptr;
        double x = std::strtod(tok.c_str(), &stop);
        if (stop == tok.c_str() || *stop != '\0') throw InputError(where, "'" + tok + "' is not a number");
        if (!std::isfinite(x)) throw InputError(where, "non-finite coordinate '" + tok + "'");
        // tinyobjloader reads an exponent into an int, which overflows (undefined
        // behaviour) from 2^31 on (found by fuzzing on a 'vt' line, which is no longer
        // parsed: tests/data/fuzz/obj/exponent-overflow-vt.obj; 'v' lines use the same
        // parser). No double needs more than 3 digits of exponent.
        const size_t e = tok.find_first_of("eE");
        if (e != std::string::npos) {
          size_t d = e + 1 + (e + 1 < tok.size() && (tok[e + 1] == '+' || tok[e + 1] == '-'));
          while (d < tok.size() && tok[d] == '0') ++d;
          if (tok.size() - d > 4) throw InputError(where, "'" + tok + "' has an exponent out of range");
        }
      }
      ++vertices;
    } else if (s[0] == 'f' && (s[1] == ' ' || s[1] == '\t')) {
      std::istringstream in(std::string(s + 2, text.c_str() + end));
      std::string tok;
      int corners = 0;
      while (in >> tok) {
        char* stop = nullptr;
        long idx = std::strtol(tok.c_str(), &stop, 10);
        if (stop == tok.c_str() || (*stop != '\0' && *stop != '/' && *stop != '\r'))
          throw InputError(where, "face corner '" + tok + "' is not a vertex index");
        if (idx == 0) throw InputError(where, "vertex index 0 (OBJ indices start at 1)");
        refs.push_back({line, idx, vertices});
        ++corners;
      }
      if (corners < 3) throw InputError(where, "face has " + std::to_string(corners) + " corners (at least 3 needed)");
    }
    pos = end + 1;
  }
  for (const auto& r : refs) {
    long resolved = r.index > 0 ? r.index : r.verticesSoFar + r.index + 1;
    if (resolved < 1 || resolved > vertices)
      throw InputError(path + ":" + std::to_string(r.line),
                       "face uses vertex " + std::to_string(r.index) + ", but the file has " +
                           std::to_string(vertices) + " vertices");
  }
}

// Turns every line but vertices ('v') and faces ('f') into a comment, in place (line
// numbers stay): trj reads nothing else (a face's texture and normal indices are
// ignored), and tinyobjloader's parsers of the rest are where malformed input reaches
// undefined behaviour (found by fuzzing: a 'vw' skin weight's joint id of inf
// converted to int, tests/data/fuzz/obj/skin-weight-inf.obj; a 'vt' exponent past
// 2^31, exponent-overflow-vt.obj). Materials are not read either way.
void keepOnlyGeometry(std::string& text) {
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    size_t s = pos;
    while (s < end && (text[s] == ' ' || text[s] == '\t')) ++s;
    size_t e = s;
    while (e < end && text[e] != ' ' && text[e] != '\t' && text[e] != '\r') ++e;
    const std::string_view keyword(text.data() + s, e - s);
    if (s < end && keyword != "v" && keyword != "f") text[s] = '#';
    pos = end + 1;
  }
}

std::string firstLine(const std::string& s) {
  std::string l = s.substr(0, s.find('\n'));
  while (!l.empty() && (l.back() == '\r' || l.back() == ' ')) l.pop_back();
  return l;
}

}  // namespace

Mesh readObj(const std::string& path) {
  {  // tinyobjloader's arrays take about three times the text beside it
    std::error_code ec;
    const uintmax_t size = std::filesystem::file_size(path, ec);
    if (!ec) requireMemory(4.0 * double(size), path, "to read this OBJ");
  }
  return parseObj(readFile(path), path);
}

Mesh parseObj(std::string text, const std::string& path) {
  if (text.empty()) throw InputError(path, "file is empty");
  size_t probe = std::min<size_t>(text.size(), 4096);
  if (std::memchr(text.data(), '\0', probe) != nullptr)
    throw InputError(path, "binary data, not a text OBJ file");
  prevalidate(text, path);
  keepOnlyGeometry(text);

  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  config.mtl_search_path = "";  // materials are not needed
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(text, "", config)) {
    std::string msg = firstLine(reader.Error());
    throw InputError(path, msg.empty() ? "not a valid OBJ file" : msg);
  }
  if (!reader.Error().empty()) throw InputError(path, firstLine(reader.Error()));
  const auto& attrib = reader.GetAttrib();
  const int nv = int(attrib.vertices.size() / 3);
  if (nv == 0) throw InputError(path, "no vertices ('v' lines)");
  Mesh m;
  m.V.resize(nv, 3);
  for (int i = 0; i < nv; ++i)
    for (int d = 0; d < 3; ++d) {
      m.V(i, d) = attrib.vertices[size_t(3 * i + d)];
      // prevalidate reads each number with strtod; tinyobjloader's own parser can
      // still make NaN or inf of one that strtod reads as finite ("0.0E79898085").
      if (!std::isfinite(m.V(i, d)))
        throw InputError(path, "vertex " + std::to_string(i + 1) + " (its 'v' line) has a coordinate that reads as " +
                                   std::to_string(m.V(i, d)) + " (an exponent out of range?)");
    }
  size_t nf = 0;
  for (const auto& shape : reader.GetShapes()) nf += shape.mesh.num_face_vertices.size();
  if (nf == 0) throw InputError(path, "no faces ('f' lines)");
  m.F.resize(Eigen::Index(nf), 3);
  Eigen::Index f = 0;
  for (const auto& shape : reader.GetShapes()) {
    size_t offset = 0;
    for (unsigned char n : shape.mesh.num_face_vertices) {
      if (n != 3) throw InputError(path, "face " + std::to_string(f + 1) + " has " + std::to_string(n) + " corners after triangulation");
      for (int k = 0; k < 3; ++k) {
        int idx = shape.mesh.indices[offset + size_t(k)].vertex_index;
        if (idx < 0 || idx >= nv)
          throw InputError(path, "face " + std::to_string(f + 1) + " uses vertex " +
                                     std::to_string(idx + 1) + ", but the file has " +
                                     std::to_string(nv) + " vertices");
        m.F(f, k) = idx;
      }
      offset += n;
      ++f;
    }
  }
  return m;
}

std::string objText(const Mesh& m, const std::string& header) {
  std::string out;
  out.reserve(size_t(m.numVertices()) * 40 + size_t(m.numFaces()) * 24);
  std::istringstream h(header);
  for (std::string line; std::getline(h, line);) out += "# " + line + "\n";
  char buf[128];
  for (int i = 0; i < m.numVertices(); ++i) {
    int n = std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", m.V(i, 0), m.V(i, 1), m.V(i, 2));
    out.append(buf, size_t(n));
  }
  for (int f = 0; f < m.numFaces(); ++f) {
    int n = std::snprintf(buf, sizeof buf, "f %d %d %d\n", m.F(f, 0) + 1, m.F(f, 1) + 1, m.F(f, 2) + 1);
    out.append(buf, size_t(n));
  }
  return out;
}

void writeObj(const std::string& path, const Mesh& m, const std::string& header) {
  writeFileAtomic(path, objText(m, header));
}

}  // namespace trj
