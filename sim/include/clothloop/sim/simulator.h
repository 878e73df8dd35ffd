// The simulator interface every backend implements (Bullet, reference mass-spring), and the
// single-arm gripper, settling and crumpling built on it.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "clothloop/core/scene.h"
#include "clothloop/sim/cloth_state.h"

namespace clothloop {

/// A cloth on a table, stepped with a fixed timestep (Scene::sim.timestep).
/// Grasped nodes are kinematic: they move only where the gripper puts them.
class ClothSimulator {
 public:
  virtual ~ClothSimulator() = default;

  /// Advances one timestep. Throws SimulationError if the cloth blew up.
  virtual void step() = 0;
  virtual ClothState state() const = 0;
  /// Replaces positions and velocities (same node count and topology as the initial state).
  virtual void set_positions_velocities(const std::vector<Eigen::Vector3d>& positions,
                                        const std::vector<Eigen::Vector3d>& velocities) = 0;
  /// Simulated time since construction (s).
  virtual double time() const = 0;
  virtual double timestep() const = 0;

  /// Gripper: hold `nodes` kinematically (replacing any previous grasp).
  virtual void grasp(const std::vector<int>& nodes) = 0;
  /// Moves the held nodes by `displacement` over the next step (kinematic).
  virtual void move_grasped(const Eigen::Vector3d& displacement) = 0;
  /// Lets the held nodes go and, in `force` mode, lets them respond to forces again.
  virtual void release() = 0;
  /// Adds `force` (N) to `nodes` for the next step only, spread evenly over them.
  virtual void apply_force(const std::vector<int>& nodes, const Eigen::Vector3d& force) = 0;

  /// Largest node speed (m/s).
  virtual double max_speed() const = 0;
};

/// Makes the backend the scene names (`sim.backend`) with `initial` as its first state.
std::unique_ptr<ClothSimulator> make_simulator(const Scene& scene, const ClothState& initial);

/// Threads a Bullet step may use for its self-collision broad phases (the process's, for every
/// simulator). Results are the same, bit for bit, for any count: a work split of its own
/// (docs/performance.md "Step threads"). Default: the environment variable CLOTHLOOP_THREADS,
/// else the cores this process may run on, at most 4. InputError outside 1..8 (and for a malformed
/// CLOTHLOOP_THREADS, on first use).
void set_step_threads(int threads);
int step_threads();

/// Called after every step while actions execute or the cloth settles (e.g. to record video).
using StepObserver = std::function<void(const ClothSimulator&)>;

/// Steps until every node's mean speed over a `settle_window` is below `settle_speed`, or until
/// `settle_max_time` has passed. `settle_rule` says how the mean speed is measured: `means`
/// (default) compares each node's mean position over the last window with its mean over the
/// window before (so settling takes at least two windows, and jitter of any period up to the
/// window does not count as motion); `pairs` compares means of two consecutive steps a window
/// apart (the rule before issue 13; it filters only period-2 jitter). docs/simulation.md.
struct SettleResult {
  bool settled = false;       ///< false: stopped by settle_max_time
  double duration_s = 0.0;    ///< simulated time spent
  double max_speed = 0.0;     ///< largest instantaneous node speed at the end (m/s)
  double window_speed = 0.0;  ///< largest mean node speed over the last full window (m/s)
};
SettleResult settle(ClothSimulator& sim, const SimParams& params, const StepObserver& observer = {});

/// Steps for `duration` seconds.
void run_for(ClothSimulator& sim, double duration, const StepObserver& observer = {});

/// Nodes within `radius` (horizontal distance) of world point (x, y) that lie in the top layer
/// there (within 2 thicknesses of the highest such node); at least the nearest node.
std::vector<int> nodes_to_grasp(const ClothState& state, const Eigen::Vector2d& xy, double radius,
                                double thickness);

/// The paper's action: grasp at `grasp_xy`, push the held nodes with `force` (N, world frame)
/// for `duration` (s), release. The nodes stay dynamic (they are pushed, not positioned).
void execute_force(ClothSimulator& sim, const GripperParams& gripper, double thickness,
                   const Eigen::Vector2d& grasp_xy, const Eigen::Vector3d& force, double duration,
                   const StepObserver& observer = {});

/// Kinematic pick-and-place: grasp at `grasp_xy`, lift by `lift` (m), move horizontally by
/// `displacement` (m), lower back to where it was lifted from, release; all at gripper speed.
void execute_drag(ClothSimulator& sim, const GripperParams& gripper, double thickness,
                  const Eigen::Vector2d& grasp_xy, double lift, const Eigen::Vector2d& displacement,
                  const StepObserver& observer = {});

/// Grasp-and-drop crumpling (paper §4): `drops` times pick a random node, lift it to a random
/// height in crumple.lift_height, carry it over a random point within crumple.lateral of the
/// table's centre, release and settle.
/// Driven only by `seed`. Returns how each drop's settling ended. `observer` sees every step,
/// `after_drop` the settled cloth after each drop.
std::vector<SettleResult> crumple(ClothSimulator& sim, const Scene& scene, int drops, std::uint64_t seed,
                                  const StepObserver& observer = {}, const StepObserver& after_drop = {});

}  // namespace clothloop
