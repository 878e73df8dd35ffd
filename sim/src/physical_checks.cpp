#include "clothloop/sim/physical_checks.h"

#include <chrono>
#include <cmath>

#include "clothloop/core/table.h"
#include "clothloop/sim/simulator.h"
#include "mesh_checks.h"

namespace clothloop {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kG = kGravity;

Eigen::Vector3d centre(const ClothState& s) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& x : s.mesh.positions) c += x;
  return c / double(s.size());
}

RestCheck check_rest(const Scene& scene) {
  auto sim = make_simulator(scene, flat_cloth(scene, 0.05));
  const SettleResult settled = settle(*sim, scene.sim);
  const ClothState s = sim->state();
  RestCheck r;
  r.settled = settled.settled;
  r.settle_time_s = settled.duration_s;
  r.lowest_mm = INFINITY;
  r.highest_mm = -INFINITY;
  for (const auto& x : s.mesh.positions) {
    r.lowest_mm = std::min(r.lowest_mm, 1000 * x.z());
    r.highest_mm = std::max(r.highest_mm, 1000 * x.z());
  }
  r.strain = max_structural_strain(s);
  return r;
}

/// Centre travel (m) of a flat cloth on a 20° slope with friction `mu` after `duration`.
double slope_travel(Scene scene, double mu, double duration) {
  scene.table.tilt_deg = 20.0;
  scene.table.friction = mu;
  scene.cloth.damping = 0.0;
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  const Eigen::Vector3d start = centre(sim->state());
  run_for(*sim, duration);
  return (centre(sim->state()) - start).norm();
}

FrictionCheck check_friction(const Scene& scene) {
  const double theta = 20.0 * M_PI / 180.0, mu = 0.2, duration = 0.6;
  FrictionCheck f;
  f.expected_acceleration = kG * (std::sin(theta) - mu * std::cos(theta));
  f.measured_acceleration = 2 * slope_travel(scene, mu, duration) / (duration * duration);
  f.relative_error = std::abs(f.measured_acceleration - f.expected_acceleration) / f.expected_acceleration;
  f.stick_travel_mm = 1000 * slope_travel(scene, 0.5, 2.0);
  return f;
}

FoldCheck check_fold(const Scene& scene) {
  const double radius = 0.005;
  auto sim = make_simulator(scene, folded_cloth(scene, radius));
  settle(*sim, scene.sim);
  const ClothState s = sim->state();
  FoldCheck f;
  f.intersecting_triangle_pairs = int(sim_detail::self_intersections(s.mesh).size());
  const FoldLayers layers = measure_fold_layers(s, radius, scene.cloth.thickness);
  f.compared_nodes = layers.compared_nodes;
  f.upper_layer_above = layers.compared_nodes > 0 ? double(layers.above) / layers.compared_nodes : 0.0;
  return f;
}

DragCheck check_drag(const Scene& scene) {
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  const ClothState start = sim->state();
  const int corner = start.mesh.cols - 1;  // node (0, cols − 1): +x pulls it away from the cloth
  const Eigen::Vector3d target = start.mesh.positions[size_t(corner)] + Eigen::Vector3d(0.10, 0, 0);
  DragCheck d;
  const StepObserver watch = [&](const ClothSimulator& s) {
    d.peak_strain = std::max(d.peak_strain, max_structural_strain(s.state()));
  };
  execute_drag(*sim, scene.gripper, scene.cloth.thickness, start.mesh.positions[size_t(corner)].head<2>(), 0.0,
               {0.10, 0}, watch);
  settle(*sim, scene.sim);
  const ClothState end = sim->state();
  d.target_error_mm = 1000 * (end.mesh.positions[size_t(corner)] - target).norm();
  d.final_strain = max_structural_strain(end);
  return d;
}

double measure_ms_per_step(const Scene& scene) {
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  crumple(*sim, scene, 1, 3);
  constexpr int kSteps = 240;
  const auto t0 = Clock::now();
  for (int k = 0; k < kSteps; ++k) sim->step();
  return 1000 * std::chrono::duration<double>(Clock::now() - t0).count() / kSteps;
}

}  // namespace

/// The left half flat, the right half turned over a half circle of `radius` onto it; arc
/// length along x is kept, so links start at rest length. `fold_col` is the crease column.
ClothState folded_cloth(const Scene& scene, double radius) {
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

FoldLayers measure_fold_layers(const ClothState& s, double radius, double thickness) {
  const double dx = s.rest_spacing[0];
  const int crease_cols = int(std::ceil(M_PI * radius / dx)) + 3;
  const int upper_from = s.mesh.cols / 2 + crease_cols, lower_to = s.mesh.cols / 2 - crease_cols;
  FoldLayers f;
  for (int r = 0; r < s.mesh.rows; ++r)
    for (int cu = upper_from; cu < s.mesh.cols; ++cu) {
      ++f.upper_nodes;
      const Eigen::Vector3d& upper = s.mesh.positions[size_t(s.mesh.node(r, cu))];
      int best = -1;
      double best_distance = INFINITY;
      for (int cl = 0; cl < lower_to; ++cl) {
        const double d = std::abs(s.mesh.positions[size_t(s.mesh.node(r, cl))].x() - upper.x());
        if (d < best_distance) best_distance = d, best = cl;
      }
      if (best < 0 || best_distance > dx) continue;
      const double gap = upper.z() - s.mesh.positions[size_t(s.mesh.node(r, best))].z();
      ++f.compared_nodes;
      f.above += gap > 0.5 * thickness;
      f.min_gap = std::min(f.min_gap, gap);
      f.max_gap = std::max(f.max_gap, gap);
    }
  return f;
}

PhysicalChecks run_physical_checks(const Scene& scene) {
  const auto t0 = Clock::now();
  PhysicalChecks c;
  c.backend = scene.sim.backend;
  c.rest = check_rest(scene);
  c.friction = check_friction(scene);
  c.fold = check_fold(scene);
  c.drag = check_drag(scene);
  c.ms_per_step = measure_ms_per_step(scene);
  c.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return c;
}

}  // namespace clothloop
