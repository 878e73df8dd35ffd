// The Bullet cloth against analytic physics: rest on the table, Coulomb friction on a tilted
// table, a corner dragged along the table. Each test would fail if the physics were wrong.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "clothloop/core/scene.h"
#include "clothloop/sim/simulator.h"
#include "physics_fixtures.h"

namespace clothloop {
namespace {

using fixtures::centre;
using fixtures::kG;

TEST(Rest, FlatClothDroppedFromFiveCentimetresSettlesOnTheTable) {
  const Scene scene = default_scene();
  auto sim = make_simulator(scene, flat_cloth(scene, 0.05));
  const SettleResult settled = settle(*sim, scene.sim);
  EXPECT_TRUE(settled.settled) << "largest speed " << settled.max_speed;
  const ClothState s = sim->state();
  for (const auto& x : s.mesh.positions) {
    ASSERT_TRUE(x.allFinite());
    EXPECT_GE(x.z(), 0.0);
    EXPECT_LE(x.z(), scene.cloth.thickness + 0.002);
  }
  EXPECT_LT(max_structural_strain(s), 0.05);
}

/// A flat cloth at rest on a table tilted by `tilt_deg` with cloth–table friction `mu`.
/// No air damping: the analytic sliding law has none.
std::unique_ptr<ClothSimulator> cloth_on_slope(double tilt_deg, double mu, Scene& scene) {
  scene = default_scene();
  scene.table.tilt_deg = tilt_deg;
  scene.table.friction = mu;
  scene.cloth.damping = 0.0;
  return make_simulator(scene, flat_cloth(scene, 0.0));
}

TEST(Friction, StaticFrictionHoldsTheClothOnATwentyDegreeSlopeWithMuHalf) {
  Scene scene;
  auto sim = cloth_on_slope(20.0, 0.5, scene);  // tan 20° = 0.364 < 0.5: must stick
  const Eigen::Vector3d start = centre(sim->state());
  run_for(*sim, 2.0);
  EXPECT_LT((centre(sim->state()) - start).norm(), 0.005);
}

TEST(Friction, SlidingClothAcceleratesAsCoulombSays) {
  // 0.6 s keeps the cloth on the 1.2 m table (it slides about 0.27 m).
  const double theta = 20.0 * M_PI / 180.0, mu = 0.2, duration = 0.6;
  Scene scene;
  auto sim = cloth_on_slope(20.0, mu, scene);
  const Eigen::Vector3d start = centre(sim->state());
  run_for(*sim, duration);
  const double distance = (centre(sim->state()) - start).norm();
  const double measured = 2 * distance / (duration * duration);  // from s = a t² / 2
  const double expected = kG * (std::sin(theta) - mu * std::cos(theta));
  EXPECT_NEAR(measured, expected, 0.2 * expected) << "distance " << distance << " m";
  // The cloth slides down the slope: −y in the table frame tilted about +x.
  const Eigen::Vector3d down_slope(0, -std::cos(theta), -std::sin(theta));
  EXPECT_GT((centre(sim->state()) - start).normalized().dot(down_slope), 0.99);
}

TEST(Friction, FrictionlessTableGivesFreeSliding) {
  // Sanity check of the measurement above: with μ = 0 the cloth slides with g sin θ.
  const double theta = 20.0 * M_PI / 180.0, duration = 0.4;
  Scene scene;
  auto sim = cloth_on_slope(20.0, 0.0, scene);
  const Eigen::Vector3d start = centre(sim->state());
  run_for(*sim, duration);
  const double measured = 2 * (centre(sim->state()) - start).norm() / (duration * duration);
  EXPECT_NEAR(measured, kG * std::sin(theta), 0.05 * kG * std::sin(theta));
}

TEST(Drag, CornerDraggedTenCentimetresAlongXEndsAtTheTarget) {
  const Scene scene = default_scene();
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  const ClothState start = sim->state();
  // Node (0, cols − 1): the corner at +x, −y, so +x pulls it away from the cloth.
  const int corner = scene.cloth.resolution[0] - 1;
  const Eigen::Vector3d target = start.mesh.positions[corner] + Eigen::Vector3d(0.10, 0, 0);
  double worst_strain = 0;
  const StepObserver watch = [&](const ClothSimulator& s) {
    worst_strain = std::max(worst_strain, max_structural_strain(s.state()));
  };
  execute_drag(*sim, scene.gripper, scene.cloth.thickness, start.mesh.positions[corner].head<2>(), 0.0,
               {0.10, 0}, watch);
  EXPECT_LT(worst_strain, 0.30);
  // Released exactly at the target (the drag is kinematic) ...
  EXPECT_LT((sim->state().mesh.positions[corner] - target).norm(), 1e-6);
  settle(*sim, scene.sim);
  const ClothState end = sim->state();
  // ... and the cloth that was following it at the gripper's speed v slides on after the stop
  // and carries the corner with it, no further than a body sliding at v on the table stops in,
  // v² / (2 μ g) (16 mm for 0.5 m/s and μ 0.8; measured 13 mm with the shear stiffness of
  // cotton at dt 1/240, 8–15 mm for S 30–300 N/m at dt 1/240 and 1/480).
  const double v = scene.gripper.speed, mu = scene.table.friction;
  EXPECT_LT((end.mesh.positions[corner] - target).norm(), v * v / (2 * mu * kG));
  EXPECT_LT(max_structural_strain(end), 0.05);
  // The far corner did not follow: the pull was local, friction held the rest.
  // The cloth followed its corner (it is nearly inextensible): the opposite corner moved along
  // +x too, though less, as the cloth also swings round like a cloth pulled by a corner does.
  const size_t far = end.size() - size_t(scene.cloth.resolution[0]);  // node (rows − 1, 0)
  EXPECT_GT((end.mesh.positions[far] - start.mesh.positions[far]).x(), 0.015);
}

/// The force-mode push of the default cloth; it must settle afterwards.
Eigen::Vector3d border_moved_by_force(const Eigen::Vector3d& force, double duration) {
  const fixtures::ForcePush push = fixtures::border_moved_by_force(default_scene(), force, duration);
  EXPECT_TRUE(push.settled.settled) << "largest speed " << push.settled.max_speed;
  return push.moved;
}

// Issue 17: a push far beyond anything a cloth on a table takes stops as a blow-up in its
// first steps (the pushed nodes outrun kBlownUpSpeed), not after the contact layer spent tens
// of seconds on the tearing cloth.
TEST(Gripper, AHundredNewtonPushIsABlowUpInItsFirstSteps) {
  const fixtures::FailedPush push = fixtures::push_until_it_fails(default_scene(), {-100, 0, 0}, 0.5);
  EXPECT_NE(push.message.find("blew up"), std::string::npos) << push.message;
  EXPECT_LE(push.time, 0.03) << push.message;
}

// A push that throws the cloth off the table ends once the cloth has fallen below the table:
// there is no floor, so settling would otherwise simulate its fall until settle_max_time.
TEST(Gripper, AClothPushedOffTheTableStopsWhenItHasFallen) {
  Scene scene = default_scene();
  scene.cloth.resolution = {20, 20};  // the same cloth, coarser: the fall takes 1.5 s simulated
  scene.table.size = {0.6, 0.6};      // the cloth's border 5 cm from the table's
  scene.sim.settle_max_time = 5;
  const fixtures::FailedPush push = fixtures::push_until_it_fails(scene, {3, 0, 0}, 0.5);
  EXPECT_NE(push.message.find("fell off the table"), std::string::npos) << push.message;
  EXPECT_LT(push.time, 2.0) << push.message;
}

TEST(Gripper, ForceBelowTheClothsFrictionDoesNotSlideIt) {
  // The cloth is nearly inextensible, so a pull must overcome μ·M·g = 0.8 · 0.1 kg · g = 0.78 N.
  EXPECT_LT(border_moved_by_force({-0.5, 0, 0}, 0.2).norm(), 0.005);
}

TEST(Gripper, ForceAboveTheClothsFrictionSlidesItAlongTheForce) {
  // Net 1.2 − 0.78 N on 0.1 kg for 0.2 s, then sliding to rest: about 0.08 + 0.05 m.
  const Eigen::Vector3d moved = border_moved_by_force({-1.2, 0, 0}, 0.2);
  EXPECT_LT(moved.x(), -0.05);
  EXPECT_GT(moved.x(), -0.3);
  EXPECT_LT(std::abs(moved.y()), 0.2 * std::abs(moved.x()));
}

TEST(Settle, ReportsWhenTheTimeLimitStopsIt) {
  Scene scene = default_scene();
  scene.sim.settle_max_time = 0.05;  // a 5 cm drop takes 0.1 s to even land
  auto sim = make_simulator(scene, flat_cloth(scene, 0.05));
  const SettleResult r = settle(*sim, scene.sim);
  EXPECT_FALSE(r.settled);
  EXPECT_NEAR(r.duration_s, 0.05, scene.sim.timestep);
  EXPECT_GT(r.max_speed, scene.sim.settle_speed);
}

}  // namespace
}  // namespace clothloop
