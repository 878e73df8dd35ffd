// What each pull did (issue 15, item 1): the change of every flatness index from the
// observation before a pull to the one after it, where the grasped cloth went, and the pulls of
// an episode counted by their effect on normalised global flatness.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "clothloop/perception/wrinkle.h"

namespace clothloop::app {

/// One pull's outcome, as the episode log records it.
struct PullOutcome {
  /// The next observation's flatness minus this one's, index by index: raw in the index's
  /// unit, normalised in points of % (none where either side is not normalised). None until
  /// the next observation (or if the pull failed).
  std::optional<Flatness> change;
  /// Horizontal displacement (m, world) of the grasped nodes' centroid from grasp to release.
  Eigen::Vector2d grasp_travel = Eigen::Vector2d::Zero();
  /// Drag pulls: |grasp_travel − commanded displacement| (m): how far the cloth failed to
  /// follow the gripper (slipped out of it, or held back by the rest of the cloth).
  std::optional<double> grasp_error_m;
};

/// A pull's effect on normalised global flatness (Δ in points of %).
enum class PullEffect {
  improved,  ///< Δ ≥ kWastedPullPoints
  wasted,    ///< |Δ| < kWastedPullPoints: the pull changed next to nothing
  setback,   ///< −kHarmfulPullPoints ≤ Δ ≤ −kWastedPullPoints
  harmful,   ///< Δ < −kHarmfulPullPoints: it undid flattening (e.g. re-folded a flat part)
  unknown,   ///< not calibrated, or never observed after
};
inline constexpr double kWastedPullPoints = 1.0;
inline constexpr double kHarmfulPullPoints = 5.0;

/// after − before, per index (see PullOutcome::change).
Flatness flatness_change(const Flatness& before, const Flatness& after);

PullEffect pull_effect(const PullOutcome& outcome);

/// The pulls of one or more episodes, counted by effect.
struct PullTally {
  int improved = 0, wasted = 0, setback = 0, harmful = 0, unknown = 0;
  std::vector<double> grasp_errors_m;  ///< of the drag pulls, in order
  int pulls() const { return improved + wasted + setback + harmful + unknown; }
  void add(const PullOutcome& outcome);
  void add(const PullTally& other);
};

}  // namespace clothloop::app
