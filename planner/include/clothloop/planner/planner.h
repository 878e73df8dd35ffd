// The flattening planner (paper §3.4) and two baselines. It sees only what the camera sees —
// the height map (depth + camera) and the wrinkles perception found — never the simulator.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "clothloop/core/scene.h"
#include "clothloop/perception/height_map.h"
#include "clothloop/perception/perceive.h"
#include "clothloop/perception/wrinkle.h"

namespace clothloop {

/// One single-arm action: grasp the cloth border at a point and pull it along the table.
struct Action {
  PlannerMethod method = PlannerMethod::geometry;  ///< planner that chose it
  Eigen::Vector2d grasp_px{0, 0};      ///< grasp point in the depth image (u, v)
  Eigen::Vector2d grasp_xy{0, 0};      ///< the same point in the world, on the table plane (m)
  Eigen::Vector2d direction{1, 0};     ///< unit pull direction in the world table plane
  Eigen::Vector2d pull_end_px{0, 0};   ///< where the pull ends in the image (for overlays)
  double force = 0.0;                  ///< pull strength (N), clamped to [force_min, force_max]
  double distance = 0.0;               ///< pull length (m) for a kinematic (drag) execution
  std::optional<double> lift;          ///< how high a drag lifts the grasp (m); none: gripper.lift_height
  int wrinkle_rank = 0;                ///< the wrinkle it targets (1 = largest); 0 = none
};

/// The wrinkle analysis a planner method plans on: clustering for clustering, geometry for
/// every other method (geometry, and random and corner, which plan without wrinkles).
WrinkleMethod wrinkle_method_of(PlannerMethod method);

/// The strength in [0, 1] of the pull for `wrinkle` found by `method`'s analysis:
/// wrinkle_strength_mm_px / score_for_max, clamped. With `pull_sizing: strength` it sets force
/// and drag distance linearly between their minimum and maximum.
double pull_strength(const Wrinkle& wrinkle, PlannerMethod method, const PlannerParams& params);

/// The cloth a wrinkle holds (paper §3.4 measures each wrinkle's height and width "in order to
/// determine the optimal flattening force"), in metres. A ridge of height h over a base of
/// width w, modelled as a tent of two straight flanks, holds s = 2·sqrt((w/2)² + h²) − w more
/// cloth than its flat base: about 2h²/w for a low ridge, 2h − w for a fold standing up.
struct WrinkleSlack {
  double height_m = 0.0;
  double width_m = 0.0;
  double slack_m = 0.0;
};

/// Geometry wrinkles: the mean height and width of their triplets. Clustering wrinkles, which
/// measure neither: the spread of the height map over the wrinkle's pixels (90th minus 10th
/// percentile) and its mean width (pixel count / length px, times mm_per_px).
WrinkleSlack wrinkle_slack(const Wrinkle& wrinkle, const HeightMap& map);

/// Lift over a wrinkle under `pull_sizing: slack`: its height plus this clearance (m), at most
/// kMaxSlackLift, so the grasped border is carried over the ridge instead of through it.
inline constexpr double kSlackLiftClearance = 0.02;
inline constexpr double kMaxSlackLift = 0.10;

/// The paper's greedy heuristic: take the top-scored wrinkle, its centre and endpoints along
/// the principal direction, the perpendicular bisector through the centre, its intersections
/// with the cloth border on both sides; grasp the intersection nearer the centre and pull
/// along the bisector away from the wrinkle. The pull's size follows params.pull_sizing:
/// `strength` (the paper's) or `slack` (distance = wrinkle_slack, clamped to [pull_min,
/// pull_max], force in proportion, lift = height + kSlackLiftClearance). Nothing when there is
/// no wrinkle, unless the cloth runs out of the workspace (the image ends or the table does
/// beside at least 10 of its border pixels): then the pull that drags it back towards the middle,
/// if that is at least pull_min away (`wrinkle_rank` 0).
std::optional<Action> plan_heuristic(const HeightMap& map, const std::vector<Wrinkle>& wrinkles,
                                     const PlannerParams& params, PlannerMethod method);

/// Baseline: a random border pixel pulled outwards (away from the cloth centroid) with a
/// random strength; driven only by `seed`.
std::optional<Action> plan_random(const HeightMap& map, const PlannerParams& params, std::uint64_t seed);

/// Baseline after Willimon et al.: the highest border point pulled away from the cloth centroid
/// with force_max.
std::optional<Action> plan_corner(const HeightMap& map, const PlannerParams& params);

/// The world point (m) on the cloth surface seen at pixel `px`: the pixel's ray cut with the
/// plane `height` mm above the table.
Eigen::Vector3d pixel_to_world(const HeightMap& map, const Eigen::Vector2d& px, double height_mm);

}  // namespace clothloop
