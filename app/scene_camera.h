// The scene's virtual depth camera.
#pragma once

#include <Eigen/Geometry>
#include <cmath>

#include "clothloop/core/camera.h"
#include "clothloop/core/cloth_mesh.h"
#include "clothloop/core/scene.h"
#include "clothloop/core/table.h"

namespace clothloop::app {

/// `camera.distance` above the table centre, looking straight down (docs/design.md "Depth camera and sensor").
inline Camera scene_camera(const Scene& scene) {
  return Camera::looking_down(scene.camera.distance, scene.camera.width, scene.camera.height, scene.camera.fx,
                              scene.camera.fy);
}

/// The surface the camera sees: the simulated mesh runs through the middle of the cloth
/// (node centres rest half a thickness above the table), its top lies half a thickness higher,
/// along the table normal. A flat cloth's top is then `thickness` above the table.
inline ClothMesh visible_surface(const ClothMesh& mesh, const Scene& scene) {
  const Eigen::Vector3d up = Table(scene.table).normal_W();
  ClothMesh top = mesh;
  for (auto& x : top.positions) x += 0.5 * scene.cloth.thickness * up;
  return top;
}

}  // namespace clothloop::app
