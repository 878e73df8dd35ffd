// Scene set-ups shared by the physics tests of both backends (tests/sim/*_test.cpp): the
// same situations as physics_test.cpp and self_collision_test.cpp, parametrised by backend.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <string>

#include "clothloop/core/scene.h"
#include "clothloop/sim/physical_checks.h"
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

/// The fold set-up is shared with the physical checks of `clothloop compare`.
using clothloop::folded_cloth;

}  // namespace clothloop::fixtures
