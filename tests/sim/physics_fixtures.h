// Scene set-ups shared by the physics tests of both backends (tests/sim/*_test.cpp): the
// same situations as physics_test.cpp and self_collision_test.cpp, parametrised by backend.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "clothloop/core/errors.h"
#include "clothloop/core/scene.h"
#include "clothloop/core/table.h"
#include "clothloop/sim/physical_checks.h"
#include "clothloop/sim/simulator.h"

namespace clothloop::fixtures {

constexpr double kG = 9.81;

/// The default scene on the given backend.
inline Scene scene_for(SimBackend backend) {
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

/// The scene's flat cloth shifted so `overhang` metres of its width lie beyond the +x table edge.
inline ClothState cloth_over_edge(const Scene& scene, double overhang) {
  ClothState state = flat_cloth(scene, 0.0);
  const double shift = scene.table.size[0] / 2 - scene.cloth.size[0] / 2 + overhang;
  for (auto& x : state.mesh.positions) x.x() += shift;
  return state;
}

/// Deepest a node lies inside the (untilted) table box (m); ≤ 0 when none is inside.
inline double deepest_inside_table(const ClothState& s, const Scene& scene) {
  const double hx = scene.table.size[0] / 2, hy = scene.table.size[1] / 2;
  double deepest = 0;
  for (const auto& x : s.mesh.positions)
    deepest = std::max(deepest, std::min({hx - std::abs(x.x()), hy - std::abs(x.y()), -x.z()}));
  return deepest;
}

/// Deepest any structural link (the segment between its nodes) passes inside the (untilted)
/// table box (Table::kDepth deep), sampled at 100 points per link (m); <= 0 when none cuts into it. Node contact
/// alone cannot see a link that cuts the rim with both ends outside.
inline double deepest_link_inside_table(const ClothState& s, const Scene& scene) {
  const double hx = scene.table.size[0] / 2, hy = scene.table.size[1] / 2;
  double deepest = 0;
  const auto sample = [&](int a, int b) {
    for (int k = 1; k < 100; ++k) {
      const Eigen::Vector3d x = s.mesh.positions[size_t(a)] + (k / 100.0) * (s.mesh.positions[size_t(b)] - s.mesh.positions[size_t(a)]);
      const double depth = std::min({hx - std::abs(x.x()), hy - std::abs(x.y()), -x.z(), x.z() + Table::kDepth});
      deepest = std::max(deepest, depth);
    }
  };
  const ClothMesh& m = s.mesh;
  for (int row = 0; row < m.rows; ++row)
    for (int col = 0; col < m.cols; ++col) {
      if (col + 1 < m.cols) sample(m.node(row, col), m.node(row, col + 1));
      if (row + 1 < m.rows) sample(m.node(row, col), m.node(row + 1, col));
    }
  return deepest;
}

/// A force-mode push of the middle of the −x border with `force` (N) for `duration` (s), the
/// nodes staying dynamic; how far that border point moved once the cloth settled.
struct ForcePush {
  Eigen::Vector3d moved;
  SettleResult settled;
};
inline ForcePush border_moved_by_force(const Scene& scene, const Eigen::Vector3d& force, double duration) {
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  const ClothState start = sim->state();
  const size_t edge_middle = size_t(scene.cloth.resolution[0] * (scene.cloth.resolution[1] / 2));
  execute_force(*sim, scene.gripper, scene.cloth.thickness, start.mesh.positions[edge_middle].head<2>(), force,
                duration);
  const SettleResult settled = settle(*sim, scene.sim);
  return {sim->state().mesh.positions[edge_middle] - start.mesh.positions[edge_middle], settled};
}

/// How a force-mode push of the middle of the −x border followed by a settle failed: the
/// SimulationError's message and the simulated time it stopped at ("" if it did not fail).
struct FailedPush {
  std::string message;
  double time = 0;
};
inline FailedPush push_until_it_fails(const Scene& scene, const Eigen::Vector3d& force, double duration) {
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  const size_t edge_middle = size_t(scene.cloth.resolution[0] * (scene.cloth.resolution[1] / 2));
  try {
    execute_force(*sim, scene.gripper, scene.cloth.thickness, sim->state().mesh.positions[edge_middle].head<2>(),
                  force, duration);
    settle(*sim, scene.sim);
  } catch (const SimulationError& e) {
    return {e.what(), sim->time()};
  }
  return {"", sim->time()};
}

}  // namespace clothloop::fixtures
