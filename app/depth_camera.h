// The scene's depth camera: what the virtual sensor above the table sees of a simulated
// cloth, made by the scene's depth source (camera.depth_source).
#pragma once

#include <cstdint>

#include "clothloop/core/camera.h"
#include "clothloop/core/cloth_mesh.h"
#include "clothloop/core/scene.h"
#include "clothloop/render/point_depth.h"
#include "clothloop/render/renderer.h"
#include "clothloop/render/sensor_noise.h"

namespace clothloop::app {

/// Renders the top surface of a simulated cloth (visible_surface) on the scene's table:
/// `mesh` rasterises its triangles with OSMesa; `points` takes its particles through the
/// paper's point path (render_points: hidden-point removal, Keys cubic range map).
/// Pictures for videos always come from OSMesa, whatever the depth source.
class DepthCamera {
 public:
  DepthCamera(const Scene& scene, const Camera& camera);

  /// The view perception gets (depth, mask and colour from the depth source).
  const RenderResult& observe(const ClothMesh& simulated);
  /// What the sensor reads: observe()'s depth (m, NaN = no reading) with the scene's sensor
  /// noise (camera.noise) drawn with `noise_seed`. A new image, not reused by the next view.
  cv::Mat1f sense(const ClothMesh& simulated, std::uint64_t noise_seed);
  /// The OSMesa view (for video frames).
  const RenderResult& picture(const ClothMesh& simulated);

  const Camera& camera() const { return camera_; }
  bool uses_points() const { return use_points_; }

 private:
  Scene scene_;
  Table table_;
  Camera camera_;
  bool use_points_;
  SensorNoise noise_;
  Renderer renderer_;
  RenderResult mesh_view_, points_view_;
};

}  // namespace clothloop::app
