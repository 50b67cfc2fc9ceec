#include "trj/io/palette.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "trj/core/error.hpp"

namespace trj {

Palette::Palette(std::vector<Rgb> colours) : colours_(std::move(colours)) {
  if (colours_.empty() || colours_.size() > 256)
    throw InputError("palette", "needs 1 to 256 colours, got " + std::to_string(colours_.size()));
  buildLookup();
}

void Palette::buildLookup() {
  lookup_.assign(32768, 0);
  for (int cell = 0; cell < 32768; ++cell) {
    int r = ((cell >> 10) & 31) * 8 + 4, g = ((cell >> 5) & 31) * 8 + 4, b = (cell & 31) * 8 + 4;
    int best = 0, bestD = 1 << 30;
    for (size_t i = 0; i < colours_.size(); ++i) {
      int dr = r - colours_[i].r, dg = g - colours_[i].g, db = b - colours_[i].b;
      int d = dr * dr + dg * dg + db * db;
      if (d < bestD) {
        bestD = d;
        best = int(i);
      }
    }
    lookup_[size_t(cell)] = uint8_t(best);
  }
}

void Palette::quantize(const Image& img, std::vector<uint8_t>& indices) const {
  TRJ_ASSERT(!lookup_.empty(), "palette used before it was built");
  size_t n = size_t(img.width) * size_t(img.height);
  indices.resize(n);
  const uint8_t* p = img.rgb.data();
  for (size_t i = 0; i < n; ++i, p += 3) indices[i] = nearest({p[0], p[1], p[2]});
}

Palette Palette::fixedCube() {
  std::vector<Rgb> c;
  for (int r = 0; r < 6; ++r)
    for (int g = 0; g < 7; ++g)
      for (int b = 0; b < 6; ++b)
        c.push_back({uint8_t(r * 51), uint8_t(std::lround(g * 255.0 / 6)), uint8_t(b * 51)});
  for (int v : {32, 96, 160, 224}) c.push_back({uint8_t(v), uint8_t(v), uint8_t(v)});
  return Palette(std::move(c));
}

namespace {
struct Cell {
  uint16_t key;  // 5:5:5
  uint32_t count;
  uint64_t sum[3];
};
struct Box {
  int begin, end;  // range in the cell array
  uint64_t population;
  int longestAxis, range;
};

int channel(uint16_t key, int axis) { return (key >> (10 - 5 * axis)) & 31; }

void measure(const std::vector<Cell>& cells, Box& b) {
  int lo[3] = {31, 31, 31}, hi[3] = {0, 0, 0};
  b.population = 0;
  for (int i = b.begin; i < b.end; ++i) {
    b.population += cells[size_t(i)].count;
    for (int a = 0; a < 3; ++a) {
      int v = channel(cells[size_t(i)].key, a);
      lo[a] = std::min(lo[a], v);
      hi[a] = std::max(hi[a], v);
    }
  }
  b.longestAxis = 0;
  b.range = -1;
  for (int a = 0; a < 3; ++a)
    if (hi[a] - lo[a] > b.range) {
      b.range = hi[a] - lo[a];
      b.longestAxis = a;
    }
}
}  // namespace

Palette Palette::medianCut(const std::vector<const Image*>& samples, int maxColours) {
  if (maxColours < 2 || maxColours > 256)
    throw InputError("palette", "maxColours must be 2..256, got " + std::to_string(maxColours));
  std::vector<Cell> hist(32768);
  for (int i = 0; i < 32768; ++i) hist[size_t(i)] = {uint16_t(i), 0, {0, 0, 0}};
  for (const Image* img : samples) {
    if (!img || img->empty()) continue;
    const uint8_t* p = img->rgb.data();
    size_t n = size_t(img->width) * size_t(img->height);
    for (size_t i = 0; i < n; ++i, p += 3) {
      Cell& c = hist[size_t(((p[0] >> 3) << 10) | ((p[1] >> 3) << 5) | (p[2] >> 3))];
      ++c.count;
      c.sum[0] += p[0];
      c.sum[1] += p[1];
      c.sum[2] += p[2];
    }
  }
  std::vector<Cell> cells;
  for (const Cell& c : hist)
    if (c.count) cells.push_back(c);
  if (cells.empty()) return Palette({Rgb{}});

  std::vector<Box> boxes;
  Box all{0, int(cells.size()), 0, 0, 0};
  measure(cells, all);
  boxes.push_back(all);
  while (int(boxes.size()) < maxColours) {
    // Split the box with the largest population-weighted extent.
    int pick = -1;
    double bestScore = 0;
    for (size_t i = 0; i < boxes.size(); ++i) {
      const Box& b = boxes[i];
      if (b.end - b.begin < 2) continue;
      double score = double(b.range + 1) * std::sqrt(double(b.population));
      if (score > bestScore) {
        bestScore = score;
        pick = int(i);
      }
    }
    if (pick < 0) break;
    Box b = boxes[size_t(pick)];
    int axis = b.longestAxis;
    std::sort(cells.begin() + b.begin, cells.begin() + b.end, [axis](const Cell& x, const Cell& y) {
      return channel(x.key, axis) < channel(y.key, axis);
    });
    uint64_t half = b.population / 2, acc = 0;
    int split = b.begin + 1;
    for (int i = b.begin; i < b.end - 1; ++i) {
      acc += cells[size_t(i)].count;
      split = i + 1;
      if (acc >= half) break;
    }
    Box lo{b.begin, split, 0, 0, 0}, hi{split, b.end, 0, 0, 0};
    measure(cells, lo);
    measure(cells, hi);
    boxes[size_t(pick)] = lo;
    boxes.push_back(hi);
  }
  std::vector<Rgb> colours;
  for (const Box& b : boxes) {
    uint64_t s[3] = {0, 0, 0}, n = 0;
    for (int i = b.begin; i < b.end; ++i) {
      n += cells[size_t(i)].count;
      for (int a = 0; a < 3; ++a) s[a] += cells[size_t(i)].sum[a];
    }
    colours.push_back({uint8_t((s[0] + n / 2) / n), uint8_t((s[1] + n / 2) / n),
                       uint8_t((s[2] + n / 2) / n)});
  }
  return Palette(std::move(colours));
}

}  // namespace trj
