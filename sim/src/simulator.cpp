#include "clothloop/sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "bullet_simulator.h"
#include "clothloop/core/errors.h"
#include "massspring_simulator.h"

namespace clothloop {

namespace {

/// Explicit springs (ClothState::constraints) must name existing nodes and have a length.
void check_constraints(const ClothState& state) {
  const long n = long(state.size());
  for (size_t k = 0; k < state.constraints.size(); ++k) {
    const SpringConstraint& c = state.constraints[k];
    if (c.a < 0 || c.a >= n || c.b < 0 || c.b >= n || c.a == c.b || !std::isfinite(c.rest_length) ||
        c.rest_length <= 0)
      throw InputError("spring constraint " + std::to_string(k) + " (" + std::to_string(c.a) + "-" +
                       std::to_string(c.b) + ") does not fit the cloth of " + std::to_string(n) +
                       " nodes (indices 0.." + std::to_string(n - 1) + ", a != b, rest length > 0)");
  }
}

}  // namespace

std::unique_ptr<ClothSimulator> make_simulator(const Scene& scene, const ClothState& initial) {
  if (initial.size() < 3 || initial.mesh.faces.empty())
    throw InputError("the initial cloth state has no triangles");
  check_constraints(initial);
  switch (scene.sim.backend) {
    case SimBackend::bullet: return sim_detail::make_bullet_simulator(scene, initial);
    case SimBackend::massspring: return sim_detail::make_massspring_simulator(scene, initial);
  }
  throw std::logic_error("make_simulator: a SimBackend without a simulator");
}

void run_for(ClothSimulator& sim, double duration, const StepObserver& observer) {
  const long steps = std::lround(duration / sim.timestep());
  for (long k = 0; k < steps; ++k) {
    sim.step();
    if (observer) observer(sim);
  }
}

namespace {

/// Largest distance (m) between corresponding nodes of two position sets.
double largest_move(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double largest2 = 0;
  for (size_t i = 0; i < a.size(); ++i) largest2 = std::max(largest2, (a[i] - b[i]).squaredNorm());
  return std::sqrt(largest2);
}

}  // namespace

namespace {

// settle_rule `pairs` (the rule before issue 13): positions are compared as means over two
// consecutive steps, a window apart, so a contact that makes a node flip back and forth with
// the step (a period-2 limit cycle of a position-based solver, a fraction of a millimetre)
// does not count as motion, while any drift does. Jitter of a longer period does count.
SettleResult settle_pairs(ClothSimulator& sim, const SimParams& params, const StepObserver& observer) {
  SettleResult result;
  const double dt = sim.timestep();
  const long max_steps = std::lround(params.settle_max_time / dt);
  const long window = std::max(2L, std::lround(params.settle_window / dt));
  std::vector<Eigen::Vector3d> previous = sim.state().mesh.positions, anchor, mean(previous.size());
  long anchor_step = -1;
  for (long k = 0; k < max_steps; ++k) {
    sim.step();
    if (observer) observer(sim);
    result.duration_s += dt;
    result.max_speed = sim.max_speed();
    const std::vector<Eigen::Vector3d> current = sim.state().mesh.positions;
    for (size_t i = 0; i < current.size(); ++i) mean[i] = 0.5 * (current[i] + previous[i]);
    previous = current;
    if (anchor_step < 0) {
      anchor = mean, anchor_step = k;
      continue;
    }
    if (k - anchor_step < window) continue;
    result.window_speed = largest_move(mean, anchor) / (double(k - anchor_step) * dt);
    if (result.window_speed < params.settle_speed) {
      result.settled = true;
      return result;
    }
    anchor = mean, anchor_step = k;
  }
  return result;
}

// settle_rule `means`: each node's mean position over the last `window` steps against its mean
// over the `window` steps before, checked after every step. A node drifting at speed v shows
// exactly v (the two means are one window apart in time); a node jittering in a tight contact
// with any period up to the window averages out (with the crossing guard, crumpled states
// jitter with periods longer than two steps, which `pairs` counts as motion). Measured on 20
// crumpled states after a planner pull (docs/performance.md "Settling"): 13 of 20 settled
// within the 2 s limit against 7 with `pairs`, median 1.74 s against 2.0 s simulated, and the
// perceived flatness and coverage as close to those after 3 s as with `pairs`.
SettleResult settle_means(ClothSimulator& sim, const SimParams& params, const StepObserver& observer) {
  SettleResult result;
  const double dt = sim.timestep();
  const long max_steps = std::lround(params.settle_max_time / dt);
  const long window = std::max(2L, std::lround(params.settle_window / dt));
  // The last 2·window positions (a ring), and the sums over its newer and older halves,
  // updated as steps enter and leave them: O(nodes) per step whatever the window.
  std::vector<std::vector<Eigen::Vector3d>> ring(size_t(2 * window));
  const size_t n = sim.state().size();
  std::vector<Eigen::Vector3d> newer(n, Eigen::Vector3d::Zero()), older(n, Eigen::Vector3d::Zero());
  const double threshold = params.settle_speed * double(window) * double(window) * dt;  // on |newer − older|
  for (long k = 0; k < max_steps; ++k) {
    sim.step();
    if (observer) observer(sim);
    result.duration_s += dt;
    result.max_speed = sim.max_speed();
    std::vector<Eigen::Vector3d>& slot = ring[size_t(k % (2 * window))];
    if (k >= 2 * window)  // the oldest position leaves the older half
      for (size_t i = 0; i < n; ++i) older[i] -= slot[i];
    slot = sim.state().mesh.positions;
    if (k >= window) {  // the position `window` steps ago moves from the newer half to the older
      const std::vector<Eigen::Vector3d>& middle = ring[size_t((k - window) % (2 * window))];
      for (size_t i = 0; i < n; ++i) newer[i] -= middle[i], older[i] += middle[i];
    }
    for (size_t i = 0; i < n; ++i) newer[i] += slot[i];
    if (k + 1 < 2 * window) continue;
    double largest2 = 0;
    for (size_t i = 0; i < n; ++i) largest2 = std::max(largest2, (newer[i] - older[i]).squaredNorm());
    const double largest = std::sqrt(largest2);
    result.window_speed = largest / (double(window) * double(window) * dt);
    if (largest < threshold) {
      result.settled = true;
      return result;
    }
  }
  return result;
}

}  // namespace

SettleResult settle(ClothSimulator& sim, const SimParams& params, const StepObserver& observer) {
  if (params.settle_rule == SettleRule::pairs) return settle_pairs(sim, params, observer);
  return settle_means(sim, params, observer);
}

std::vector<int> nodes_to_grasp(const ClothState& state, const Eigen::Vector2d& xy, double radius,
                                double thickness) {
  const auto& x = state.mesh.positions;
  std::vector<int> within;
  int nearest = 0;
  double nearest_distance = INFINITY, top = -INFINITY;
  for (int i = 0; i < int(x.size()); ++i) {
    const double d = (x[size_t(i)].head<2>() - xy).norm();
    if (d < nearest_distance) nearest_distance = d, nearest = i;
    if (d <= radius) {
      within.push_back(i);
      top = std::max(top, x[size_t(i)].z());
    }
  }
  if (within.empty()) return {nearest};
  // A gripper closing from above takes the top layer only.
  std::vector<int> grasped;
  for (int i : within)
    if (x[size_t(i)].z() >= top - 2 * thickness) grasped.push_back(i);
  return grasped;
}

namespace {

/// Moves the held nodes along a straight line by `displacement` at `speed`.
void move_straight(ClothSimulator& sim, const Eigen::Vector3d& displacement, double speed,
                   const StepObserver& observer) {
  const double length = displacement.norm();
  if (length == 0) return;
  const double per_step = speed * sim.timestep();
  const long steps = std::max(1L, long(std::ceil(length / per_step - 1e-9)));
  const Eigen::Vector3d increment = displacement / double(steps);
  for (long k = 0; k < steps; ++k) {
    sim.move_grasped(increment);
    sim.step();
    if (observer) observer(sim);
  }
}

/// Uniform number in [lo, hi) from the top 53 bits: the same on every platform.
double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * double(rng() >> 11) * 0x1.0p-53;
}

}  // namespace

void execute_force(ClothSimulator& sim, const GripperParams& gripper, double thickness,
                   const Eigen::Vector2d& grasp_xy, const Eigen::Vector3d& force, double duration,
                   const StepObserver& observer) {
  const std::vector<int> nodes = nodes_to_grasp(sim.state(), grasp_xy, gripper.radius, thickness);
  const long steps = std::lround(duration / sim.timestep());
  for (long k = 0; k < steps; ++k) {
    sim.apply_force(nodes, force);
    sim.step();
    if (observer) observer(sim);
  }
}

void execute_drag(ClothSimulator& sim, const GripperParams& gripper, double thickness,
                  const Eigen::Vector2d& grasp_xy, double lift, const Eigen::Vector2d& displacement,
                  const StepObserver& observer) {
  sim.grasp(nodes_to_grasp(sim.state(), grasp_xy, gripper.radius, thickness));
  move_straight(sim, {0, 0, lift}, gripper.speed, observer);
  move_straight(sim, {displacement.x(), displacement.y(), 0}, gripper.speed, observer);
  move_straight(sim, {0, 0, -lift}, gripper.speed, observer);
  sim.release();
}

std::vector<SettleResult> crumple(ClothSimulator& sim, const Scene& scene, int drops, std::uint64_t seed,
                                  const StepObserver& observer, const StepObserver& after_drop) {
  std::mt19937_64 rng(seed);
  const CrumpleParams& p = scene.crumple;
  std::vector<SettleResult> settling;
  for (int drop = 0; drop < drops; ++drop) {
    const ClothState state = sim.state();
    const int node = int(rng() % state.size());
    const double height = uniform(rng, p.lift_height[0], p.lift_height[1]);
    const double angle = uniform(rng, 0, 2 * M_PI), distance = uniform(rng, 0, p.lateral);
    const Eigen::Vector3d& start = state.mesh.positions[size_t(node)];
    // The grasped node is carried over a random point within crumple.lateral of the table's
    // centre (the origin of its top face), and the cloth hanging from it lands around there.
    // Moving it by the random offset alone let runs of drops walk the cloth off the table (3-8 %
    // of 3-drop crumples), and moving it by the offset minus the cloth's drift still dropped a
    // cloth grasped at its border up to a half-diagonal out (docs/simulation.md "Crumpling").
    const Eigen::Vector2d carry =
        Eigen::Vector2d(distance * std::cos(angle), distance * std::sin(angle)) - start.head<2>();
    sim.grasp(nodes_to_grasp(state, start.head<2>(), scene.gripper.radius, scene.cloth.thickness));
    move_straight(sim, {0, 0, std::max(0.0, height - start.z())}, scene.gripper.speed, observer);
    move_straight(sim, {carry.x(), carry.y(), 0}, scene.gripper.speed, observer);
    run_for(sim, 0.3, observer);  // let the hanging cloth swing out before the drop
    sim.release();
    settling.push_back(settle(sim, scene.sim, observer));
    if (after_drop) after_drop(sim);
  }
  return settling;
}

}  // namespace clothloop
