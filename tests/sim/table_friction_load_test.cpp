// Friction on the table's top takes the normal load of a node with a squeezed link from the
// motion the step predicted before the backend's link solve (ContactParams::table_load_without_links):
// the push of a squeezed position-based link is its old strain undone in one step, not a load the
// cloth carries, and with it as load the link pinned its own end by friction. A link near its
// length still carries its load (a tent's flank its weight to the foot).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <vector>

#include "contact_layer.h"  // sim/src

namespace clothloop {
namespace {

using sim_detail::ContactLayer, sim_detail::ContactParams, sim_detail::Link, sim_detail::LinkKind,
    sim_detail::ParticleView;
using Eigen::Vector3d;

constexpr double kRadius = 0.001, kDt = 1.0 / 480, kMu = 0.8, kG = 9.81;

/// Gravity's fall over one step (m).
constexpr double kFall = kG * kDt * kDt;
/// The link's rest length (m) and its length at the start of the step when squeezed (36 % short).
constexpr double kRest = 0.0125, kSqueezed = 0.008;

/// One contact-layer step of node 0 resting on the top (x_start), linked to node 1 held
/// `length` above it. The backend predicted node 0 to fall by `fall` (gravity's by default; < 0:
/// no prediction given), and its link solve then moved it by `solve`. Returns node 0's position
/// after the table contact.
Vector3d step_node(const Vector3d& solve, double length = kSqueezed, double fall = kFall, bool load_without_links = true) {
  ContactParams params;
  params.node_radius = kRadius;
  params.table_friction = kMu;
  params.self_collision = false;
  params.table_load_without_links = load_without_links;
  ContactLayer layer({}, {Vector3d::Zero(), Vector3d(0, 0, kRest)}, 0.01, params);
  layer.set_table_link_rounds({Link{0, 1, kRest, LinkKind::kStructural}}, 0);
  const std::vector<Vector3d> start{Vector3d(0, 0, kRadius), Vector3d(0, 0, kRadius + length)};
  const std::vector<Vector3d> predicted{start[0] - Vector3d(0, 0, fall), start[1]};
  std::vector<Vector3d> x{start[0] + solve, start[1]}, v(2, Vector3d::Zero());
  const std::vector<double> inverse_mass{1.0, 0.0};
  layer.apply(ParticleView{x, start, v, inverse_mass, nullptr, fall >= 0 ? &predicted : nullptr}, kDt, 1.0);
  return x[0];
}

TEST(TableFrictionLoad, ASqueezedLinkPushingItsNodeIntoTheTableGivesItsFrictionNoLoad) {
  const Vector3d x = step_node({0.001, 0, -0.002});
  // Coulomb with gravity's load alone: the 1 mm slide is shortened by μ g dt².
  EXPECT_NEAR(x.x(), 0.001 - kMu * kFall, 1e-12);
  EXPECT_NEAR(x.y(), 0, 1e-15);
  EXPECT_NEAR(x.z(), kRadius, 1e-15) << "back on the top: the non-penetration is the same";
}

TEST(TableFrictionLoad, ALinkNearItsLengthCarriesItsLoad) {
  // 1 % short: the same 2 mm push is the load of the layers above (μ × 2 mm > the 1 mm slide).
  EXPECT_NEAR(step_node({0.001, 0, -0.002}, 0.99 * kRest).x(), 0, 1e-15);
}

TEST(TableFrictionLoad, WithTheRuleOffOrNoPredictionTheSqueezedLinkPinsItsNode) {
  EXPECT_NEAR(step_node({0.001, 0, -0.002}, kSqueezed, kFall, false).x(), 0, 1e-15);
  EXPECT_NEAR(step_node({0.001, 0, -0.002}, kSqueezed, -1).x(), 0, 1e-15) << "no prediction: the whole step's load";
}

TEST(TableFrictionLoad, GravitysLoadAloneIsTheSameUnderBothRules) {
  // No push: the solve's motion is the predicted fall plus a slide; both rules agree.
  const Vector3d solve(0.0001, 0, -kFall);
  const double coulomb = 0.0001 - kMu * kFall;
  EXPECT_NEAR(step_node(solve).x(), coulomb, 1e-12);
  EXPECT_NEAR(step_node(solve, kSqueezed, kFall, false).x(), coulomb, 1e-12);
}

TEST(TableFrictionLoad, TheLoadIsNeverMoreThanTheWholeSteps) {
  // Predicted to fall 2 mm (landing fast), held by the links to 0.5 mm: friction takes μ × 0.5 mm
  // off the 1 mm slide, not μ × 2 mm.
  EXPECT_NEAR(step_node({0.001, 0, -0.0005}, kSqueezed, 0.002).x(), 0.001 - kMu * 0.0005, 1e-12);
}

}  // namespace
}  // namespace clothloop
