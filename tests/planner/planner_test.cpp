// The greedy heuristic of paper §3.4 on synthetic wrinkles with a known answer, and the
// baselines.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "clothloop/planner/planner.h"

namespace clothloop {
namespace {

/// A flat 1 mm cloth covering pixels [u0, u1] × [v0, v1], seen by the default camera 1 m above
/// the table.
HeightMap rectangle_cloth(int u0, int u1, int v0, int v1) {
  HeightMap map;
  map.camera = Camera::looking_down(1.0);
  map.table.normal = {0, 0, -1};  // camera frame: the table is 1 m ahead, its normal faces the camera
  map.table.offset = -1.0;
  map.mm_per_px = 1000.0 / 525.0;
  map.height_mm = cv::Mat1f(480, 640, 0.0f);
  map.mask = cv::Mat1b(480, 640, uchar(0));
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) {
      map.mask(v, u) = 255;
      map.height_mm(v, u) = 1.0f;
    }
  return map;
}

Wrinkle straight_wrinkle(Eigen::Vector2d a, Eigen::Vector2d b, double score) {
  Wrinkle w;
  w.endpoints_px = {a, b};
  w.centre_px = (a + b) / 2;
  w.direction_px = (b - a).normalized();
  w.score = score;
  return w;
}

TEST(Heuristic, GraspsTheNearerBorderOnTheBisectorAndPullsAway) {
  const HeightMap map = rectangle_cloth(170, 470, 90, 390);
  // A horizontal wrinkle at v = 200: the bisector is vertical; the border above (v = 90) is
  // nearer than the one below (v = 390).
  const std::vector<Wrinkle> wrinkles{straight_wrinkle({250, 200}, {350, 200}, 500)};
  const auto action = plan_heuristic(map, wrinkles, PlannerParams{}, PlannerMethod::geometry);
  ASSERT_TRUE(action.has_value());
  EXPECT_NEAR(action->grasp_px.x(), 300, 1.0);
  EXPECT_NEAR(action->grasp_px.y(), 90, 1.0);
  // Image up is world +y: the pull points along +y, perpendicular to the wrinkle (world x).
  EXPECT_NEAR(action->direction.x(), 0.0, 1e-6);
  EXPECT_NEAR(action->direction.y(), 1.0, 1e-6);
  const Eigen::Vector3d grasp_world = pixel_to_world(map, {300, 90}, 1.0);
  EXPECT_NEAR(action->grasp_xy.x(), grasp_world.x(), 1e-9);
  EXPECT_NEAR(action->grasp_xy.y(), (239.5 - 90) / 525.0 * 0.999, 1e-3);
  EXPECT_EQ(action->wrinkle_rank, 1);
}

TEST(Heuristic, DiagonalWrinkleIsPulledPerpendicularlyAwayFromItsCentre) {
  const HeightMap map = rectangle_cloth(120, 520, 40, 440);
  const Wrinkle w = straight_wrinkle({300, 260}, {360, 200}, 800);  // 45° in the image
  const auto action = plan_heuristic(map, {w}, PlannerParams{}, PlannerMethod::geometry);
  ASSERT_TRUE(action.has_value());
  // The grasp lies on the bisector through the centre, on the cloth border.
  const Eigen::Vector2d along = w.direction_px, offset = action->grasp_px - w.centre_px;
  EXPECT_LT(std::abs(offset.normalized().dot(along)), 0.02);
  const int u = int(std::lround(action->grasp_px.x())), v = int(std::lround(action->grasp_px.y()));
  const bool at_border = u <= 121 || u >= 519 || v <= 41 || v >= 439;
  EXPECT_TRUE(at_border) << action->grasp_px.transpose();
  // World direction: perpendicular to the wrinkle and pointing away from it.
  const Eigen::Vector2d a = pixel_to_world(map, w.endpoints_px[0], 1).head<2>();
  const Eigen::Vector2d b = pixel_to_world(map, w.endpoints_px[1], 1).head<2>();
  const Eigen::Vector2d centre = pixel_to_world(map, w.centre_px, 1).head<2>();
  EXPECT_LT(std::abs(action->direction.dot((b - a).normalized())), 1e-6);
  EXPECT_GT(action->direction.dot(action->grasp_xy - centre), 0.0);
}

TEST(Heuristic, TargetsTheTopScoredWrinkleAndScalesTheForceWithItsScore) {
  const HeightMap map = rectangle_cloth(170, 470, 90, 390);
  PlannerParams params;
  params.force_min = 1.0;
  params.force_max = 3.0;
  params.score_for_max = 1000.0;
  const std::vector<Wrinkle> wrinkles{straight_wrinkle({200, 150}, {260, 150}, 250),
                                      straight_wrinkle({300, 300}, {300, 360}, 500)};
  const auto action = plan_heuristic(map, wrinkles, params, PlannerMethod::geometry);
  ASSERT_TRUE(action.has_value());
  EXPECT_EQ(action->wrinkle_rank, 2);
  EXPECT_NEAR(action->force, 2.0, 1e-12);  // half of score_for_max: halfway between the clamps
  EXPECT_NEAR(action->distance, (params.pull_min + params.pull_max) / 2, 1e-12);
  // The vertical wrinkle at u = 300: the nearer border along u is the left one (u = 170).
  EXPECT_NEAR(action->grasp_px.x(), 170, 1.0);
  EXPECT_LT(action->direction.x(), -0.999);
  const std::vector<Wrinkle> huge{straight_wrinkle({200, 150}, {260, 150}, 1e6)};
  EXPECT_DOUBLE_EQ(plan_heuristic(map, huge, params, PlannerMethod::geometry)->force, 3.0);  // clamped
}

TEST(Heuristic, NoWrinkleMeansNoAction) {
  EXPECT_FALSE(plan_heuristic(rectangle_cloth(170, 470, 90, 390), {}, PlannerParams{}, PlannerMethod::geometry));
}

/// The pull planned for `map`'s cloth with no wrinkle drags it back: from its centroid (px)
/// towards the middle of the view.
void expect_recentred_towards_middle(const HeightMap& map, const Eigen::Vector2d& centroid_px) {
  const auto action = plan_heuristic(map, {}, PlannerParams{}, PlannerMethod::geometry);
  ASSERT_TRUE(action.has_value());
  EXPECT_EQ(action->wrinkle_rank, 0);
  EXPECT_GE(action->distance, PlannerParams{}.pull_min);
  EXPECT_LE(action->distance, PlannerParams{}.pull_max);
  const Eigen::Vector2d toward =
      (pixel_to_world(map, {319.5, 239.5}, 0) - pixel_to_world(map, centroid_px, 0)).head<2>().normalized();
  EXPECT_GT(action->direction.dot(toward), 0.999);
  EXPECT_TRUE(map.mask(int(action->grasp_px.y()), int(action->grasp_px.x())));  // grasped on the cloth
}

TEST(Heuristic, WithNoWrinkleAClothRunningOutOfTheViewIsDraggedBackInsteadOfHalting) {
  // Flat, but cut by the image's top edge: the part beyond it is unseen, so not known flat.
  expect_recentred_towards_middle(rectangle_cloth(170, 470, 0, 200), {320, 100});
}

TEST(Heuristic, WithNoWrinkleAClothRunningOffTheSeenTableIsDraggedBack) {
  // The table (and so the depth) ends at u = 560, where the cloth does too.
  HeightMap map = rectangle_cloth(300, 560, 100, 380);
  map.height_mm.colRange(561, 640).setTo(std::numeric_limits<float>::quiet_NaN());
  expect_recentred_towards_middle(map, {430, 240});
}

TEST(Heuristic, DropoutsAlongTheClothsEdgeAreNotTheEndOfTheTable) {
  // A band of 2 px without depth all round the cloth (the Kinect model drops out pixels at depth
  // edges) with the table seen beyond it: no wrinkle, nothing to do.
  HeightMap map = rectangle_cloth(170, 470, 90, 390);
  for (int v = 88; v <= 392; ++v)
    for (int u = 168; u <= 472; ++u)
      if (!map.mask(v, u)) map.height_mm(v, u) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(plan_heuristic(map, {}, PlannerParams{}, PlannerMethod::geometry));
}

TEST(Heuristic, AClothWiderThanTheViewAndCentredInItIsNotPulledToAndFro) {
  // Cut on both sides, its centroid 5 px (about 1 cm) from the middle: less than pull_min.
  EXPECT_FALSE(plan_heuristic(rectangle_cloth(0, 639, 70, 420), {}, PlannerParams{}, PlannerMethod::geometry));
}

TEST(Heuristic, AFewPixelsAtTheImageEdgeDoNotMakeAPull) {
  // A corner of the cloth touches the image's top edge along 5 px only.
  HeightMap map = rectangle_cloth(170, 470, 20, 300);
  for (int v = 0; v < 20; ++v)
    for (int u = 300; u < 305; ++u) map.mask(v, u) = 255, map.height_mm(v, u) = 1.0f;
  EXPECT_FALSE(plan_heuristic(map, {}, PlannerParams{}, PlannerMethod::geometry));
}

/// `map` with no data (NaN height: neither table nor cloth) in image rows v < v_end.
void blank_rows_above(HeightMap& map, int v_end) {
  map.height_mm.rowRange(0, v_end).setTo(std::numeric_limits<float>::quiet_NaN());
}

/// The workspace tests' pulls: drags of 2–12 cm, whatever the defaults, so that a full pull is
/// 0.12 m ≈ 63 px in the default camera and the synthetic margins below are sized to it.
PlannerParams workspace_params() {
  PlannerParams params;
  params.pull_min = 0.02;
  params.pull_max = 0.12;
  return params;
}

TEST(Heuristic, PullLeavingTheWorkspaceIsReplacedByTheFartherBorder) {
  // The nearer border (v = 40) is 60 px above the wrinkle; a full pull from it (0.12 m ≈ 63 px
  // up) would end beyond the table, which the camera shows ending at v = 20.
  HeightMap map = rectangle_cloth(170, 470, 40, 300);
  blank_rows_above(map, 20);
  const std::vector<Wrinkle> wrinkles{straight_wrinkle({250, 100}, {350, 100}, 2000)};
  const auto action = plan_heuristic(map, wrinkles, workspace_params(), PlannerMethod::geometry);
  ASSERT_TRUE(action.has_value());
  EXPECT_NEAR(action->grasp_px.y(), 300, 1.0);      // the farther border
  EXPECT_NEAR(action->direction.y(), -1.0, 1e-6);  // pulled down the image, still away from the wrinkle
  EXPECT_NEAR(action->distance, workspace_params().pull_max, 1e-12);
  EXPECT_EQ(action->wrinkle_rank, 1);
}

TEST(Heuristic, WithTheWorkspaceAroundTheNearerBorderItsPullIsKept) {
  HeightMap map = rectangle_cloth(170, 470, 100, 300);  // 100 px of table above the cloth
  const std::vector<Wrinkle> wrinkles{straight_wrinkle({250, 160}, {350, 160}, 2000)};
  const auto action = plan_heuristic(map, wrinkles, workspace_params(), PlannerMethod::geometry);
  ASSERT_TRUE(action.has_value());
  EXPECT_NEAR(action->grasp_px.y(), 100, 1.0);
  EXPECT_NEAR(action->direction.y(), 1.0, 1e-6);
}

TEST(Heuristic, WhenNoPullFitsTheFurthestReachingOneIsShortened) {
  // Cloth and table fill rows 30..450 only: a full 63 px pull fits on neither side.
  HeightMap map = rectangle_cloth(170, 470, 60, 420);
  blank_rows_above(map, 30);
  map.height_mm.rowRange(451, 480).setTo(std::numeric_limits<float>::quiet_NaN());
  const std::vector<Wrinkle> wrinkles{straight_wrinkle({250, 200}, {350, 200}, 2000)};
  const auto action = plan_heuristic(map, wrinkles, workspace_params(), PlannerMethod::geometry);
  ASSERT_TRUE(action.has_value());
  EXPECT_LT(action->distance, workspace_params().pull_max);
  EXPECT_GE(action->distance, workspace_params().pull_min);
  // The end of the shortened pull stays inside the workspace.
  EXPECT_GE(action->pull_end_px.y(), 30.0);
  EXPECT_LE(action->pull_end_px.y(), 450.0);
}

TEST(Heuristic, APullThatWouldPushAnotherPartOfTheClothOutOfTheWorkspaceIsReplaced) {
  // The cloth (rows 100..300) has a tab reaching up to row 40 beside the grasp. The nearer
  // border's full pull (63 px up from row 100) keeps its own end in the workspace (rows >= 20),
  // but it would push the tab 63 px up with it, out of the view and off the table: so the
  // farther border is pulled instead.
  HeightMap map = rectangle_cloth(170, 470, 100, 300);
  for (int v = 40; v < 100; ++v)
    for (int u = 400; u <= 470; ++u) map.mask(v, u) = 255, map.height_mm(v, u) = 1.0f;
  blank_rows_above(map, 20);
  const std::vector<Wrinkle> wrinkles{straight_wrinkle({200, 150}, {300, 150}, 2000)};
  const auto action = plan_heuristic(map, wrinkles, workspace_params(), PlannerMethod::geometry);
  ASSERT_TRUE(action.has_value());
  EXPECT_NEAR(action->grasp_px.y(), 300, 1.0);
  EXPECT_NEAR(action->direction.y(), -1.0, 1e-6);
  EXPECT_NEAR(action->distance, workspace_params().pull_max, 1e-12);
  // Without the tab the nearer border's pull fits (the test above can fail).
  HeightMap plain = rectangle_cloth(170, 470, 100, 300);
  blank_rows_above(plain, 20);
  EXPECT_NEAR(plan_heuristic(plain, wrinkles, workspace_params(), PlannerMethod::geometry)->grasp_px.y(), 100, 1.0);
}

TEST(Heuristic, WhenNoWrinklesPullFitsTheClothIsDraggedBackTowardsTheMiddle) {
  // The cloth fills the view's height (rows 20..460 of a workspace 10..470) at its left: neither
  // end of a horizontal wrinkle's vertical bisector leaves room for pull_min. The cloth is
  // grasped at its border nearest the middle and dragged towards it, by pull_max (its centroid
  // is 210 px, about 0.4 m, from the middle).
  HeightMap map = rectangle_cloth(20, 200, 20, 460);
  blank_rows_above(map, 10);
  map.height_mm.rowRange(471, 480).setTo(std::numeric_limits<float>::quiet_NaN());
  const std::vector<Wrinkle> wrinkles{straight_wrinkle({60, 240}, {160, 240}, 2000)};
  const auto action = plan_heuristic(map, wrinkles, workspace_params(), PlannerMethod::geometry);
  ASSERT_TRUE(action.has_value());
  EXPECT_EQ(action->wrinkle_rank, 0);
  EXPECT_NEAR(action->grasp_px.x(), 200, 1.0);
  const Eigen::Vector2d toward =
      (pixel_to_world(map, {319.5, 239.5}, 0) - pixel_to_world(map, {110, 240}, 0)).head<2>().normalized();
  EXPECT_GT(action->direction.dot(toward), 0.999);
  EXPECT_NEAR(action->distance, workspace_params().pull_max, 1e-12);
}

TEST(Baselines, CornerPullsTheHighestBorderPointAwayFromTheCentroid) {
  HeightMap map = rectangle_cloth(170, 470, 90, 390);
  map.height_mm(390, 470) = 30.0f;  // a raised corner (bottom right in the image)
  const auto action = plan_corner(map, PlannerParams{});
  ASSERT_TRUE(action.has_value());
  EXPECT_EQ(action->grasp_px, Eigen::Vector2d(470, 390));
  EXPECT_GT(action->direction.x(), 0.5);   // image right = world +x
  EXPECT_LT(action->direction.y(), -0.5);  // image down = world −y
}

TEST(Baselines, RandomPullIsOnTheBorderOutwardsAndDeterministic) {
  const HeightMap map = rectangle_cloth(170, 470, 90, 390);
  const auto a = plan_random(map, PlannerParams{}, 11), b = plan_random(map, PlannerParams{}, 11);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->grasp_px, b->grasp_px);
  const Eigen::Vector2d g = a->grasp_px;
  EXPECT_TRUE(g.x() == 170 || g.x() == 470 || g.y() == 90 || g.y() == 390);
  const Eigen::Vector2d centre = pixel_to_world(map, {320, 240}, 1).head<2>();
  EXPECT_GT(a->direction.dot(a->grasp_xy - centre), 0.0);
}

}  // namespace
}  // namespace clothloop
