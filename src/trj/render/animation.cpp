#include "trj/render/animation.hpp"

#include <algorithm>
#include <cmath>

#include "trj/core/error.hpp"
#include "trj/render/text.hpp"

namespace trj {

namespace {
// 1, 2.5 or 5 times a power of ten, at most v.
double niceStepBelow(double v) {
  if (!(v > 0)) return 1;
  double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {5.0, 2.5, 1.0})
    if (m * p <= v) return m * p;
  return p;
}

std::string panelName(const AnimatedMesh& p, size_t i) {
  return p.label.empty() ? "render: panel " + std::to_string(i) : "render: panel '" + p.label + "'";
}
}  // namespace

Rgb panelColour(int i) {
  // Eight, so that the main job's ground truth and six methods all differ.
  static const Rgb kColours[8] = {{112, 154, 209}, {232, 142, 82},  {118, 184, 116}, {204, 112, 152},
                                  {158, 138, 212}, {212, 188, 88},  {84, 178, 176},  {166, 124, 96}};
  return kColours[((i % 8) + 8) % 8];
}

AnimationRenderer::AnimationRenderer(std::vector<AnimatedMesh> panels, AnimationStyle style)
    : panels_(std::move(panels)), style_(style) {
  if (panels_.empty()) throw InputError("render", "no meshes to render");
  if (style_.width < 16 || style_.height < 16 || style_.width > 8192 || style_.height > 8192)
    throw InputError("render", "panel size must be 16..8192 pixels, got " +
                                   std::to_string(style_.width) + "x" + std::to_string(style_.height));
  if (style_.scene.supersample < 1 || style_.scene.supersample > 4)
    throw InputError("render", "supersample must be 1..4");
  std::vector<Eigen::AlignedBox3d> boxes;
  for (size_t i = 0; i < panels_.size(); ++i) {
    const AnimatedMesh& p = panels_[i];
    const std::string where = panelName(p, i);
    if (p.frames.empty()) throw InputError(where, "has no frames");
    const Eigen::Index nv = p.frames.front().rows();
    if (nv == 0) throw InputError(where, "has no vertices");
    if (p.F.rows() == 0) throw InputError(where, "has no faces");
    if (p.F.minCoeff() < 0 || p.F.maxCoeff() >= nv)
      throw InputError(where, "a face index is outside the " + std::to_string(nv) + " vertices");
    Eigen::AlignedBox3d box;
    for (size_t t = 0; t < p.frames.size(); ++t) {
      const Vertices& V = p.frames[t];
      if (V.rows() != nv)
        throw InputError(where, "frame " + std::to_string(t) + " has " + std::to_string(V.rows()) +
                                    " vertices, frame 0 has " + std::to_string(nv));
      if (!V.allFinite())
        throw InputError(where, "frame " + std::to_string(t) + " has a non-finite coordinate");
      box.extend(Eigen::Vector3d(V.colwise().minCoeff().transpose()));
      box.extend(Eigen::Vector3d(V.colwise().maxCoeff().transpose()));
    }
    boxes.push_back(box);
    numFrames_ = std::max(numFrames_, int(p.frames.size()));
  }
  // The cameras frame each motion's box with a strip of floor below it: the box is
  // extended downwards by kFloor of its largest side when there is a ground plane.
  constexpr double kFloor = 0.15;
  auto framed = [&](const Eigen::AlignedBox3d& box) {
    Eigen::AlignedBox3d b = box;
    if (style_.scene.ground) b.min().y() -= kFloor * box.sizes().maxCoeff();
    return b;
  };
  const double aspect = double(style_.width) / style_.height;
  double distance = 0;
  for (const auto& box : boxes) distance = std::max(distance, fitDistance(framed(box), aspect, style_.view));
  for (const auto& box : boxes) {
    cameras_.push_back(cameraAt(framed(box).center(), distance, style_.view));
    Eigen::Vector3d size = box.sizes();
    GroundPlane g;
    g.height = box.min().y();
    g.centre = {box.center().x(), box.center().z()};
    double extent = std::max({size.x(), size.y(), size.z()});
    g.radius = std::max(1.5 * std::max(0.5 * std::hypot(size.x(), size.z()), size.y()), 1e-3);
    g.cell = niceStepBelow(std::max(extent, 1e-3) / 6);
    grounds_.push_back(g);
  }
}

void AnimationRenderer::render(int t, SceneRenderer& scratch, Image& out) const {
  if (t < 0 || t >= numFrames_)
    throw InputError("render", "frame " + std::to_string(t) + " is outside 0.." +
                                   std::to_string(numFrames_ - 1));
  const int w = style_.width, h = style_.height;
  out.resize(width(), height());
  std::vector<MeshInstance> one(1);
  for (size_t p = 0; p < panels_.size(); ++p) {
    const AnimatedMesh& panel = panels_[p];
    one[0].V = &panel.frames[size_t(std::min<int>(t, int(panel.frames.size()) - 1))];
    one[0].F = &panel.F;
    one[0].colour = panel.colour ? *panel.colour : panelColour(int(p));
    scratch.render(cameras_[p], one, &grounds_[p], style_.scene, out, int(p) * w, 0, w, h);
  }
  const int scale = style_.textScale > 0 ? style_.textScale : std::max(1, h / 256);
  for (size_t p = 1; p < panels_.size(); ++p) fillRect(out, int(p) * w - scale, 0, 2 * scale, h, {255, 255, 255});
  const Rgb ink{40, 42, 46}, paper{255, 255, 255};
  if (style_.labels)
    for (size_t p = 0; p < panels_.size(); ++p)
      if (!panels_[p].label.empty())
        drawLabel(out, int(p) * w + 6 * scale, 6 * scale, panels_[p].label, ink, paper, scale,
                  2 * scale);
  if (style_.frameNumbers) {
    std::string s = "frame " + std::to_string(t);
    int tw = textWidth(s, scale) + 4 * scale, th = textHeight(s, scale) + 4 * scale;
    drawLabel(out, width() - tw - 6 * scale, h - th - 6 * scale, s, ink, paper, scale, 2 * scale);
  }
}

Image AnimationRenderer::render(int t) const {
  SceneRenderer scratch;
  Image out;
  render(t, scratch, out);
  return out;
}

Image contactSheet(const std::vector<Image>& tiles, const std::vector<std::string>& captions,
                   int maxWidth) {
  if (tiles.empty()) throw InputError("contact sheet", "no frames");
  if (!captions.empty() && captions.size() != tiles.size())
    throw InputError("contact sheet", "captions must be empty or one per frame");
  const int tw = tiles.front().width, th = tiles.front().height;
  for (const Image& t : tiles)
    if (t.width != tw || t.height != th || t.empty())
      throw InputError("contact sheet", "frames must all have the same, non-zero size");
  const int n = int(tiles.size()), gap = 4;
  int cols = 1;
  double best = 1e300;
  for (int c = 1; c <= n; ++c) {
    int rows = (n + c - 1) / c;
    double score = std::fabs(std::log(double(c) * tw / (double(rows) * th)));
    if (score < best - 1e-12) {
      best = score;
      cols = c;
    }
  }
  const int rows = (n + cols - 1) / cols;
  int w = tw, h = th;
  if (cols * tw + (cols + 1) * gap > maxWidth) {
    double s = double(std::max(cols, maxWidth - (cols + 1) * gap)) / (double(cols) * tw);
    w = std::max(1, int(std::floor(tw * s)));
    h = std::max(1, int(std::lround(th * double(w) / tw)));
  }
  Image sheet(cols * w + (cols + 1) * gap, rows * h + (rows + 1) * gap, {255, 255, 255});
  for (int i = 0; i < n; ++i) {
    int x = gap + (i % cols) * (w + gap), y = gap + (i / cols) * (h + gap);
    if (w == tw && h == th)
      blit(sheet, tiles[size_t(i)], x, y);
    else
      blit(sheet, resizeImage(tiles[size_t(i)], w, h), x, y);
    if (!captions.empty() && !captions[size_t(i)].empty())
      drawLabel(sheet, x + 4, y + h - textHeight(captions[size_t(i)]) - 10, captions[size_t(i)],
                {40, 42, 46}, {255, 255, 255});
  }
  return sheet;
}

std::vector<int> evenlySpacedFrames(int numFrames, int count) {
  std::vector<int> out;
  if (numFrames <= 0 || count <= 0) return out;
  if (count >= numFrames) {
    for (int i = 0; i < numFrames; ++i) out.push_back(i);
    return out;
  }
  if (count == 1) return {(numFrames - 1) / 2};
  for (int i = 0; i < count; ++i) {
    int f = int(std::lround(double(i) * (numFrames - 1) / (count - 1)));
    if (out.empty() || f != out.back()) out.push_back(f);
  }
  return out;
}

}  // namespace trj
