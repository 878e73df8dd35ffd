// The virtual depth camera: an off-screen OpenGL renderer (OSMesa, software, no display and
// no GPU) that images the cloth mesh lying on the table through a pinhole Camera.
// docs/design.md "Units and frames": depth in metres along the optical axis, NaN = nothing hit.
#pragma once

#include <array>
#include <memory>
#include <opencv2/core.hpp>

#include "clothloop/core/camera.h"
#include "clothloop/core/cloth_mesh.h"
#include "clothloop/core/scene.h"
#include "clothloop/core/table.h"

namespace clothloop {

/// One rendered view. All images are camera.height × camera.width, row 0 at the top of the
/// image (OpenCV convention), pixel (u, v) = (column, row) with its centre at integer (u, v).
struct RenderResult {
  /// Metric depth along the camera's optical axis (camera-frame z, metres) of the visible
  /// surface through each pixel centre; NaN where the ray hits neither cloth nor table.
  /// Exact to float precision for the rasterised triangles (not a linearised depth buffer).
  cv::Mat1f depth;
  /// 255 where the visible surface is the cloth, 0 elsewhere (table or background).
  cv::Mat1b cloth_mask;
  /// Shaded colour image (BGR, 8 bit): Lambert + ambient under a fixed light; the cloth and
  /// the table have distinct colours, the background is dark grey.
  cv::Mat3b rgb;
  /// The camera the view was rendered with (written beside depth images).
  Camera camera;
};

/// Off-screen renderer owning one OSMesa (Mesa llvmpipe) OpenGL 3.3 core context and its
/// framebuffer. Create once and reuse: GL objects and image buffers persist across frames.
/// Scene: the cloth (triangles, double-sided) and the table, the static box of core/table.h
/// (Table::corners_W: its pose X_WT, top face and depth).
/// A Renderer must be used by one thread at a time; separate Renderers may run in parallel.
class Renderer {
 public:
  /// Creates the context and a width × height framebuffer (pixels). Throws std::runtime_error
  /// if OSMesa cannot create an OpenGL 3.3 context.
  Renderer(int width, int height);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders the cloth on the table as seen by `camera`. If the camera's image size differs
  /// from the framebuffer's, the framebuffer is resized (slow; keep one size per Renderer).
  /// Throws std::invalid_argument for a mesh face indexing outside `cloth.positions`.
  RenderResult render(const ClothMesh& cloth, const Table& table, const Camera& camera);

  /// As above, reusing the images already in `result` (no allocation when sizes match).
  void render(const ClothMesh& cloth, const Table& table, const Camera& camera,
              RenderResult& result);

  int width() const;
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace clothloop
