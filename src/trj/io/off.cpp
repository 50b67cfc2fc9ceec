#include "trj/io/off.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

#include "trj/core/error.hpp"

namespace trj {

namespace {

/// The text's lines without comments and blank lines, each split into words, with
/// their line numbers.
struct Lines {
  std::string_view text;
  size_t at = 0;
  int number = 0;

  /// The next line with words; false at the end.
  bool next(std::vector<std::string_view>& words, int& lineNo) {
    while (at < text.size()) {
      size_t nl = text.find('\n', at);
      if (nl == std::string_view::npos) nl = text.size();
      std::string_view line = text.substr(at, nl - at);
      at = nl + 1;
      ++number;
      const size_t hash = line.find('#');
      if (hash != std::string_view::npos) line = line.substr(0, hash);
      words.clear();
      for (size_t i = 0; i < line.size();) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
        size_t j = i;
        while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
        if (j > i) words.push_back(line.substr(i, j - i));
        i = j;
      }
      if (!words.empty()) {
        lineNo = number;
        return true;
      }
    }
    return false;
  }
};

bool toNumber(std::string_view w, double& v) {
  if (w.empty() || w.size() > 64) return false;
  const std::string s(w);
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

}  // namespace

Mesh parseOff(std::string_view text, const std::string& where) {
  Lines lines{text};
  std::vector<std::string_view> w;
  int lineNo = 0;
  auto fail = [&](const std::string& what) { throw InputError(where + ":" + std::to_string(lineNo), what); };
  if (!lines.next(w, lineNo)) throw InputError(where, "file is empty");
  // The keyword: [ST][C][N][4]OFF; the counts may follow on its line.
  std::string_view key = w[0];
  if (key.size() < 3 || key.substr(key.size() - 3) != "OFF") fail("not an OFF file (no 'OFF' header)");
  const std::string_view prefix = key.substr(0, key.size() - 3);
  if (prefix.find_first_not_of("STCN") != std::string_view::npos) fail("'" + std::string(key) + "': an OFF variant trj does not read");
  std::vector<std::string_view> counts(w.begin() + 1, w.end());
  if (counts.empty()) {
    if (!lines.next(w, lineNo)) fail("no vertex and face counts after the header");
    counts = w;
  }
  double nv = 0, nf = 0;
  if (counts.size() < 2 || !toNumber(counts[0], nv) || !toNumber(counts[1], nf) || !(nv >= 0) || !(nf >= 0) ||
      nv != std::floor(nv) || nf != std::floor(nf))
    fail("expected the vertex, face (and edge) counts");
  // Each vertex and face takes a line of a few characters at least.
  if (nv + nf > double(text.size())) fail("counts of " + std::to_string(int64_t(std::min(nv, 1e15))) + " vertices and " +
                                          std::to_string(int64_t(std::min(nf, 1e15))) + " faces, more than the file holds");
  if (nv > double(std::numeric_limits<int>::max() / 4)) fail("more vertices than trj can index");
  const int64_t vertices = int64_t(nv), faces = int64_t(nf);
  std::vector<double> V;
  V.reserve(size_t(3 * vertices));
  for (int64_t i = 0; i < vertices; ++i) {
    if (!lines.next(w, lineNo)) throw InputError(where, "the file ends after " + std::to_string(i) + " of its " + std::to_string(vertices) + " vertices");
    double p[3];
    if (w.size() < 3 || !toNumber(w[0], p[0]) || !toNumber(w[1], p[1]) || !toNumber(w[2], p[2]))
      fail("vertex " + std::to_string(i + 1) + ": expected three numbers");
    for (double x : p)
      if (!std::isfinite(x)) fail("vertex " + std::to_string(i + 1) + " has a non-finite coordinate");
    V.insert(V.end(), p, p + 3);
  }
  std::vector<int> F;
  for (int64_t f = 0; f < faces; ++f) {
    if (!lines.next(w, lineNo)) throw InputError(where, "the file ends after " + std::to_string(f) + " of its " + std::to_string(faces) + " faces");
    double n = 0;
    if (!toNumber(w[0], n) || !(n >= 0) || n != std::floor(n) || n + 1 > double(w.size()))
      fail("face " + std::to_string(f + 1) + ": expected a corner count and that many vertex indices");
    std::vector<int> idx;
    for (size_t k = 1; k <= size_t(n); ++k) {
      double x = 0;
      if (!toNumber(w[k], x) || !(x >= 0) || x != std::floor(x) || x >= double(vertices))
        fail("face " + std::to_string(f + 1) + " uses vertex '" + std::string(w[k]) + "', but the file has " +
             std::to_string(vertices) + " vertices (counted from 0)");
      idx.push_back(int(x));
    }
    appendFan(F, idx);
  }
  if (V.empty()) throw InputError(where, "no vertices");
  if (F.empty()) throw InputError(where, "no faces with three corners or more");
  return meshFromFlat(V, F);
}

}  // namespace trj
