// The preview renderer, checked on pixels: silhouette areas against analytic
// projections, depth order independent of draw order (and perspective-correct depth
// at an intersection), the ground plane and its shadow, cameras fitted over a whole
// motion with one scale for all panels, the preview files, and the line plots.
#include <gtest/gtest.h>
#include <stb/stb_image.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>

#include "support/environment.hpp"
#include "support/meshes.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"
#include "trj/render/animation.hpp"
#include "trj/render/camera.hpp"
#include "trj/render/plot.hpp"
#include "trj/render/preview.hpp"
#include "trj/render/scene_renderer.hpp"
#include "trj/render/sources.hpp"
#include "trj/render/text.hpp"

using namespace trj;
using namespace trj::test;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Axis-aligned box [lo, hi] as 12 outward-facing triangles.
Mesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << (i & 1 ? hi.x() : lo.x()), (i & 2 ? hi.y() : lo.y()), (i & 4 ? hi.z() : lo.z());
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3,  // z = lo
      4, 5, 6, 5, 7, 6,     // z = hi
      0, 1, 4, 1, 5, 4,     // y = lo
      2, 6, 3, 3, 6, 7,     // y = hi
      0, 4, 2, 2, 4, 6,     // x = lo
      1, 3, 5, 3, 7, 5;     // x = hi
  return m;
}

// A rectangle in the plane z = `z`, facing +z.
Mesh quad(double x0, double x1, double y0, double y1, double z) {
  Mesh m;
  m.V.resize(4, 3);
  m.V << x0, y0, z, x1, y0, z, x1, y1, z, x0, y1, z;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  return m;
}

Camera frontCamera(double distance, double fov) {
  Camera c;
  c.eye = {0, 0, distance};
  c.target = {0, 0, 0};
  c.fovYDegrees = fov;
  return c;
}

SceneStyle plainStyle(int ss = 1) {
  SceneStyle s;
  s.supersample = ss;
  s.ground = false;
  s.shadow = false;
  return s;
}

int countDiffering(const Image& a, const Image& b) {
  int n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) n += a.at(x, y) != b.at(x, y);
  return n;
}

int countIf(const Image& img, const std::function<bool(Rgb)>& pred, int y0 = 0, int y1 = -1) {
  if (y1 < 0) y1 = img.height;
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = 0; x < img.width; ++x) n += pred(img.at(x, y));
  return n;
}

Image renderScene(const Camera& cam, const std::vector<const Mesh*>& meshes,
                  const std::vector<Rgb>& colours, int w, int h, const SceneStyle& style,
                  SceneRenderer& r) {
  std::vector<MeshInstance> inst;
  for (size_t i = 0; i < meshes.size(); ++i) inst.push_back({&meshes[i]->V, &meshes[i]->F, colours[i]});
  Image img(w, h);
  r.render(cam, inst, nullptr, style, img, 0, 0, w, h);
  return img;
}

AnimatedMesh animated(const Mesh& m, int frames, const std::function<void(Vertices&, int)>& move = {}) {
  AnimatedMesh a;
  a.F = m.F;
  for (int t = 0; t < frames; ++t) {
    Vertices V = m.V;
    if (move) move(V, t);
    a.frames.push_back(V);
  }
  return a;
}

}  // namespace

// ---- camera ---------------------------------------------------------------------

TEST(Camera, ProjectionAndRaysAgree) {
  Camera cam;
  cam.eye = {1, 2, 5};
  cam.target = {0, 0.5, 0};
  cam.fovYDegrees = 40;
  CameraProjection p(cam, 320, 200);
  double px, py, key;
  p.viewToPixel(p.toView(cam.target), px, py, key);
  EXPECT_NEAR(px, 160, 1e-9);
  EXPECT_NEAR(py, 100, 1e-9);
  EXPECT_NEAR(key, 1.0 / (cam.target - cam.eye).norm(), 1e-12);
  EXPECT_NEAR(p.focalPixels(), 100 / std::tan(20 * kPi / 180), 1e-9);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 50; ++k) {
    Eigen::Vector3d q(u(rng), u(rng), u(rng));
    p.viewToPixel(p.toView(q), px, py, key);
    Eigen::Vector3d o, d;
    p.pixelRay(px, py, o, d);
    EXPECT_NEAR(d.norm(), 1, 1e-12);
    EXPECT_LT((q - o - d * d.dot(q - o)).norm(), 1e-9);  // q lies on the ray
  }
  // Behind the camera: NaN key.
  p.viewToPixel(p.toView(cam.eye + (cam.eye - cam.target)), px, py, key);
  EXPECT_TRUE(std::isnan(key));
  Camera bad = cam;
  bad.target = bad.eye;
  EXPECT_THROW(CameraProjection(bad, 10, 10), InputError);
  bad = cam;
  bad.up = cam.target - cam.eye;
  EXPECT_THROW(CameraProjection(bad, 10, 10), InputError);
}

TEST(Camera, FitSeesEveryCornerAndIsTight) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-2, 2), s(0.1, 3);
  for (int k = 0; k < 40; ++k) {
    Eigen::Vector3d lo(u(rng), u(rng), u(rng));
    Eigen::AlignedBox3d b(lo, lo + Eigen::Vector3d(s(rng), s(rng), s(rng)));
    ViewAngles view;
    view.azimuthDegrees = 360 * (k / 40.0);
    view.elevationDegrees = -30 + 2 * k;
    view.margin = 1.1;
    const int W = 300, H = 200;
    Camera cam = fitCamera(b, double(W) / H, view);
    CameraProjection p(cam, W, H);
    double worst = 0;  // largest corner offset from the centre, as a fraction of the half size
    for (int c = 0; c < 8; ++c) {
      double px, py, key;
      p.viewToPixel(p.toView(b.corner(Eigen::AlignedBox3d::CornerType(c))), px, py, key);
      ASSERT_FALSE(std::isnan(key));
      worst = std::max({worst, std::fabs(px - W / 2.0) / (W / 2.0), std::fabs(py - H / 2.0) / (H / 2.0)});
    }
    EXPECT_LE(worst, 1.0);
    EXPECT_GT(worst, 0.8);  // a margin of 1.1 leaves no more than a thin border
  }
  EXPECT_THROW(fitCamera(Eigen::AlignedBox3d(), 1, ViewAngles{}), InputError);
}

// ---- rasterization --------------------------------------------------------------

TEST(Render, SilhouetteAreaMatchesPerspectiveProjection) {
  // A 1 x 1 square at distance 4: its image is a square of side focal / 4 pixels.
  const int W = 256, H = 256;
  Camera cam = frontCamera(4, 30);
  const double focal = (H / 2.0) / std::tan(15 * kPi / 180);
  const double expected = std::pow(focal / 4, 2);
  Mesh sq = quad(-0.5, 0.5, -0.5, 0.5, 0);
  SceneRenderer r;
  Image empty = renderScene(cam, {}, {}, W, H, plainStyle(), r);
  Image img = renderScene(cam, {&sq}, {{220, 60, 60}}, W, H, plainStyle(), r);
  EXPECT_NEAR(countDiffering(img, empty), expected, 0.02 * expected);

  // Supersampled: the coverage in the visibility buffer, in output pixels.
  Mesh off = quad(-0.31, 0.47, -0.52, 0.13, 0);  // edges at no special pixel positions
  renderScene(cam, {&off}, {{220, 60, 60}}, W, H, plainStyle(4), r);
  int covered = 0;
  for (int32_t id : r.visibility().id) covered += id >= 0;
  const double want = 0.78 * 0.65 * focal * focal / 16;
  EXPECT_NEAR(covered / 16.0, want, 0.01 * want);
}

TEST(Render, SilhouetteAreaMatchesOrthographicProjectionOfACube) {
  // The orthographic shadow of a unit cube along unit direction d has area |dx|+|dy|+|dz|.
  const int W = 240, H = 240;
  Mesh cube = box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  SceneRenderer r;
  for (Eigen::Vector3d d : {Eigen::Vector3d(1, 0.7, 0.4), Eigen::Vector3d(0.2, 1, -0.5), Eigen::Vector3d(0, 0, 1)}) {
    d.normalize();
    Camera cam;
    cam.orthographic = true;
    cam.orthoHalfHeight = 1.2;
    cam.target = {0, 0, 0};
    cam.eye = 5 * d;
    cam.up = std::fabs(d.y()) > 0.9 ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(0, 1, 0);
    const double focal = (H / 2.0) / cam.orthoHalfHeight;
    const double expected = (std::fabs(d.x()) + std::fabs(d.y()) + std::fabs(d.z())) * focal * focal;
    Image empty = renderScene(cam, {}, {}, W, H, plainStyle(), r);
    Image img = renderScene(cam, {&cube}, {{60, 60, 220}}, W, H, plainStyle(), r);
    EXPECT_NEAR(countDiffering(img, empty), expected, 0.02 * expected) << d.transpose();
  }
}

TEST(Render, NearerSurfaceWinsRegardlessOfDrawOrder) {
  const int W = 200, H = 200;
  Camera cam = frontCamera(4, 30);
  Mesh nearQ = quad(-0.6, 0.3, -0.4, 0.4, 0.0), farQ = quad(-0.3, 0.6, -0.4, 0.4, -0.5);
  const Rgb red{230, 40, 40}, blue{40, 40, 230};
  SceneRenderer r;
  Image a = renderScene(cam, {&nearQ, &farQ}, {red, blue}, W, H, plainStyle(), r);
  Image b = renderScene(cam, {&farQ, &nearQ}, {blue, red}, W, H, plainStyle(), r);
  EXPECT_EQ(a.rgb, b.rgb);  // the same picture whichever is drawn first
  CameraProjection p(cam, W, H);
  auto pixelOf = [&](double x, double y, double z) {
    double px, py, key;
    p.viewToPixel(p.toView({x, y, z}), px, py, key);
    return std::make_pair(int(px), int(py));
  };
  for (const Image* img : {&a, &b}) {
    auto [ox, oy] = pixelOf(0, 0, 0);  // in the overlap
    Rgb c = img->at(ox, oy);
    EXPECT_GT(c.r, c.b + 50) << "the near (red) quad must win in the overlap";
    auto [bx, by] = pixelOf(0.55, 0, -0.5);  // only the far quad
    Rgb d = img->at(bx, by);
    EXPECT_GT(d.b, d.r + 50);
  }
  // The visibility buffer agrees: overlap samples belong to the near quad.
  renderScene(cam, {&farQ, &nearQ}, {blue, red}, W, H, plainStyle(), r);
  auto [ox, oy] = pixelOf(0, 0, 0);
  int mesh = -1, face = -1;
  ASSERT_TRUE(r.decodeId(r.visibility().id[size_t(oy) * W + size_t(ox)], mesh, face));
  EXPECT_EQ(mesh, 1);
}

TEST(Render, DepthIsPerspectiveCorrectAtAnIntersection) {
  // A frontal quad (z = 0) and a slanted one (z = x) cross along x = 0, which projects
  // to the centre column. Interpolating depth linearly in screen space would move the
  // crossing by about 57 pixels here; interpolating 1 / depth keeps it exact.
  const int W = 256, H = 256;
  Camera cam = frontCamera(4, 30);
  Mesh frontal = quad(-1, 1, -0.3, 0.3, 0);
  Mesh slanted;
  slanted.V.resize(4, 3);
  slanted.V << -1, -0.3, -1, 1.5, -0.3, 1.5, 1.5, 0.3, 1.5, -1, 0.3, -1;
  slanted.F.resize(2, 3);
  slanted.F << 0, 1, 2, 0, 2, 3;
  const Rgb red{230, 40, 40}, blue{40, 40, 230};
  SceneRenderer r;
  Image img = renderScene(cam, {&frontal, &slanted}, {red, blue}, W, H, plainStyle(), r);
  for (int y : {H / 2 - 10, H / 2, H / 2 + 10}) {
    int firstBlue = -1;
    for (int x = 0; x < W; ++x) {
      Rgb c = img.at(x, y);
      if (c.b > c.r + 50) {
        firstBlue = x;
        break;
      }
    }
    EXPECT_NEAR(firstBlue, W / 2, 1.0) << "row " << y;
  }
}

TEST(Render, ShadingIsSmoothOnASphere) {
  // Per-pixel normals: neighbouring pixels on a coarse sphere differ only slightly.
  Mesh s = icosphere(2);
  SceneRenderer r;
  Image img = renderScene(frontCamera(4, 30), {&s}, {{200, 200, 200}}, 200, 200, plainStyle(2), r);
  int worst = 0;
  for (int y = 80; y < 120; ++y)
    for (int x = 80; x < 120; ++x) worst = std::max(worst, std::abs(int(img.at(x + 1, y).g) - int(img.at(x, y).g)));
  EXPECT_LE(worst, 6);
  std::vector<Eigen::Vector3f> N;
  vertexNormals(s.V, s.F, N);
  for (int i = 0; i < s.numVertices(); ++i)
    EXPECT_GT(N[size_t(i)].dot(s.V.row(i).transpose().cast<float>()), 0.99f);  // outward, unit
}

TEST(Render, BadInputIsRejected) {
  Mesh sq = quad(0, 1, 0, 1, 0);
  sq.F(0, 2) = 7;
  SceneRenderer r;
  Image img(10, 10);
  std::vector<MeshInstance> inst{{&sq.V, &sq.F, {1, 2, 3}}};
  EXPECT_THROW(r.render(frontCamera(3, 30), inst, nullptr, plainStyle(), img, 0, 0, 10, 10), InputError);
  SceneStyle s = plainStyle();
  s.supersample = 9;
  EXPECT_THROW(r.render(frontCamera(3, 30), {}, nullptr, s, img, 0, 0, 10, 10), InputError);
  // A NaN vertex is not drawn and does not crash.
  Mesh n = quad(0, 1, 0, 1, 0);
  n.V(2, 0) = std::nan("");
  std::vector<MeshInstance> inst2{{&n.V, &n.F, {1, 2, 3}}};
  EXPECT_NO_THROW(r.render(frontCamera(3, 30), inst2, nullptr, plainStyle(), img, 0, 0, 10, 10));
}

// ---- ground plane, animation, panels ---------------------------------------------

TEST(Render, GroundPlaneWithCheckerAndShadowBelowTheObject) {
  Mesh cube = box({-0.3, 0.0, -0.3}, {0.3, 1.0, 0.3});
  AnimationStyle st;
  st.width = st.height = 200;
  st.scene.supersample = 1;
  st.frameNumbers = false;
  AnimationRenderer withGround({animated(cube, 2)}, st);
  SceneRenderer scratch;
  Image img;
  withGround.render(0, scratch, img);
  // The lowest sample of the object.
  int lowest = -1, col = -1;
  const auto& vis = scratch.visibility();
  for (int y = 0; y < vis.height; ++y)
    for (int x = 0; x < vis.width; ++x)
      if (vis.id[size_t(y) * vis.width + size_t(x)] >= 0 && y > lowest) {
        lowest = y;
        col = x;
      }
  ASSERT_GT(lowest, 0);
  ASSERT_LT(lowest, img.height - 20);
  const SceneStyle& sc = st.scene;
  auto isLight = [&](Rgb c) { return c == sc.groundLight; };
  auto isDark = [&](Rgb c) { return c == sc.groundDark; };
  // Below the object both checker colours are present, in quantity.
  const int below = (img.height - lowest - 1) * img.width;
  EXPECT_GT(countIf(img, isLight, lowest + 1), below / 10);
  EXPECT_GT(countIf(img, isDark, lowest + 1), below / 10);
  // The pattern alternates: along the bottom row the colour changes several times.
  int changes = 0;
  for (int x = 1; x < img.width; ++x) changes += img.at(x, img.height - 1) != img.at(x - 1, img.height - 1);
  EXPECT_GE(changes, 4);
  // Right under the object's foot, a soft shadow: grey pixels darker than the dark squares.
  // (Samples are pixels at supersample 1, so the visibility buffer tells mesh pixels.)
  auto shadowedCount = [&](const Image& im, const VisibilityBuffer& v, int x0, int x1, int y0, int y1) {
    int n = 0;
    for (int y = std::max(0, y0); y < std::min(im.height, y1); ++y)
      for (int x = std::max(0, x0); x < std::min(im.width, x1); ++x) {
        Rgb c = im.at(x, y);
        n += v.id[size_t(y) * v.width + size_t(x)] < 0 && std::abs(c.r - c.g) < 10 &&
             std::abs(c.g - c.b) < 12 && c.g < sc.groundDark.g * 0.9;
      }
    return n;
  };
  EXPECT_GT(shadowedCount(img, vis, col - 60, col + 60, lowest - 25, lowest + 25), 50);

  // Without the ground, the same rows hold no checker colour and no shadow at all.
  st.scene.ground = false;
  Image bare;
  AnimationRenderer({animated(cube, 2)}, st).render(0, scratch, bare);
  EXPECT_EQ(countIf(bare, isLight, lowest + 1), 0);
  EXPECT_EQ(countIf(bare, isDark, lowest + 1), 0);
  EXPECT_EQ(shadowedCount(bare, scratch.visibility(), 0, bare.width, 0, bare.height), 0);
}

TEST(Render, CameraFittedOverTheWholeMotionKeepsEveryFrameInView) {
  Mesh cube = box({-0.2, 0, -0.2}, {0.2, 0.5, 0.2});
  AnimatedMesh a = animated(cube, 20, [](Vertices& V, int t) {
    V.col(0).array() += 0.15 * t;  // walks 3 m along x
    V.col(1).array() += 0.3 * std::sin(0.5 * t);
  });
  AnimationStyle st;
  st.width = 160;
  st.height = 120;
  AnimationRenderer r({a}, st);
  SceneRenderer scratch;
  Image img;
  Eigen::Vector3d eye0 = r.camera(0).eye;
  for (int t = 0; t < r.numFrames(); ++t) {
    r.render(t, scratch, img);
    const auto& vis = scratch.visibility();
    int inside = 0, border = 0;
    for (int y = 0; y < vis.height; ++y)
      for (int x = 0; x < vis.width; ++x) {
        bool hit = vis.id[size_t(y) * vis.width + size_t(x)] >= 0;
        inside += hit;
        border += hit && (x == 0 || y == 0 || x == vis.width - 1 || y == vis.height - 1);
      }
    EXPECT_GT(inside, 100) << "frame " << t;
    EXPECT_EQ(border, 0) << "frame " << t;
  }
  EXPECT_EQ(r.camera(0).eye, eye0);
  double lowest = 0;
  for (int t = 0; t < 20; ++t) lowest = std::min(lowest, 0.3 * std::sin(0.5 * t));
  EXPECT_DOUBLE_EQ(r.ground(0).height, lowest);  // the ground is at the motion's lowest point
}

TEST(Render, PanelsShareOneScale) {
  Mesh cube = box({-0.3, 0, -0.3}, {0.3, 1, 0.3});
  AnimatedMesh a = animated(cube, 3), b = animated(cube, 3, [](Vertices& V, int) {
    V.col(0).array() += 10;
    V.col(2).array() -= 4;
  });
  AnimatedMesh big = animated(cube, 3, [](Vertices& V, int) { V *= 2; });
  a.label = "ground truth";
  b.label = "TRJ";
  a.colour = b.colour = big.colour = Rgb{230, 120, 60};
  AnimationStyle st;
  st.width = st.height = 120;
  st.labels = false;
  st.frameNumbers = false;
  AnimationRenderer r({a, b, big}, st);
  EXPECT_EQ(r.width(), 360);
  const double d0 = (r.camera(0).eye - r.camera(0).target).norm();
  for (int p = 1; p < 3; ++p) EXPECT_NEAR((r.camera(p).eye - r.camera(p).target).norm(), d0, 1e-9);
  Image img = r.render(1);
  auto panelCount = [&](int p) {
    int n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = p * 120; x < (p + 1) * 120; ++x) {
        Rgb c = img.at(x, y);
        n += std::max({c.r, c.g, c.b}) - std::min({c.r, c.g, c.b}) > 25;  // coloured: mesh, not ground or sky
      }
    return n;
  };
  const int n0 = panelCount(0), n1 = panelCount(1), n2 = panelCount(2);
  EXPECT_GT(n0, 200);
  EXPECT_NEAR(n1, n0, 0.01 * n0);  // same mesh, same size on screen
  EXPECT_GT(n2, 3 * n0);           // twice as large: about four times the area
  // Distinct default colours per panel.
  for (int i = 0; i < 8; ++i)
    for (int k = i + 1; k < 8; ++k) EXPECT_NE(panelColour(i), panelColour(k)) << i << " " << k;
  EXPECT_EQ(panelColour(8), panelColour(0));
}

TEST(Render, AnimationInputIsValidated) {
  Mesh cube = box({0, 0, 0}, {1, 1, 1});
  EXPECT_THROW(AnimationRenderer({}), InputError);
  AnimatedMesh none;
  none.F = cube.F;
  EXPECT_THROW(AnimationRenderer({none}), InputError);
  AnimatedMesh mismatch = animated(cube, 2);
  mismatch.frames[1] = Vertices::Zero(5, 3);
  mismatch.label = "NJF";
  try {
    AnimationRenderer r({mismatch});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("panel 'NJF'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("frame 1"), std::string::npos) << e.what();
  }
  AnimatedMesh nan = animated(cube, 2);
  nan.frames[1](3, 1) = std::nan("");
  EXPECT_THROW(AnimationRenderer({nan}), InputError);
  AnimatedMesh badFace = animated(cube, 1);
  badFace.F(0, 0) = 8;
  EXPECT_THROW(AnimationRenderer({badFace}), InputError);
  AnimationStyle tiny;
  tiny.width = 4;
  EXPECT_THROW(AnimationRenderer({animated(cube, 1)}, tiny), InputError);
  AnimationRenderer ok({animated(cube, 2)});
  EXPECT_THROW(ok.render(2), InputError);
  EXPECT_THROW(ok.render(-1), InputError);
}

TEST(Render, EvenlySpacedFramesAndContactSheet) {
  auto f = evenlySpacedFrames(300, 8);
  ASSERT_EQ(f.size(), 8u);
  EXPECT_EQ(f.front(), 0);
  EXPECT_EQ(f.back(), 299);
  for (size_t i = 1; i < f.size(); ++i) EXPECT_GT(f[i], f[i - 1]);
  EXPECT_EQ(evenlySpacedFrames(5, 8), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(evenlySpacedFrames(9, 1), (std::vector<int>{4}));
  EXPECT_TRUE(evenlySpacedFrames(0, 3).empty());

  std::vector<Image> tiles;
  for (int k = 0; k < 8; ++k) tiles.push_back(Image(100, 50, {uint8_t(20 * k), 0, 0}));
  Image sheet = contactSheet(tiles);
  EXPECT_EQ(sheet.width, 2 * 100 + 3 * 4);  // 2 x 4 is the squarest grid of 100 x 50 tiles
  EXPECT_EQ(sheet.height, 4 * 50 + 5 * 4);
  EXPECT_EQ(sheet.at(4 + 100 + 4 + 10, 4 + 10), (Rgb{20, 0, 0}));  // tile 1: first row, second column
  std::vector<Image> big(8, Image(1000, 1000, {9, 9, 9}));
  Image shrunk = contactSheet(big, {}, 1000);
  EXPECT_LE(shrunk.width, 1000);
  EXPECT_EQ(shrunk.at(shrunk.width / 2, shrunk.height / 2), (Rgb{9, 9, 9}));
  tiles[3] = Image(10, 10);
  EXPECT_THROW(contactSheet(tiles), InputError);
  EXPECT_THROW(contactSheet({}), InputError);
}

TEST(Render, TextStaysInsideItsBox) {
  Image img(120, 60, {255, 255, 255});
  const std::string s = "Hi 42\xc3\xa9";  // non-ASCII bytes become '?'
  drawText(img, 10, 10, s, {0, 0, 0}, 2);
  const int w = textWidth(s, 2), h = textHeight(s, 2);
  int inside = 0, outside = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (img.at(x, y) == Rgb{0, 0, 0}) (x >= 10 && x < 10 + w && y >= 10 && y < 10 + h ? inside : outside)++;
  EXPECT_GT(inside, 40);
  EXPECT_EQ(outside, 0);
  drawText(img, -50, -50, "clipped", {0, 0, 0}, 3);  // off the image: no crash
}

// ---- panel sources -------------------------------------------------------------

TEST(Sources, Pc2AndObjSequencePanels) {
  auto dir = tempDir("render-sources");
  Mesh cube = box({0, 0, 0}, {1, 1, 1});
  PointCache cache;
  for (int t = 0; t < 4; ++t) cache.frames.push_back(cube.V.array() + 0.1 * t);
  writePc2((dir / "a.pc2").string(), cache);
  AnimatedMesh p = pc2Panel(cube, "cube.obj", (dir / "a.pc2").string(), "GT");
  EXPECT_EQ(p.frames.size(), 4u);
  EXPECT_EQ(p.F, cube.F);
  EXPECT_EQ(p.label, "GT");
  EXPECT_NEAR(p.frames[3](0, 0), 0.3, 1e-6);
  Mesh other = box({0, 0, 0}, {1, 1, 1});
  other.V.conservativeResize(9, 3);
  other.V.row(8) << 2, 2, 2;
  try {
    pc2Panel(other, "other.obj", (dir / "a.pc2").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a.pc2"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("other.obj has 9 vertices"), std::string::npos) << e.what();
  }
  PointCache empty;
  writePc2((dir / "empty.pc2").string(), empty);
  EXPECT_THROW(pc2Panel(cube, "cube.obj", (dir / "empty.pc2").string()), InputError);

  // Frames f1, f2, f10: numbers sort by value, not as text.
  std::filesystem::create_directories(dir / "seq");
  for (int t : {10, 1, 2}) {
    Mesh m = cube;
    m.V.array() += t;
    writeObj((dir / "seq" / ("f" + std::to_string(t) + ".obj")).string(), m);
  }
  auto files = expandFramePattern((dir / "seq" / "f*.obj").string());
  ASSERT_EQ(files.size(), 3u);
  EXPECT_NE(files[0].find("f1.obj"), std::string::npos);
  EXPECT_NE(files[2].find("f10.obj"), std::string::npos);
  AnimatedMesh s = objSequencePanel((dir / "seq" / "f*.obj").string());
  ASSERT_EQ(s.frames.size(), 3u);
  EXPECT_DOUBLE_EQ(s.frames[0](0, 0), 1);
  EXPECT_DOUBLE_EQ(s.frames[1](0, 0), 2);
  EXPECT_DOUBLE_EQ(s.frames[2](0, 0), 10);
  EXPECT_THROW(expandFramePattern((dir / "nothing*.obj").string()), InputError);
  writeObj((dir / "seq" / "f3.obj").string(), other);  // a frame with another vertex count
  EXPECT_THROW(objSequencePanel((dir / "seq" / "f*.obj").string()), InputError);
  EXPECT_EQ(stillPanel(cube).frames.size(), 1u);
}

// ---- preview files -------------------------------------------------------------


TEST(Preview, WritesFramesSheetAndGifAndFallsBackWithoutFfmpeg) {
  auto dir = tempDir("render-preview");
  Mesh cube = box({-0.3, 0, -0.3}, {0.3, 1, 0.3});
  AnimatedMesh a = animated(cube, 12, [](Vertices& V, int t) { V.col(0).array() += 0.05 * t; });
  AnimationStyle st;
  st.width = st.height = 48;
  AnimationRenderer r({a, a}, st);
  PreviewOptions o;
  o.outDir = (dir / "out").string();
  o.every = 3;
  o.contactSheet = 4;
  o.mp4 = true;
  o.threads = 2;
  o.progress = false;
  PreviewResult res;
  {
    PathGuard guard(dir.string());  // no ffmpeg here
    res = writePreviews(r, o);
  }
  EXPECT_TRUE(res.mp4FellBackToGif);
  for (int t : {0, 3, 6, 9}) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", t);
    auto path = dir / "out" / "frames" / name;
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    // Frames from worker threads equal a plain single-threaded render.
    EXPECT_EQ(readImage(path.string()).rgb, r.render(t).rgb) << t;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "frames" / "frame_00001.png"));
  Image sheet = readImage((dir / "out" / "contact_sheet.png").string());
  EXPECT_GT(sheet.width, 96);
  const std::string gif = readFile((dir / "out" / "preview.gif").string());
  int *delays = nullptr, w = 0, h = 0, z = 0, comp = 0;
  stbi_uc* data = stbi_load_gif_from_memory(reinterpret_cast<const stbi_uc*>(gif.data()), int(gif.size()),
                                            &delays, &w, &h, &z, &comp, 3);
  ASSERT_NE(data, nullptr);
  EXPECT_EQ(w, 96);
  EXPECT_EQ(h, 48);
  EXPECT_EQ(z, 4);
  EXPECT_EQ(delays[0], 100);  // 30 fps source, every 3rd frame: 10 fps, 100 ms
  stbi_image_free(data);
  std::free(delays);
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "preview.mp4"));
  for (auto& e : std::filesystem::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  EXPECT_EQ(res.framesRendered, 4 + 4);

  // With an ffmpeg on PATH (a stand-in script), the MP4 is written.
  std::filesystem::create_directories(dir / "bin");
  std::string fake = (dir / "bin" / "ffmpeg").string();
  std::ofstream(fake) << "#!/bin/sh\n/bin/cat > /dev/null\nfor last; do :; done\nprintf mp4 > \"$last\"\n";
  std::filesystem::permissions(fake, std::filesystem::perms::owner_all);
  PreviewOptions m;
  m.outDir = (dir / "mp4").string();
  m.pngFrames = false;
  m.mp4 = true;
  m.progress = false;
  {
    PathGuard guard((dir / "bin").string());
    PreviewResult mr = writePreviews(r, m);
    EXPECT_FALSE(mr.mp4FellBackToGif);
  }
  EXPECT_EQ(readFile((dir / "mp4" / "preview.mp4").string()), "mp4");

  PreviewOptions bad = o;
  bad.every = 0;
  EXPECT_THROW(writePreviews(r, bad), InputError);
  bad = o;
  bad.pngFrames = false;
  bad.contactSheet = 0;
  bad.gif = bad.mp4 = false;
  EXPECT_THROW(writePreviews(r, bad), InputError);
  bad = o;
  bad.fps = 0;
  EXPECT_THROW(writePreviews(r, bad), InputError);
}

// ---- plots ---------------------------------------------------------------------

namespace {
bool hasColour(const Image& img, Rgb c) {
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (img.at(x, y) == c) return true;
  return false;
}
const Rgb kFirst{31, 119, 180}, kSecond{255, 127, 14};
}  // namespace

TEST(Plot, LinesAxesAndScales) {
  PlotSeries loss{"loss", {}, {}}, lr{"lr", {}, {}};
  for (int i = 0; i < 200; ++i) {
    loss.x.push_back(i);
    loss.y.push_back(std::exp(-0.03 * i));
    lr.x.push_back(i);
    lr.y.push_back(i == 50 ? std::nan("") : 1e-3);
  }
  PlotOptions o;
  o.title = "training";
  Image img = plotLines({loss, lr}, o);
  EXPECT_EQ(img.width, 900);
  EXPECT_TRUE(hasColour(img, kFirst));
  EXPECT_TRUE(hasColour(img, kSecond));
  // In log scale a constant series is a horizontal line: its pixels share one row band.
  int top = img.height, bottom = -1;
  for (int y = 0; y < img.height; ++y)
    for (int x = img.width / 4; x < img.width * 3 / 5; ++x)
      if (img.at(x, y) == kSecond) top = std::min(top, y), bottom = std::max(bottom, y);
  EXPECT_LE(bottom - top, 4);
  // An exponential decay in log scale is a straight line: check three points.
  o.yScale = AxisScale::log;
  Image logImg = plotLines({loss}, o);
  auto rowAt = [&](const Image& im, int x) {
    for (int y = 0; y < im.height; ++y)
      if (im.at(x, y) == kFirst) return y;
    return -1;
  };
  int x0 = 200, x1 = 450, x2 = 700;
  int y0 = rowAt(logImg, x0), y1 = rowAt(logImg, x1), y2 = rowAt(logImg, x2);
  ASSERT_GE(y0, 0);
  ASSERT_GE(y2, 0);
  EXPECT_NEAR(y1 - y0, y2 - y1, 3);

  Image empty = plotLines({}, o);
  EXPECT_EQ(empty.height, 540);
  PlotSeries bad{"bad", {1, 2}, {1}};
  EXPECT_THROW(plotLines({bad}), InputError);
  PlotOptions small;
  small.width = 10;
  EXPECT_THROW(plotLines({loss}, small), InputError);
}

TEST(Plot, LegendTakesTheCornerThatHidesNoLine) {
  // A line rising from the bottom left to the top right: the legend, at the top right
  // by default, moves to the free top left and leaves the line's end visible.
  PlotSeries rising{"rising", {0, 10}, {0, 10}};
  Image img = plotLines({rising});
  auto colourIn = [&](int x0, int x1, int y0, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x)
        if (img.at(x, y) == kFirst) return true;
    return false;
  };
  const int w = img.width, h = img.height;
  EXPECT_TRUE(colourIn(0, w / 4, 0, h / 4));           // the legend's swatch, top left
  EXPECT_TRUE(colourIn(w * 9 / 10, w, 0, h / 5));      // the line's end, not under a legend
  EXPECT_FALSE(colourIn(w / 4, w / 2, h * 3 / 4, h));  // nothing at the bottom middle
}

TEST(Plot, LegendGetsRoomAboveTheDataWhenNoCornerIsFree) {
  // Lines near the top and the bottom of the axis (0..10) cross all four corners: the
  // y range grows upwards so that the legend sits above the top line, hiding none of it.
  PlotSeries bottom{"bottom", {0, 10}, {0.4, 0.4}}, top{"top", {0, 10}, {9.6, 9.6}};
  Image img = plotLines({bottom, top});
  const int w = img.width, h = img.height;
  int row = -1;
  for (int y = 0; y < h && row < 0; ++y)
    if (img.at(w / 2, y) == kSecond) row = y;
  ASSERT_GE(row, 0);
  EXPECT_GT(row, h / 8);  // not at the top of the plot area any more
  bool visibleAtTheRight = false;
  for (int y = row - 2; y <= row + 2; ++y)
    if (img.at(w * 95 / 100, y) == kSecond) visibleAtTheRight = true;
  EXPECT_TRUE(visibleAtTheRight);
}

TEST(Plot, MetricsLog) {
  auto dir = tempDir("plot-metrics");
  std::string log = (dir / "metrics.jsonl").string();
  {
    std::ofstream out(log);
    // The fields `trj train` writes, plus a string.
    for (int s = 0; s < 50; ++s)
      out << "{\"step\": " << s << ", \"epoch\": " << 1 + s / 10 << ", \"loss\": " << 1.0 / (1 + s)
          << ", \"vertex\": " << 0.8 / (1 + s) << ", \"jacobian\": " << 2.0 / (1 + s)
          << ", \"beta\": 0, \"lr\": 0.001, \"time\": " << 3.5 * s << ", \"phase\": \"train\"}\n";
    out << "\n{\"event\": \"checkpoint\"}\n";  // no step: skipped
    out << "{\"step\": 50, \"lo";              // being written: skipped
  }
  std::string png = (dir / "loss.png").string();
  plotMetricsLog(log, png);
  Image img = readImage(png);
  // Series in field order, epoch and time skipped: loss, vertex, jacobian, beta, lr.
  EXPECT_TRUE(hasColour(img, kFirst));           // loss
  EXPECT_TRUE(hasColour(img, kSecond));          // vertex
  EXPECT_TRUE(hasColour(img, {44, 160, 44}));    // jacobian
  EXPECT_FALSE(hasColour(img, {214, 39, 40}));   // beta: all 0, not drawable on the log axis
  EXPECT_TRUE(hasColour(img, {148, 103, 189}));  // lr
  EXPECT_FALSE(hasColour(img, {140, 86, 75}));   // no sixth series: time and 'phase' left out

  std::string broken = (dir / "broken.jsonl").string();
  std::ofstream(broken) << "{\"step\": 0, \"loss\": 1}\n{oops\n{\"step\": 1, \"loss\": 0.5}\n";
  try {
    plotMetricsLog(broken, png);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.jsonl:2"), std::string::npos) << e.what();
  }
  std::string nosteps = (dir / "nosteps.jsonl").string();
  std::ofstream(nosteps) << "{\"loss\": 1}\n";
  EXPECT_THROW(plotMetricsLog(nosteps, png), InputError);
  std::string array = (dir / "array.jsonl").string();
  std::ofstream(array) << "[1, 2]\n{\"step\": 1, \"loss\": 0.5}\n";
  EXPECT_THROW(plotMetricsLog(array, png), InputError);
  EXPECT_THROW(plotMetricsLog((dir / "missing.jsonl").string(), png), InputError);
}
