// Frames of animated meshes for previews: one panel per animation, side by side
// (e.g. ground truth | TRJ | NJF), every panel seen through a camera fitted once to
// the panel's whole motion so the view never jumps, all panels at one common camera
// distance so sizes compare, each on its own ground plane at its motion's lowest
// point.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "trj/geometry/mesh.hpp"
#include "trj/io/image.hpp"
#include "trj/render/camera.hpp"
#include "trj/render/scene_renderer.hpp"

namespace trj {

/// One panel: fixed faces and the vertex positions of every frame.
struct AnimatedMesh {
  Faces F;                          ///< #F by 3
  std::vector<Vertices> frames;     ///< each #V by 3, metres, Y up; at least one
  std::string label;                ///< drawn at the panel's top-left when non-empty
  std::optional<Rgb> colour;        ///< default: panelColour(panel index)
};

/// How frames look.
struct AnimationStyle {
  int width = 512, height = 512;  ///< size of one panel, pixels (16..8192)
  ViewAngles view;                ///< 3/4 front view by default
  SceneStyle scene;
  bool labels = true;             ///< draw panel labels
  bool frameNumbers = true;       ///< draw "frame <t>" at the bottom right
  int textScale = 0;              ///< font scale; 0 chooses from the panel height
};

/// A distinct colour for panel `i` (a fixed cycle of 8 hues).
Rgb panelColour(int i);

/// Renders frame t of all panels into one image of numPanels * width by height.
/// Panels with fewer frames than the longest show their last frame afterwards.
class AnimationRenderer {
 public:
  /// Validates everything up front and fits the cameras. Throws InputError naming
  /// the panel (its label, or "panel <i>") for: no panels, a panel without frames,
  /// frames of different #V, a face index out of range, a non-finite coordinate, a
  /// panel size outside 16..8192 pixels.
  AnimationRenderer(std::vector<AnimatedMesh> panels, AnimationStyle style = {});

  int numPanels() const { return int(panels_.size()); }
  int numFrames() const { return numFrames_; }
  int width() const { return style_.width * numPanels(); }
  int height() const { return style_.height; }
  const AnimationStyle& style() const { return style_; }
  const Camera& camera(int panel) const { return cameras_[size_t(panel)]; }
  const GroundPlane& ground(int panel) const { return grounds_[size_t(panel)]; }

  /// Renders frame `t` (0 <= t < numFrames(), else InputError) into `out` (resized),
  /// using `scratch`'s buffers. Thread-safe when every thread has its own scratch.
  void render(int t, SceneRenderer& scratch, Image& out) const;
  /// Convenience: a fresh image.
  Image render(int t) const;

 private:
  std::vector<AnimatedMesh> panels_;
  AnimationStyle style_;
  std::vector<Camera> cameras_;
  std::vector<GroundPlane> grounds_;
  int numFrames_ = 0;
};

/// A grid of `tiles` (all of one size), shrunk so the sheet is at most `maxWidth`
/// pixels wide, with the column count chosen to make the sheet closest to square.
/// `captions` (empty, or one per tile) are drawn at each tile's bottom left.
/// Throws InputError for no tiles or tiles of different sizes.
Image contactSheet(const std::vector<Image>& tiles, const std::vector<std::string>& captions = {},
                   int maxWidth = 2048);

/// `count` frame indices evenly spaced over [0, numFrames - 1], first and last
/// included (one frame: the middle one). Fewer when numFrames < count.
std::vector<int> evenlySpacedFrames(int numFrames, int count);

}  // namespace trj
