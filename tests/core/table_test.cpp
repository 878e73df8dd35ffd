// The table: the one place a scene's tilt becomes a pose (X_WT), its top plane and its box.
#include "clothloop/core/table.h"

#include <gtest/gtest.h>

#include <cmath>

namespace clothloop {
namespace {

TEST(Table, ASceneTableIsTiltedAboutWorldXAtTheOrigin) {
  TableParams params;
  params.size = {1.2, 0.8};
  params.tilt_deg = 30;
  params.friction = 0.4;
  const Table table(params);
  const double s = std::sin(M_PI / 6), c = std::cos(M_PI / 6);
  EXPECT_TRUE(table.normal_W().isApprox(Eigen::Vector3d(0, -s, c), 1e-15));
  EXPECT_DOUBLE_EQ(table.top_offset_W(), 0.0);
  EXPECT_DOUBLE_EQ(table.half_size[0], 0.6);
  EXPECT_DOUBLE_EQ(table.half_size[1], 0.4);
  EXPECT_DOUBLE_EQ(table.depth, 0.05);
  EXPECT_DOUBLE_EQ(table.friction, 0.4);
  // The top face's far corner: y_T = 0.4 m runs up the slope.
  const auto corners = table.corners_W();
  EXPECT_TRUE(corners[2].isApprox(Eigen::Vector3d(0.6, 0.4 * c, 0.4 * s), 1e-12));
  // The bottom face lies one depth below the top, along the normal.
  EXPECT_TRUE((corners[6] - corners[2]).isApprox(-0.05 * table.normal_W(), 1e-12));
}

TEST(Table, TheTopPlaneFollowsAGeneralPose) {
  Table table;
  table.X_WT.translation() = Eigen::Vector3d(0.1, 0.2, 0.7);
  EXPECT_DOUBLE_EQ(table.top_offset_W(), 0.7);  // z = 0.7 m
  EXPECT_TRUE(table.corners_W()[0].isApprox(Eigen::Vector3d(-0.5, -0.4, 0.7), 1e-12));
}

TEST(Table, DistanceInsideStopsAMarginShortOfTheEdge) {
  const Table table(TableParams{});  // 1.2 m × 1.2 m, untilted
  const Eigen::Vector3d x(1, 0, 0), diagonal = Eigen::Vector3d(1, 1, 0).normalized();
  EXPECT_DOUBLE_EQ(table.distance_inside({0.3, 0, 0}, x, 0.1), 0.1);              // well inside
  EXPECT_NEAR(table.distance_inside({0.5, 0, 0}, x, 0.1), 0.6 - 0.03 - 0.5, 1e-12);  // kWorkspaceMargin
  EXPECT_NEAR(table.distance_inside({0.5, 0, 0}, -x, 0.1, 0.02), 0.1, 1e-12);       // away from the edge
  EXPECT_DOUBLE_EQ(table.distance_inside({0.59, 0, 0}, x, 0.1), 0.0);              // already past it
  EXPECT_NEAR(table.distance_inside({0.5, 0.55, 0}, diagonal, 1.0), (0.57 - 0.55) * std::sqrt(2.0), 1e-12);
  // Tilted: distances are measured on the top face, in the table frame.
  TableParams tilted;
  tilted.tilt_deg = 60;
  const Table slope(tilted);
  const Eigen::Vector3d up_slope = slope.X_WT.linear() * Eigen::Vector3d(0, 1, 0);
  EXPECT_NEAR(slope.distance_inside(slope.X_WT * Eigen::Vector3d(0, 0.5, 0), up_slope, 1.0), 0.07, 1e-12);
}

}  // namespace
}  // namespace clothloop
