#include "clothloop/sim/cantilever.h"

#include <algorithm>
#include <cmath>

#include "clothloop/core/table.h"
#include "clothloop/sim/simulator.h"

namespace clothloop {
namespace {

constexpr double kG = kGravity;

/// Integrates the elastica from the free end, σ = L − s: d²θ/dσ² = −σ cos θ / c³ with
/// θ = tip_angle and dθ/dσ = 0 at σ = 0 (no moment at the tip), by RK4 over the whole overhang.
/// Returns θ at the clamp and the tip's offset from the clamp edge (along, down).
struct ElasticaShot {
  double clamp_angle = 0, along = 0, drop = 0;
};
ElasticaShot shoot_from_tip(double overhang, double c3, double tip_angle) {
  constexpr int kSteps = 2000;
  const double h = overhang / kSteps;
  auto accel = [&](double sigma, double theta) { return -sigma * std::cos(theta) / c3; };
  double theta = tip_angle, omega = 0, along = 0, drop = 0;
  for (int k = 0; k < kSteps; ++k) {
    const double sigma = k * h;
    const double k1t = omega, k1o = accel(sigma, theta);
    const double k2t = omega + 0.5 * h * k1o, k2o = accel(sigma + 0.5 * h, theta + 0.5 * h * k1t);
    const double k3t = omega + 0.5 * h * k2o, k3o = accel(sigma + 0.5 * h, theta + 0.5 * h * k2t);
    const double k4t = omega + h * k3o, k4o = accel(sigma + h, theta + h * k3t);
    const double next = theta + h / 6 * (k1t + 2 * k2t + 2 * k3t + k4t);
    along += h * 0.5 * (std::cos(theta) + std::cos(next));  // trapezoidal along the arc
    drop += h * 0.5 * (std::sin(theta) + std::sin(next));
    omega += h / 6 * (k1o + 2 * k2o + 2 * k3o + k4o);
    theta = next;
    // Crossing the horizontal before the clamp: the tip angle is too small (carrying on, a limp
    // strip's solution would loop over and find unphysical roots).
    if (theta < 0) return {theta, along, drop};
  }
  return {theta, along, drop};
}

}  // namespace

double elastica_chord_angle(double overhang, double bending_length) {
  const double c3 = std::pow(bending_length, 3);
  // The clamp is horizontal: bisect the tip angle in (0, π/2); a tip angle too small makes
  // the strip cross the horizontal before the clamp, one too large reaches it still inclined.
  double low = 0, high = M_PI / 2;
  for (int k = 0; k < 50; ++k) {
    const double mid = 0.5 * (low + high);
    (shoot_from_tip(overhang, c3, mid).clamp_angle < 0 ? low : high) = mid;
  }
  const ElasticaShot strip = shoot_from_tip(overhang, c3, 0.5 * (low + high));
  return std::atan2(strip.drop, strip.along);
}

double fit_bending_length(double overhang, double chord_angle) {
  // The chord angle falls as the strip stiffens: bisect log c.
  double low = std::log(1e-2 * overhang), high = std::log(1e2 * overhang);
  for (int k = 0; k < 80; ++k) {
    const double mid = 0.5 * (low + high);
    (elastica_chord_angle(overhang, std::exp(mid)) > chord_angle ? low : high) = mid;
  }
  return std::exp(0.5 * (low + high));
}

CantileverResult run_cantilever(const Scene& base, const CantileverSetup& setup) {
  const double areal_density = base.cloth.mass / (base.cloth.size[0] * base.cloth.size[1]);
  Scene scene = base;
  const double cell = setup.overhang / (setup.nodes_along - 3);  // two clamped cells + overhang
  scene.cloth.resolution = {setup.nodes_along, setup.nodes_across};
  scene.cloth.size = {cell * (setup.nodes_along - 1), setup.width};
  scene.cloth.mass = areal_density * scene.cloth.size[0] * scene.cloth.size[1];
  scene.cloth.self_collision = false;
  scene.table.tilt_deg = 0;
  scene.sim.settle_speed = 1e-4;
  scene.sim.settle_max_time = setup.settle_max_time;

  ClothState strip = flat_cloth(scene, 1.0);  // a metre above the table: in free air
  auto sim = make_simulator(scene, strip);
  std::vector<int> clamp;
  for (int r = 0; r < setup.nodes_across; ++r)
    for (int c = 0; c < 3; ++c) clamp.push_back(strip.mesh.node(r, c));
  sim->grasp(clamp);
  const SettleResult settled = settle(*sim, scene.sim);

  const ClothState s = sim->state();
  Eigen::Vector3d edge = Eigen::Vector3d::Zero(), tip = Eigen::Vector3d::Zero();
  for (int r = 0; r < setup.nodes_across; ++r) {
    edge += s.mesh.positions[size_t(s.mesh.node(r, 2))] / setup.nodes_across;
    tip += s.mesh.positions[size_t(s.mesh.node(r, setup.nodes_along - 1))] / setup.nodes_across;
  }
  const Eigen::Vector3d chord = tip - edge;
  CantileverResult result;
  result.settled = settled.settled;
  result.chord_angle = std::atan2(-chord.z(), std::hypot(chord.x(), chord.y()));
  result.bending_length = fit_bending_length(setup.overhang, result.chord_angle);
  result.expected_bending_length = std::cbrt(scene.cloth.fabric.bending_rigidity / (areal_density * kG));
  result.max_strain = max_structural_strain(s);
  return result;
}

}  // namespace clothloop
