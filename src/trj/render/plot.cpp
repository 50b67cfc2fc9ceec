#include "trj/render/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/render/text.hpp"

namespace trj {

namespace {

const Rgb kSeriesColours[10] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},
                                {148, 103, 189}, {140, 86, 75},  {227, 119, 194}, {127, 127, 127},
                                {188, 189, 34},  {23, 190, 207}};

struct Axis {
  bool log = false;
  double lo = 0, hi = 1;  // in plotted units (log10 of the value when log)
  std::vector<double> ticks;  // plotted units
  double map(double v) const { return log ? std::log10(v) : v; }
};

double niceStep(double raw) {
  double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

Axis linearAxis(double lo, double hi, int target) {
  Axis a;
  if (!(hi > lo)) {
    double pad = std::max(std::fabs(lo) * 0.1, 1e-9);
    if (lo == 0 && hi == 0) pad = 1;
    lo -= pad;
    hi += pad;
  }
  double step = niceStep((hi - lo) / target);
  a.lo = std::floor(lo / step + 1e-9) * step;
  a.hi = std::ceil(hi / step - 1e-9) * step;
  for (double v = a.lo; v <= a.hi + 0.5 * step; v += step) a.ticks.push_back(std::fabs(v) < 1e-12 * step ? 0 : v);
  return a;
}

Axis logAxis(double lo, double hi) {
  Axis a;
  a.log = true;
  // A little slack so a series sitting exactly on a power of ten is not hidden by the axis.
  double l = std::floor(std::log10(lo) - 0.02), h = std::ceil(std::log10(hi) - 1e-9);
  if (h <= l) h = l + 1;
  a.lo = l;
  a.hi = h;
  int decades = int(h - l);
  int every = std::max(1, (decades + 7) / 8);
  for (int d = int(l); d <= int(h); d += every) {
    a.ticks.push_back(d);
    if (decades <= 2 && d < int(h)) {
      a.ticks.push_back(d + std::log10(2.0));
      a.ticks.push_back(d + std::log10(5.0));
    }
  }
  std::sort(a.ticks.begin(), a.ticks.end());
  return a;
}

std::string formatTick(double v, bool log) {
  if (log) v = std::pow(10.0, v);
  char buf[32];
  if (v == 0) return "0";
  double av = std::fabs(v);
  if (av >= 1e5 || av < 1e-3) {
    int e = int(std::floor(std::log10(av) + 1e-9));
    double m = v / std::pow(10.0, e);
    if (std::fabs(m - std::round(m)) < 1e-6)
      std::snprintf(buf, sizeof buf, "%.0fe%d", m, e);
    else
      std::snprintf(buf, sizeof buf, "%.1fe%d", m, e);
  } else {
    std::snprintf(buf, sizeof buf, "%.4g", v);
  }
  return buf;
}

// Coverage of a line of half-width hw at distance d from its centre line.
float coverage(float d, float hw) { return std::min(1.0f, std::max(0.0f, hw + 0.5f - d)); }

void segmentCoverage(std::vector<float>& cov, int W, int H, float x0, float y0, float x1, float y1,
                     float hw) {
  int bx0 = std::max(0, int(std::floor(std::min(x0, x1) - hw - 1)));
  int bx1 = std::min(W - 1, int(std::ceil(std::max(x0, x1) + hw + 1)));
  int by0 = std::max(0, int(std::floor(std::min(y0, y1) - hw - 1)));
  int by1 = std::min(H - 1, int(std::ceil(std::max(y0, y1) + hw + 1)));
  float dx = x1 - x0, dy = y1 - y0, len2 = dx * dx + dy * dy;
  for (int y = by0; y <= by1; ++y)
    for (int x = bx0; x <= bx1; ++x) {
      float px = x + 0.5f - x0, py = y + 0.5f - y0;
      float t = len2 > 0 ? std::min(1.0f, std::max(0.0f, (px * dx + py * dy) / len2)) : 0.0f;
      float ex = px - t * dx, ey = py - t * dy;
      float c = coverage(std::sqrt(ex * ex + ey * ey), hw);
      float& slot = cov[size_t(y) * size_t(W) + size_t(x)];
      slot = std::max(slot, c);
    }
}

void blend(Image& img, const std::vector<float>& cov, Rgb c) {
  for (size_t i = 0; i < cov.size(); ++i) {
    float a = cov[i];
    if (a <= 0) continue;
    uint8_t* p = &img.rgb[i * 3];
    p[0] = uint8_t(std::lround(p[0] + (c.r - p[0]) * a));
    p[1] = uint8_t(std::lround(p[1] + (c.g - p[1]) * a));
    p[2] = uint8_t(std::lround(p[2] + (c.b - p[2]) * a));
  }
}

bool drawable(double x, double y, bool logY) {
  return std::isfinite(x) && std::isfinite(y) && (!logY || y > 0);
}

// The chart, with the y range stretched upwards by `headroom` times its span (in
// plotted units) above the data. `hiddenTotal`: how much line the legend covers (summed
// coverage); `legendShare`: the share of the plot area's height the legend needs.
Image render(const std::vector<PlotSeries>& series, const PlotOptions& opt, double headroom, double& hiddenTotal,
             double& legendShare) {
  hiddenTotal = 0;
  legendShare = 0;

  // Scale and data ranges.
  bool anyPositive = false;
  double ylo = INFINITY, yhi = -INFINITY;
  for (const auto& s : series)
    for (size_t i = 0; i < s.y.size(); ++i)
      if (drawable(s.x[i], s.y[i], false) && s.y[i] > 0) {
        anyPositive = true;
        ylo = std::min(ylo, s.y[i]);
        yhi = std::max(yhi, s.y[i]);
      }
  bool logY = opt.yScale == AxisScale::log ||
              (opt.yScale == AxisScale::automatic && anyPositive && yhi / ylo > 50);
  if (opt.yScale == AxisScale::log && !anyPositive) logY = false;
  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  for (const auto& s : series)
    for (size_t i = 0; i < s.y.size(); ++i)
      if (drawable(s.x[i], s.y[i], logY)) {
        xmin = std::min(xmin, s.x[i]);
        xmax = std::max(xmax, s.x[i]);
        ymin = std::min(ymin, s.y[i]);
        ymax = std::max(ymax, s.y[i]);
      }
  const bool noData = !(xmin <= xmax);
  if (noData) {
    xmin = 0;
    xmax = 1;
    ymin = logY ? 1 : 0;
    ymax = logY ? 10 : 1;
  }
  if (headroom > 0 && !noData) {
    if (logY) ymax = std::pow(10.0, std::log10(ymax) + (std::log10(ymax) - std::log10(ymin)) * headroom);
    else ymax += (ymax > ymin ? ymax - ymin : std::max(std::fabs(ymax), 1.0)) * headroom;
  }
  const Axis ax = linearAxis(xmin, xmax, 6);
  const Axis ay = logY ? logAxis(ymin, ymax) : linearAxis(ymin, ymax, 5);

  // Layout.
  const int scale = std::max(1, int(std::lround(opt.height / 360.0)));
  const Rgb ink{40, 42, 46}, grid{226, 228, 232}, frame{120, 124, 130};
  Image img(opt.width, opt.height, {255, 255, 255});
  int labelW = 0;
  for (double t : ay.ticks) labelW = std::max(labelW, textWidth(formatTick(t, logY), scale));
  const int lineH = textHeight("0", scale);
  const int left = labelW + 14 * scale, right = opt.width - 12 * scale;
  const int top = (opt.title.empty() ? 8 : 14) * scale + lineH + (opt.yLabel.empty() ? 0 : lineH + 6 * scale);
  const int bottom = opt.height - (lineH * 2 + 16 * scale);
  const int pw = right - left, ph = bottom - top;
  auto px = [&](double x) { return float(left + (x - ax.lo) / (ax.hi - ax.lo) * pw); };
  auto py = [&](double y) { return float(bottom - (ay.map(y) - ay.lo) / (ay.hi - ay.lo) * ph); };
  auto pyPlotted = [&](double v) { return float(bottom - (v - ay.lo) / (ay.hi - ay.lo) * ph); };

  // Grid, ticks and labels.
  for (double t : ax.ticks) {
    int x = int(std::lround(px(t)));
    fillRect(img, x, top, 1, ph, grid);
    fillRect(img, x, bottom, 1, 4 * scale, frame);
    std::string s = formatTick(t, false);
    drawText(img, x - textWidth(s, scale) / 2, bottom + 6 * scale, s, ink, scale);
  }
  for (double t : ay.ticks) {
    int y = int(std::lround(pyPlotted(t)));
    fillRect(img, left, y, pw, 1, grid);
    fillRect(img, left - 4 * scale, y, 4 * scale, 1, frame);
    std::string s = formatTick(t, logY);
    drawText(img, left - 6 * scale - textWidth(s, scale), y - lineH / 2, s, ink, scale);
  }
  fillRect(img, left, top, 1, ph + 1, frame);
  fillRect(img, left, bottom, pw + 1, 1, frame);
  fillRect(img, left, top, pw + 1, 1, grid);
  fillRect(img, right, top, 1, ph + 1, grid);
  if (!opt.title.empty())
    drawText(img, (opt.width - textWidth(opt.title, scale)) / 2, 6 * scale, opt.title, ink, scale);
  if (!opt.xLabel.empty())
    drawText(img, left + (pw - textWidth(opt.xLabel, scale)) / 2, bottom + 10 * scale + lineH,
             opt.xLabel, ink, scale);
  if (!opt.yLabel.empty())
    drawText(img, 4 * scale, top - lineH - 6 * scale, opt.yLabel + (logY ? " (log)" : ""), ink, scale);
  else if (logY)
    drawText(img, 4 * scale, top - lineH - 4 * scale, "(log scale)", ink, scale);

  if (noData) {
    drawText(img, left + (pw - textWidth("no data", scale * 2)) / 2, top + ph / 2, "no data", ink,
             scale * 2);
    return img;
  }

  // Lines, each series composited through its own coverage so joints do not darken.
  std::vector<float> cov(size_t(opt.width) * size_t(opt.height));
  std::vector<float> inked(cov.size(), 0.0f);  // every line's coverage, for the legend's place
  const float hw = 0.9f * scale;
  for (size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& s = series[k];
    std::fill(cov.begin(), cov.end(), 0.0f);
    bool have = false;
    float lx = 0, ly = 0;
    size_t count = 0;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!drawable(s.x[i], s.y[i], logY)) {
        have = false;
        continue;
      }
      float x = px(s.x[i]), y = py(s.y[i]);
      if (have)
        segmentCoverage(cov, opt.width, opt.height, lx, ly, x, y, hw);
      else
        segmentCoverage(cov, opt.width, opt.height, x, y, x, y, hw);  // isolated points show
      lx = x;
      ly = y;
      have = true;
      ++count;
    }
    if (count) blend(img, cov, kSeriesColours[k % 10]);
    for (size_t i = 0; i < cov.size(); ++i) inked[i] = std::max(inked[i], cov[i]);
  }

  // Legend in the corner of the plot area that hides the least of the lines (the top
  // right on a tie).
  if (!series.empty()) {
    int lw = 0;
    std::vector<std::string> names;
    std::vector<bool> shown;
    for (const auto& s : series) {
      bool any = false;
      for (size_t i = 0; i < s.x.size() && !any; ++i) any = drawable(s.x[i], s.y[i], logY);
      shown.push_back(any);
      names.push_back(any ? s.name : s.name + " (not shown)");
      lw = std::max(lw, textWidth(names.back(), scale));
    }
    const int rowH = lineH + 6 * scale, sw = 14 * scale;
    const int boxW = lw + sw + 16 * scale, boxH = int(series.size()) * rowH + 6 * scale;
    const int corners[4][2] = {{right - boxW - 8 * scale, top + 8 * scale},
                               {left + 8 * scale, top + 8 * scale},
                               {right - boxW - 8 * scale, bottom - boxH - 8 * scale},
                               {left + 8 * scale, bottom - boxH - 8 * scale}};
    int bx = corners[0][0], by = corners[0][1];
    double least = std::numeric_limits<double>::infinity();
    for (const auto& c : corners) {
      double hidden = 0;
      for (int y = std::max(0, c[1]); y < std::min(opt.height, c[1] + boxH); ++y)
        for (int x = std::max(0, c[0]); x < std::min(opt.width, c[0] + boxW); ++x)
          hidden += inked[size_t(y) * size_t(opt.width) + size_t(x)];
      if (hidden < least - 1e-6) least = hidden, bx = c[0], by = c[1];
    }
    hiddenTotal = least;
    legendShare = double(boxH + 16 * scale) / ph;
    fillRect(img, bx, by, boxW, boxH, frame);
    fillRect(img, bx + 1, by + 1, boxW - 2, boxH - 2, {255, 255, 255});
    for (size_t k = 0; k < series.size(); ++k) {
      int y = by + 6 * scale + int(k) * rowH;
      if (shown[k]) fillRect(img, bx + 6 * scale, y + lineH / 2 - scale, sw, 2 * scale, kSeriesColours[k % 10]);
      drawText(img, bx + 10 * scale + sw, y, names[k], ink, scale);
    }
  }
  return img;
}

}  // namespace

Image plotLines(const std::vector<PlotSeries>& series, const PlotOptions& opt) {
  if (opt.width < 200 || opt.height < 200 || opt.width > 8192 || opt.height > 8192)
    throw InputError("plot", "size must be 200..8192 pixels");
  for (const auto& s : series)
    if (s.x.size() != s.y.size())
      throw InputError("plot: series '" + s.name + "'", "x and y differ in length");
  double hidden = 0, share = 0;
  Image img = render(series, opt, 0, hidden, share);
  // No corner is free: make room above the data for the legend (while it leaves the
  // lines most of the height).
  if (hidden > 0 && share > 0 && share < 0.6) img = render(series, opt, share / (1 - share), hidden, share);
  return img;
}

void writeLinePlot(const std::string& pngPath, const std::vector<PlotSeries>& series,
                   const PlotOptions& options) {
  writePng(pngPath, plotLines(series, options));
}

void plotMetricsLog(const std::string& jsonlPath, const std::string& pngPath, PlotOptions options,
                    const std::vector<std::string>& skipFields) {
  const std::string text = readFile(jsonlPath);
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) lines.push_back(line);
  }
  size_t last = lines.size();
  while (last > 0 && lines[last - 1].find_first_not_of(" \t\r") == std::string::npos) --last;

  std::vector<PlotSeries> series;
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < last; ++i) {
    const std::string& line = lines[i];
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = jsonlPath + ":" + std::to_string(i + 1);
    nlohmann::ordered_json rec = nlohmann::ordered_json::parse(line, nullptr, false);
    if (rec.is_discarded()) {
      if (i + 1 == last) break;  // still being written
      throw InputError(where, "not valid JSON");
    }
    if (!rec.is_object()) throw InputError(where, "expected a JSON object per line");
    auto step = rec.find("step");
    if (step == rec.end() || !step->is_number()) continue;
    const double x = step->get<double>();
    for (auto it = rec.begin(); it != rec.end(); ++it) {
      if (it.key() == "step" || !it.value().is_number() ||
          std::find(skipFields.begin(), skipFields.end(), it.key()) != skipFields.end())
        continue;
      auto found = index.find(it.key());
      if (found == index.end()) {
        found = index.emplace(it.key(), series.size()).first;
        series.push_back({it.key(), {}, {}});
      }
      series[found->second].x.push_back(x);
      series[found->second].y.push_back(it.value().get<double>());
    }
  }
  if (series.empty())
    throw InputError(jsonlPath, "no record with a numeric 'step' and another numeric field");
  if (options.title.empty()) options.title = std::filesystem::path(jsonlPath).filename().string();
  writeLinePlot(pngPath, series, options);
}

}  // namespace trj
