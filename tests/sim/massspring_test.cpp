// The paper's mass-spring backend (sim.backend: massspring) against the same analytic physics as
// the Bullet backend (physics_test.cpp, self_collision_test.cpp), plus what is its own: the
// spring band, velocity damping, the gripper's force mode, determinism. Each test would fail if
// the physics were wrong.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "clothloop/core/errors.h"
#include "cloth_links.h"          // sim/src
#include "massspring_simulator.h" // sim/src
#include "mesh_checks.h"          // sim/src
#include "physics_fixtures.h"

namespace clothloop {
namespace {

using fixtures::centre;
using fixtures::kG;

/// The default scene on the massspring backend, with a cloth of `nodes` × `nodes` (same size
/// and mass as the default): fewer nodes keep the tests fast where the physics allows.
Scene massspring_scene(int nodes = 40) {
  Scene scene = fixtures::scene_for(SimBackend::massspring);
  scene.cloth.resolution = {nodes, nodes};
  return scene;
}

TEST(MassSpringRest, FlatClothDroppedFromFiveCentimetresSettlesOnTheTable) {
  const Scene scene = massspring_scene(20);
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
  // It fell: gravity acts (5 cm take 0.1 s, settling at least that long).
  EXPECT_GT(settled.duration_s, 0.1);
}

TEST(MassSpringFriction, StaticFrictionHoldsTheClothOnATwentyDegreeSlopeWithMuHalf) {
  Scene scene = massspring_scene(20);
  auto sim = fixtures::cloth_on_slope(scene, 20.0, 0.5);  // tan 20° = 0.364 < 0.5: must stick
  const Eigen::Vector3d start = centre(sim->state());
  run_for(*sim, 2.0);
  EXPECT_LT((centre(sim->state()) - start).norm(), 0.005);
}

/// Mean acceleration (m/s²) of the cloth's centre over `duration` on a 20° slope, from s = a t²/2.
double sliding_acceleration(double mu, double duration, Eigen::Vector3d* direction = nullptr) {
  Scene scene = massspring_scene(20);
  auto sim = fixtures::cloth_on_slope(scene, 20.0, mu);
  const Eigen::Vector3d start = centre(sim->state());
  run_for(*sim, duration);
  const Eigen::Vector3d moved = centre(sim->state()) - start;
  if (direction) *direction = moved.normalized();
  return 2 * moved.norm() / (duration * duration);
}

TEST(MassSpringFriction, SlidingClothAcceleratesAsCoulombSays) {
  const double theta = 20.0 * M_PI / 180.0, mu = 0.2;
  Eigen::Vector3d direction;
  const double measured = sliding_acceleration(mu, 0.6, &direction);  // stays on the 1.2 m table
  const double expected = kG * (std::sin(theta) - mu * std::cos(theta));
  EXPECT_NEAR(measured, expected, 0.1 * expected);
  const Eigen::Vector3d down_slope(0, -std::cos(theta), -std::sin(theta));
  EXPECT_GT(direction.dot(down_slope), 0.99);
}

TEST(MassSpringFriction, FrictionlessTableGivesFreeSliding) {
  const double theta = 20.0 * M_PI / 180.0;
  EXPECT_NEAR(sliding_acceleration(0.0, 0.4), kG * std::sin(theta), 0.05 * kG * std::sin(theta));
}

TEST(MassSpringSelfCollision, ClothFoldedInHalfSettlesAsTwoSeparateLayers) {
  const Scene scene = massspring_scene(40);  // the layers need the fine mesh of the default cloth
  const double radius = 0.005;
  const ClothState folded = fixtures::folded_cloth(scene, radius);
  ASSERT_TRUE(sim_detail::self_intersections(folded.mesh).empty()) << "the initial fold must be clean";
  auto sim = make_simulator(scene, folded);
  settle(*sim, scene.sim);
  const ClothState s = sim->state();

  const auto intersections = sim_detail::self_intersections(s.mesh);
  EXPECT_TRUE(intersections.empty()) << intersections.size() << " intersecting pairs of triangles";

  // Where the layers overlap (away from the crease) every upper node lies above the lower node
  // nearest below it, and rests on it (not floating, not squashed into it).
  const FoldLayers layers = measure_fold_layers(s, radius, scene.cloth.thickness);
  EXPECT_GT(layers.min_gap, 0.5 * scene.cloth.thickness);
  EXPECT_LT(layers.max_gap, 0.006);
  EXPECT_GT(layers.compared_nodes, layers.upper_nodes / 2);
}

TEST(MassSpringSelfCollision, WithoutSelfCollisionTheFoldFallsThroughItself) {
  Scene scene = massspring_scene(40);
  scene.cloth.self_collision = false;
  auto sim = make_simulator(scene, fixtures::folded_cloth(scene, 0.005));
  run_for(*sim, 0.5);
  EXPECT_FALSE(sim_detail::self_intersections(sim->state().mesh).empty());
}

TEST(MassSpringDrag, CornerDraggedTenCentimetresAlongXEndsAtTheTarget) {
  const Scene scene = massspring_scene(20);
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  const ClothState start = sim->state();
  const int corner = scene.cloth.resolution[0] - 1;  // node (0, cols − 1): +x, −y
  const Eigen::Vector3d target = start.mesh.positions[size_t(corner)] + Eigen::Vector3d(0.10, 0, 0);
  double worst_strain = 0;
  const StepObserver watch = [&](const ClothSimulator& s) {
    worst_strain = std::max(worst_strain, max_structural_strain(s.state()));
  };
  execute_drag(*sim, scene.gripper, scene.cloth.thickness, start.mesh.positions[size_t(corner)].head<2>(), 0.0,
               {0.10, 0}, watch);
  EXPECT_LT(worst_strain, 0.30);
  EXPECT_GT(worst_strain, 0.0);
  settle(*sim, scene.sim);
  const ClothState end = sim->state();
  EXPECT_LT((end.mesh.positions[size_t(corner)] - target).norm(), 0.01);
  EXPECT_LT(max_structural_strain(end), 0.05);
  // The nearly inextensible cloth followed its corner: the opposite corner moved along +x too.
  const size_t far = end.size() - size_t(scene.cloth.resolution[0]);  // node (rows − 1, 0)
  EXPECT_GT((end.mesh.positions[far] - start.mesh.positions[far]).x(), 0.015);
}

/// A 16 × 16 cloth with soft structural springs (20 N/m, as in Provot's paper: the band, not the
/// spring, keeps the cloth from stretching): hanging, they alone would stretch about 18 %.
Scene hanging_scene() {
  Scene scene = massspring_scene(16);
  scene.massspring.structural_stiffness = 20;
  return scene;
}

TEST(MassSpringLimits, ClothHungByTwoCornersStaysWithinTheSpringBand) {
  const Scene scene = hanging_scene();
  const ClothState flat = flat_cloth(scene, 0.3);  // well above the table
  auto sim = make_simulator(scene, flat);
  const int cols = scene.cloth.resolution[0];
  sim->grasp({0, cols - 1});  // the two corners of row 0, held where they are
  run_for(*sim, 3.0);
  const ClothState s = sim->state();
  EXPECT_LT(sim->max_speed(), 0.02);
  // The cloth hangs: its free border fell far below the held one.
  EXPECT_LT(s.mesh.positions.back().z(), flat.mesh.positions.back().z() - 0.15);
  const MassSpringParams& p = scene.massspring;
  int at_band_edge = 0;
  for (const sim_detail::Link& link : sim_detail::cloth_links(s)) {
    const double limit = link.kind == SpringKind::kStructural ? p.structural_limit
                         : link.kind == SpringKind::kShear    ? p.shear_limit
                                                              : p.bending_limit;
    const double length = (s.mesh.positions[size_t(link.a)] - s.mesh.positions[size_t(link.b)]).norm();
    const double tolerance = 1e-4 * link.rest_length;
    EXPECT_LE(length, link.rest_length * (1 + limit) + tolerance) << link.a << "-" << link.b;
    EXPECT_GE(length, link.rest_length * (1 - limit) - tolerance) << link.a << "-" << link.b;
    if (link.kind == SpringKind::kStructural && length > link.rest_length * (1 + limit) - tolerance) ++at_band_edge;
  }
  // The band did the work near the corners (the springs alone would stretch further there).
  EXPECT_GT(at_band_edge, 0);
}

TEST(MassSpringLimits, WithoutTheBandTheHangingClothStretchesFurther) {
  // The same cloth with the band switched off: the corner springs stretch past the limit, so
  // the test above can fail.
  Scene scene = hanging_scene();
  scene.massspring.limit_iterations = 0;
  auto sim = make_simulator(scene, flat_cloth(scene, 0.3));
  sim->grasp({0, scene.cloth.resolution[0] - 1});
  run_for(*sim, 1.0);
  EXPECT_GT(max_structural_strain(sim->state()), scene.massspring.structural_limit + 0.01);
}

TEST(MassSpringDamping, HorizontalVelocityDecaysAsExpOfMinusDampingTimesT) {
  // A cloth in free flight well above the table: gravity is vertical and springs do not act on a
  // uniform motion, so only the damping changes the horizontal velocity.
  Scene scene = massspring_scene(10);
  scene.cloth.damping = 2.0;
  scene.cloth.fabric.air_drag = 0;  // the falling sheet's drag would bend it and turn its normals
  ClothState state = flat_cloth(scene, 1.0);
  for (auto& v : state.velocities) v = {0.3, -0.1, 0};
  auto sim = make_simulator(scene, state);
  run_for(*sim, 0.25);
  const double expected = std::exp(-2.0 * sim->time());
  for (const auto& v : sim->state().velocities) {
    // 1e-7: the conjugate-gradient solve of the bending system leaves round-off of that order
    EXPECT_NEAR(v.x(), 0.3 * expected, 1e-7);
    EXPECT_NEAR(v.y(), -0.1 * expected, 1e-7);
  }
  // Vertically it falls: v_z grows by about g per second (damped).
  EXPECT_LT(sim->state().velocities[0].z(), -0.5 * kG * 0.25);
}

/// The force-mode push of the physics tests on a 20 × 20 mass-spring cloth.
Eigen::Vector3d border_moved_by_force(const Eigen::Vector3d& force, double duration) {
  return fixtures::border_moved_by_force(massspring_scene(20), force, duration).moved;
}

// Issue 17: a push far beyond anything a cloth on a table takes stops as a blow-up in its
// first steps (the pushed nodes outrun kBlownUpSpeed), not after the contact layer spent tens
// of seconds on the tearing cloth.
TEST(MassSpringGripper, AHundredNewtonPushIsABlowUpInItsFirstSteps) {
  const fixtures::FailedPush push = fixtures::push_until_it_fails(massspring_scene(20), {-100, 0, 0}, 0.5);
  EXPECT_NE(push.message.find("blew up"), std::string::npos) << push.message;
  EXPECT_LE(push.time, 0.03) << push.message;
}

// A push that throws the cloth off the table ends once the cloth has fallen below the table:
// there is no floor, so settling would otherwise simulate its fall until settle_max_time.
TEST(MassSpringGripper, AClothPushedOffTheTableStopsWhenItHasFallen) {
  Scene scene = massspring_scene(20);
  scene.table.size = {0.6, 0.6};  // the cloth's border 5 cm from the table's
  scene.sim.settle_max_time = 5;
  const fixtures::FailedPush push = fixtures::push_until_it_fails(scene, {3, 0, 0}, 0.5);
  EXPECT_NE(push.message.find("fell off the table"), std::string::npos) << push.message;
  EXPECT_LT(push.time, 2.0) << push.message;
}

TEST(MassSpringGripper, ForceBelowTheClothsFrictionDoesNotSlideIt) {
  // μ·M·g = 0.8 · 0.1 kg · g = 0.78 N holds the nearly inextensible cloth.
  EXPECT_LT(border_moved_by_force({-0.5, 0, 0}, 0.2).norm(), 0.005);
}

TEST(MassSpringGripper, ForceAboveTheClothsFrictionSlidesItAlongTheForce) {
  const Eigen::Vector3d moved = border_moved_by_force({-1.2, 0, 0}, 0.2);
  EXPECT_LT(moved.x(), -0.05);
  EXPECT_GT(moved.x(), -0.3);
  EXPECT_LT(std::abs(moved.y()), 0.2 * std::abs(moved.x()));
}

TEST(MassSpringGripper, HeldNodesGoExactlyWhereTheyArePut) {
  const Scene scene = massspring_scene(10);
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  const Eigen::Vector3d before = sim->state().mesh.positions[5];
  sim->grasp({5});
  for (int k = 0; k < 24; ++k) {
    sim->move_grasped({0.001, 0.0005, 0.002});
    sim->step();
  }
  const Eigen::Vector3d moved = sim->state().mesh.positions[5] - before;
  EXPECT_LT((moved - 24 * Eigen::Vector3d(0.001, 0.0005, 0.002)).norm(), 1e-12);
  sim->release();
  run_for(*sim, 0.5);
  EXPECT_LT(sim->state().mesh.positions[5].z(), before.z() + 0.01);  // released: it fell back
}

TEST(MassSpringGripper, MasslessNodesArePinnedLikeInTheBulletBackend) {
  const Scene scene = massspring_scene(10);
  ClothState state = flat_cloth(scene, 0.3);
  state.masses[0] = 0;  // a pin
  auto sim = make_simulator(scene, state);
  sim->grasp({9});
  sim->move_grasped({0, 0, 0.01});
  sim->step();
  sim->release();
  run_for(*sim, 0.5);
  const ClothState s = sim->state();
  EXPECT_EQ(s.mesh.positions[0], state.mesh.positions[0]);
  EXPECT_EQ(s.velocities[0], Eigen::Vector3d::Zero());
  EXPECT_LT(s.mesh.positions[99].z(), state.mesh.positions[99].z() - 0.2);  // the rest hangs down
  EXPECT_TRUE(s.mesh.positions[5].allFinite());
}

TEST(MassSpringSolver, ImplicitSolveConvergesEveryStep) {
  const Scene scene = massspring_scene(20);
  auto sim = make_simulator(scene, flat_cloth(scene, 0.1));
  for (int k = 0; k < 100; ++k) {
    sim->step();
    const sim_detail::MassSpringStats* stats = sim_detail::massspring_stats(*sim);
    ASSERT_NE(stats, nullptr);
    ASSERT_LT(stats->last_cg_iterations, scene.massspring.cg_iterations) << "step " << k;
    ASSERT_LE(stats->last_relative_residual, scene.massspring.cg_tolerance * 1.0001) << "step " << k;
  }
}

TEST(MassSpringDeterminism, TwoSimulatorsFromTheSameStateAgreeBitForBit) {
  Scene scene = massspring_scene(20);
  ClothState start = flat_cloth(scene, 0.0);
  // A lifted and dropped corner: contact, self-collision and the band all work.
  auto a = make_simulator(scene, start), b = make_simulator(scene, start);
  for (ClothSimulator* sim : {a.get(), b.get()}) {
    sim->grasp({0});
    for (int k = 0; k < 60; ++k) {
      sim->move_grasped({0.001, 0.001, 0.002});
      sim->step();
    }
    sim->release();
    run_for(*sim, 0.5);
  }
  const ClothState sa = a->state(), sb = b->state();
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) {
    ASSERT_EQ(sa.mesh.positions[i], sb.mesh.positions[i]) << "node " << i;
    ASSERT_EQ(sa.velocities[i], sb.velocities[i]) << "node " << i;
  }
  EXPECT_NE(sa.mesh.positions[0], start.mesh.positions[0]);
}

// (An unknown backend name is refused where it is read: scene_test.cpp, cli_test.cpp.)
TEST(MassSpringBackend, BulletContactIsAnInputError) {
  Scene scene = massspring_scene(10);
  scene.sim.contact = TableContact::bullet;
  EXPECT_THROW(make_simulator(scene, flat_cloth(scene, 0.0)), InputError);
}

/// Lifts corner node 0 by 48 cm in 1 s, then holds it for 1 s: the cloth hangs and swings.
void lift_a_corner(ClothSimulator& sim) {
  sim.grasp({0});
  const int steps = int(std::lround(1.0 / sim.timestep()));
  for (int k = 0; k < steps; ++k) {
    sim.move_grasped({0, 0, 0.48 / steps});
    sim.step();
  }
  run_for(sim, 1.0);
}

TEST(MassSpringBackend, ExplicitIntegratorBeyondItsStabilityLimitStopsWithASimulationError) {
  // Too few substeps for the spring frequencies: the explicit run blows up, and the backend must
  // report it as SimulationError (not run on, not fail elsewhere). With its automatic substeps
  // the same motion runs through.
  Scene scene = massspring_scene(20);
  scene.massspring.integrator = MassSpringIntegrator::symplectic_euler;
  scene.sim.timestep = 1.0 / 240;  // the scene step the substep count and the constants were chosen at
  scene.massspring.substeps = 2;
  // The paper's per-spring constants: this is about the integrator's stability limit.
  scene.massspring.structural_stiffness = 300;
  scene.massspring.shear_stiffness = 30;
  scene.massspring.bending_stiffness = 1;
  auto unstable = make_simulator(scene, flat_cloth(scene, 0.0));
  EXPECT_THROW(lift_a_corner(*unstable), SimulationError);
  scene.massspring.substeps = 0;
  auto stable = make_simulator(scene, flat_cloth(scene, 0.0));
  EXPECT_NO_THROW(lift_a_corner(*stable));
  EXPECT_LT(max_structural_strain(stable->state()), scene.massspring.structural_limit + 0.01);
}

TEST(MassSpringBackend, ExplicitIntegratorIsStableWithItsAutomaticSubsteps) {
  Scene scene = massspring_scene(20);
  scene.massspring.integrator = MassSpringIntegrator::symplectic_euler;
  auto sim = make_simulator(scene, flat_cloth(scene, 0.05));
  const SettleResult settled = settle(*sim, scene.sim);
  EXPECT_GT(sim_detail::massspring_stats(*sim)->substeps, 1);
  for (const auto& x : sim->state().mesh.positions) {
    ASSERT_TRUE(x.allFinite());
    EXPECT_LE(x.z(), scene.cloth.thickness + 0.002);
  }
  EXPECT_LT(max_structural_strain(sim->state()), 0.05) << settled.max_speed;
}

}  // namespace
}  // namespace clothloop

namespace clothloop {
namespace {

using fixtures::cloth_over_edge;
using fixtures::deepest_inside_table;

TEST(MassSpringTableEdge, OverhangingPartHangsBesideTheTableNotInsideIt) {
  // The table is a box: 20 cm of cloth pushed over its edge hang down beside it, held by the
  // band over the edge, and no node ends inside the box.
  const Scene scene = massspring_scene(20);
  auto sim = make_simulator(scene, cloth_over_edge(scene, 0.2));
  run_for(*sim, 1.5);
  const ClothState s = sim->state();
  double lowest = 0;
  for (const auto& x : s.mesh.positions) lowest = std::min(lowest, x.z());
  EXPECT_LT(lowest, -0.1) << "the overhanging 20 cm should hang down";
  EXPECT_LT(deepest_inside_table(s, scene), 0.001);
  EXPECT_LT(max_structural_strain(s), scene.massspring.structural_limit + 0.01);
}

}  // namespace
}  // namespace clothloop
