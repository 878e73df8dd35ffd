// Scene set-ups shared by the physics tests of both backends (tests/sim/*_test.cpp): the
// same situations as physics_test.cpp and self_collision_test.cpp, parametrised by backend.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <string>

#include "clothloop/core/scene.h"
#include "clothloop/sim/simulator.h"

namespace clothloop::fixtures {

constexpr double kG = 9.81;

/// The default scene on the given backend.
inline Scene scene_for(const std::string& backend) {
  Scene scene = default_scene();
  scene.sim.backend = backend;
  return scene;
}

inline Eigen::Vector3d centre(const ClothState& s) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& x : s.mesh.positions) c += x;
  return c / double(s.size());
}

/// `scene` with its table tilted by `tilt_deg` and cloth–table friction `mu`, and no air damping
/// (the analytic sliding law has none); the flat cloth resting on it.
inline std::unique_ptr<ClothSimulator> cloth_on_slope(Scene& scene, double tilt_deg, double mu) {
  scene.table.tilt_deg = tilt_deg;
  scene.table.friction = mu;
  scene.cloth.damping = 0.0;
  return make_simulator(scene, flat_cloth(scene, 0.0));
}

/// The scene's cloth folded over along x: the left half flat on the table, the right half
/// turned over a half circle of radius `radius` so it lies `2 radius` above the left half.
/// Arc length along x is kept, so the links start at their rest lengths.
inline ClothState folded_cloth(const Scene& scene, double radius) {
  ClothState state = flat_cloth(scene, 0.0);
  const double dx = state.rest_spacing[0], length = scene.cloth.size[0], r0 = scene.cloth.thickness / 2;
  const double x0 = -length / 2, s_fold = (length - M_PI * radius) / 2, fold_x = x0 + s_fold;
  for (int r = 0; r < state.mesh.rows; ++r)
    for (int c = 0; c < state.mesh.cols; ++c) {
      Eigen::Vector3d& p = state.mesh.positions[size_t(state.mesh.node(r, c))];
      const double s = c * dx;
      if (s <= s_fold) {
        p.x() = x0 + s;
      } else if (s <= s_fold + M_PI * radius) {
        const double phi = (s - s_fold) / radius;
        p.x() = fold_x + radius * std::sin(phi);
        p.z() = r0 + radius * (1 - std::cos(phi));
      } else {
        p.x() = fold_x - (s - s_fold - M_PI * radius);
        p.z() = r0 + 2 * radius;
      }
    }
  return state;
}

}  // namespace clothloop::fixtures
