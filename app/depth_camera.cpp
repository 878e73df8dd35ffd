#include "app/depth_camera.h"

#include "app/scene_camera.h"

namespace clothloop::app {

DepthCamera::DepthCamera(const Scene& scene, const Camera& camera)
    : scene_(scene),
      table_(scene.table),
      camera_(camera),
      use_points_(scene.camera.depth_source == DepthSource::points),
      noise_(scene.camera.noise),
      renderer_(camera.width, camera.height) {}

const RenderResult& DepthCamera::observe(const ClothMesh& simulated) {
  if (!use_points_) return picture(simulated);
  render_points(visible_surface(simulated, scene_), table_, camera_, PointDepthParams{}, points_view_);
  return points_view_;
}

cv::Mat1f DepthCamera::sense(const ClothMesh& simulated, std::uint64_t noise_seed) {
  return apply_sensor_noise(observe(simulated).depth, noise_, noise_seed);
}

const RenderResult& DepthCamera::picture(const ClothMesh& simulated) {
  renderer_.render(visible_surface(simulated, scene_), table_, camera_, mesh_view_);
  return mesh_view_;
}

}  // namespace clothloop::app
