// Crumpled states are physically valid: seeded grasp-and-drop crumples of the default scene end
// with no intersecting triangle pairs, on both backends (the crossing guard, docs/contact.md).
// Minutes of simulation in all, so outside the sanitizer subset.
#include <gtest/gtest.h>

#include "bullet_simulator.h"  // sim/src: the contact layer's statistics
#include "contact_layer.h"
#include "crumple_fixture.h"

namespace clothloop {
namespace {

using testing::crumple_and_inspect;

TEST(CrumpleIntegrity, ThreeDropsLeaveNoIntersectingTriangles) {
  for (std::uint64_t seed : {1, 2}) {
    const StateReport r = crumple_and_inspect(default_scene(), 3, seed);
    EXPECT_EQ(r.intersecting_triangle_pairs, 0) << "seed " << seed;
  }
}

TEST(CrumpleIntegrity, MassSpringThreeDropsLeaveNoIntersectingTriangles) {
  Scene scene = default_scene();
  scene.sim.backend = SimBackend::massspring;
  const StateReport r = crumple_and_inspect(scene, 3, 1);
  EXPECT_EQ(r.intersecting_triangle_pairs, 0);
}

TEST(CrumpleIntegrity, WithoutTheGuardCrumplesIntersect) {
  // The guard is what keeps them clean: without it the same crumple intersects. Seed 2: since
  // the fabric's shear (session 10) seed 1's crumple without the guard does not fold onto itself
  // (seeds 1-4: 0, 147, 0 and 93 intersecting pairs).
  Scene scene = default_scene();
  scene.cloth.crossing_guard = false;
  EXPECT_GT(crumple_and_inspect(scene, 3, 2).intersecting_triangle_pairs, 0);
}

// Each drop carries the grasped node over the table's centre (docs/simulation.md "Crumpling"):
// a small cloth lying 0.4 m off centre, dropped once with no random move, lands around the
// centre (within the 0.14 m from its grasped node to its middle), where a drop that only moved
// the grasp by the random offset would leave it 0.26-0.54 m out. Before, runs of drops walked
// 3-8 % of crumples off the table.
TEST(Crumple, EachDropCarriesTheClothBackOverTheTable) {
  Scene scene = default_scene();
  scene.cloth.size = {0.2, 0.2};
  scene.cloth.resolution = {12, 12};
  scene.crumple.lateral = 0;
  ClothState off_centre = flat_cloth(scene, 0.0);
  for (Eigen::Vector3d& x : off_centre.mesh.positions) x.x() += 0.4;
  for (std::uint64_t seed : {1, 2}) {
    auto sim = make_simulator(scene, off_centre);
    crumple(*sim, scene, 1, seed);
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const Eigen::Vector3d& x : sim->state().mesh.positions) centre += x.head<2>();
    centre /= double(sim->state().size());
    EXPECT_LT(centre.norm(), 0.2) << "seed " << seed << ": centre at " << centre.transpose();
  }
}

// A crumpled cloth at rest stays at rest (docs/contact.md "Nodes that keep moving at rest"): the
// passes keep every pair on the side the guard keeps it on, so nodes in tight contacts are not
// pushed through a face by the passes and back by the guard every step. Before, the same crumple
// rebuilt the guard's broad phase on 203 of these 240 steps (nodes leaving their 1 mm margins),
// with 26 impacts a step and a mean node speed of 4.8 mm/s; now 2 broad phases, 5 impacts,
// 2 mm/s. Seed 2 since the drops recentre the cloth: 12 broad phases, 10 impacts a step (110
// and 16 without the kept sides). Seed 1 rebuilt it 320 times in 240 steps, with a few nodes in a
// period-3 cycle between the link solve and the guard, until the fabric's implicit shear of
// session 10 (now 3; docs/contact.md "Not every crumple is quiet").
TEST(CrumpleIntegrity, ACrumpledClothAtRestKeepsItsBroadPhase) {
  const Scene scene = default_scene();
  for (const std::uint64_t seed : {1, 2}) {
    auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
    crumple(*sim, scene, 3, seed);
    const sim_detail::ContactLayer* layer = sim_detail::bullet_contact_layer(*sim);
    ASSERT_NE(layer, nullptr);
    const sim_detail::GuardStats before = layer->guard_stats();
    const int steps = 240;  // 1 s
    for (int k = 0; k < steps; ++k) sim->step();
    const sim_detail::GuardStats& after = layer->guard_stats();
    EXPECT_LT(after.broad_phases - before.broad_phases, steps / 4) << "seed " << seed;
    EXPECT_LT(double(after.impacts - before.impacts) / steps, 12.0) << "seed " << seed;
    const StateReport r = inspect_state(sim->state());
    EXPECT_EQ(r.intersecting_triangle_pairs, 0) << "seed " << seed;
    EXPECT_LT(r.mean_speed, 0.0035) << "seed " << seed;  // m/s
  }
}

}  // namespace
}  // namespace clothloop
