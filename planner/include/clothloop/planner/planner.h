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
  int wrinkle_rank = 0;                ///< the wrinkle it targets (1 = largest); 0 = none
};

/// The wrinkle analysis a planner method plans on: clustering for clustering, geometry for
/// every other method (geometry, and random and corner, which plan without wrinkles).
WrinkleMethod wrinkle_method_of(PlannerMethod method);

/// The strength in [0, 1] of the pull for `wrinkle` found by `method`'s analysis:
/// wrinkle_strength_mm_px / score_for_max, clamped. It sets force and drag distance linearly
/// between their minimum and maximum (make_action).
double pull_strength(const Wrinkle& wrinkle, PlannerMethod method, const PlannerParams& params);

/// The paper's greedy heuristic: take the top-scored wrinkle, its centre and endpoints along
/// the principal direction, the perpendicular bisector through the centre, its intersections
/// with the cloth border on both sides; grasp the intersection nearer the centre and pull
/// along the bisector away from the wrinkle. Nothing when there is no wrinkle.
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
