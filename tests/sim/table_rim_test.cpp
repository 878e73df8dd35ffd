// The table's rim pushes on the cloth's links, not only on its nodes: a link whose ends lie
// outside the table box may not cut through its edge or corner (contact_layer.cpp,
// resolve_rim_contact). Without this a cloth draped over an edge hangs from links stretched
// across the rim, and the corners of a small table overstretch them.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "clothloop/core/scene.h"
#include "clothloop/sim/simulator.h"
#include "contact_layer.h"  // sim/src
#include "physics_fixtures.h"

namespace clothloop {
namespace {

using sim_detail::ContactLayer, sim_detail::ContactParams, sim_detail::Link, sim_detail::LinkKind,
    sim_detail::ParticleView;
using Eigen::Vector3d;

constexpr double kHalf = 0.1, kRadius = 0.001, kDt = 1.0 / 240;

/// Distance from x to the table box (half size kHalf, top z = 0, 5 cm deep); 0 inside.
double distance_to_table(const Vector3d& x) {
  const Vector3d lo(-kHalf, -kHalf, -0.05), hi(kHalf, kHalf, 0.0);
  return (x - x.cwiseMax(lo).cwiseMin(hi)).norm();
}

/// Closest approach of segment a–b to the table box, sampled at 10^4 points.
double segment_distance_to_table(const Vector3d& a, const Vector3d& b) {
  double closest = INFINITY;
  for (int k = 0; k <= 10000; ++k) closest = std::min(closest, distance_to_table(a + (k / 1e4) * (b - a)));
  return closest;
}

/// One contact-layer step of a single link a–b at rest (x = x_start) on a 0.2 m table, with
/// the layer's link rounds at the edge (kEdgeLinkRounds).
std::vector<Vector3d> step_link(const Vector3d& a, const Vector3d& b, std::vector<double> inverse_mass = {1, 1}) {
  ContactParams params;
  params.node_radius = kRadius;
  params.table_half_size = {kHalf, kHalf};
  params.self_collision = false;
  ContactLayer layer({}, {a, b}, 0.01, params);
  layer.set_table_link_rounds({Link{0, 1, (b - a).norm(), LinkKind::kStructural}}, sim_detail::kEdgeLinkRounds);
  std::vector<Vector3d> x{a, b}, v(2, Vector3d::Zero());
  const std::vector<Vector3d> start = x;
  layer.apply(ParticleView{x, start, v, inverse_mass}, kDt, 1.0);
  return x;
}

TEST(TableRim, ALinkAcrossTheRimIsPushedOutOfItAlongTheBisector) {
  // One end on the top 2 mm from the +x edge, the other beside the side face level with the
  // top: the straight link between them passes 0.3 mm above the rim, closer than the node
  // radius (1 mm) that keeps the cloth off the table.
  const Vector3d top(kHalf - 0.002, 0, kRadius), side(kHalf + kRadius, 0, 0.0);
  ASSERT_LT(segment_distance_to_table(top, side), 0.5 * kRadius) << "set-up: the link must touch the rim";
  const std::vector<Vector3d> x = step_link(top, side);
  EXPECT_GE(segment_distance_to_table(x[0], x[1]), 0.99 * kRadius);
  // Both ends (equal masses) moved out, up and away from the table, as the rim pushes.
  for (int k : {0, 1}) {
    const Vector3d moved = x[size_t(k)] - (k == 0 ? top : side);
    EXPECT_GT(moved.x(), 0) << k;
    EXPECT_GT(moved.z(), 0) << k;
    EXPECT_NEAR(moved.y(), 0, 1e-12) << k;
  }
}

TEST(TableRim, ALinkThroughACornerLeavesTheBoxAndAHeldEndStaysPut) {
  // Across the corner (+x, +y) 5 mm below the top: both ends outside the box, the middle
  // 2 mm inside it. The first end is held (the gripper): only the free end moves.
  const Vector3d a(kHalf - 0.004, kHalf + 0.002, -0.005), b(kHalf + 0.002, kHalf - 0.004, -0.005);
  ASSERT_NEAR(distance_to_table(a), 0.002, 1e-12);
  ASSERT_EQ(segment_distance_to_table(a, b), 0.0) << "set-up: the link must pass through the box";
  const std::vector<Vector3d> x = step_link(a, b, {0, 1});
  EXPECT_EQ(x[0], a);
  EXPECT_GE(segment_distance_to_table(x[0], x[1]), 0.99 * kRadius);
}

TEST(TableRim, LinksOnTheTopOrBesideOneSideAreLeftAlone) {
  const Vector3d on_top_a(0.05, 0, kRadius), on_top_b(kHalf - 0.0005, 0, kRadius);
  const Vector3d hanging_a(kHalf + kRadius, 0, -0.002), hanging_b(kHalf + kRadius, 0, -0.012);
  EXPECT_EQ(step_link(on_top_a, on_top_b), (std::vector<Vector3d>{on_top_a, on_top_b}));
  EXPECT_EQ(step_link(hanging_a, hanging_b), (std::vector<Vector3d>{hanging_a, hanging_b}));
}

TEST(TableRim, ADrapedClothWrapsTheRimInsteadOfCuttingIt) {
  // 20 cm of the default cloth over the +x edge, settled: no link passes inside the table
  // by more than a tenth of the node radius (half the thickness) (before the rim contact: several millimetres).
  const Scene scene = default_scene();
  auto sim = make_simulator(scene, fixtures::cloth_over_edge(scene, 0.2));
  run_for(*sim, 1.0);
  EXPECT_LT(fixtures::deepest_link_inside_table(sim->state(), scene), 0.05 * scene.cloth.thickness);
}

}  // namespace
}  // namespace clothloop
