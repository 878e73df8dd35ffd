// Cloth self-collision: a cloth folded in half settles as two layers that do not pass through
// each other, and the mesh checker that this relies on finds real intersections.
#include <gtest/gtest.h>

#include <cmath>

#include "clothloop/sim/physical_checks.h"  // folded_cloth
#include "clothloop/sim/simulator.h"
#include "contact_layer.h"  // sim/src
#include "mesh_checks.h"    // sim/src

namespace clothloop {
namespace {

TEST(SelfCollision, ClothFoldedInHalfSettlesAsTwoSeparateLayers) {
  const Scene scene = default_scene();
  const ClothState folded = folded_cloth(scene, 0.005);
  ASSERT_TRUE(sim_detail::self_intersections(folded.mesh).empty()) << "the initial fold must be clean";
  auto sim = make_simulator(scene, folded);
  settle(*sim, scene.sim);
  const ClothState s = sim->state();

  const auto intersections = sim_detail::self_intersections(s.mesh);
  EXPECT_TRUE(intersections.empty()) << intersections.size() << " intersecting pairs of triangles";

  // Where the layers overlap (away from the crease) every upper node lies above the lower node
  // nearest below it, and rests on it (not floating, not squashed into it). "Away" is beyond the
  // loop the fold opens into: the default cotton (bending length 25 mm) rises 32 mm over the
  // crease and touches down about 90 mm from it at dt 1/240 (47 mm high at 1/960), so the nodes
  // compared are those beyond the crease of a 30 mm radius. With Bullet's rigid shear links the
  // loop was small enough for the 5 mm crease of folded_cloth.
  const FoldLayers layers = measure_fold_layers(s, 0.03, scene.cloth.thickness);
  EXPECT_GT(layers.min_gap, 0.5 * scene.cloth.thickness);
  EXPECT_LT(layers.max_gap, 0.006);
  EXPECT_GT(layers.compared_nodes, layers.upper_nodes / 2);
}

TEST(SelfCollision, WithoutSelfCollisionTheFoldFallsThroughItself) {
  // The same fold with self-collision off: the upper layer falls through the lower one, which
  // the checker must see (so the test above can fail).
  Scene scene = default_scene();
  scene.cloth.self_collision = false;
  auto sim = make_simulator(scene, folded_cloth(scene, 0.005));
  run_for(*sim, 0.5);
  EXPECT_FALSE(sim_detail::self_intersections(sim->state().mesh).empty());
}

/// One contact-layer step of a node sliding over a triangle that lies on the table at rest: the
/// node ends the step `sink` (m) inside the layer distance over the face's centroid, having moved
/// `slide` (m) along x. Equal masses. Returns the positions; `stats` the passes' counters.
std::vector<Eigen::Vector3d> slide_over_a_layer_on_the_table(double table_friction, double cloth_friction,
                                                             bool table_support_slides, double slide, double sink,
                                                             sim_detail::SelfContactStats& stats) {
  using Eigen::Vector3d;
  sim_detail::ContactParams params;
  params.table_friction = table_friction;
  params.cloth_friction = cloth_friction;
  params.table_support_slides = table_support_slides;
  params.crossing_guard = false;  // the passes alone
  const double r = params.node_radius, h = params.layer_distance;
  // The face's nodes rest on the table; the upper node is far from them in the flat cloth.
  const std::vector<Vector3d> rest{{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}, {0.5, 0.5, 0}};
  sim_detail::ContactLayer layer({{0, 1, 2}}, rest, 0.01, params);
  const Vector3d centroid(0.01 / 3, 0.01 / 3, r);
  std::vector<Vector3d> start{{0, 0, r}, {0.01, 0, r}, {0, 0.01, r}, centroid + Vector3d(-slide, 0, h)};
  std::vector<Vector3d> x = start, v(4, Vector3d::Zero());
  x[3] = centroid + Vector3d(0, 0, h - sink);
  for (int k = 0; k < 3; ++k) x[size_t(k)].z() -= 1e-5;  // gravity's step into the table
  const std::vector<double> inverse_mass(4, 1.0);
  layer.apply(sim_detail::ParticleView{x, start, v, inverse_mass}, 1.0 / 240, 1.0);
  stats = layer.self_contact_stats();
  return x;
}

TEST(SelfCollision, ALayerOnTheTableTakesItsShareOfAContactSoThePassesExertNoHorizontalForce) {
  // The contact's friction slows the sliding node; its reaction goes into the layer beneath,
  // which the table then holds by friction against the load on it. Before, the layer lying on
  // the table did not move at all and the table took the reaction with no friction limit: a
  // net horizontal force the cloth could walk on (docs/contact.md "A heap that walked").
  sim_detail::SelfContactStats stats;
  slide_over_a_layer_on_the_table(0.8, 0.5, true, 0.002, 0.0005, stats);
  ASSERT_GT(stats.corrections, 0);
  EXPECT_NEAR(stats.momentum_dt.x(), 0, 1e-18);
  EXPECT_NEAR(stats.momentum_dt.y(), 0, 1e-18);
  EXPECT_GT(stats.momentum_dt.z(), 0) << "the table takes the normal part: the node is lifted";
  // The rule before: the friction's reaction went into the table.
  slide_over_a_layer_on_the_table(0.8, 0.5, false, 0.002, 0.0005, stats);
  EXPECT_LT(stats.momentum_dt.x(), -1e-6);
}

TEST(SelfCollision, TheLayerBeneathSlidesOnlyWhenTheClothFrictionBeatsTheTables) {
  // Coulomb on both interfaces: with μ_table (0.8) above μ_cloth (0.5) the table holds the lower
  // layer (static friction against the node's load), with μ_table 0.1 it slides along.
  sim_detail::SelfContactStats stats;
  const std::vector<Eigen::Vector3d> held = slide_over_a_layer_on_the_table(0.8, 0.5, true, 0.002, 0.0005, stats);
  const std::vector<Eigen::Vector3d> dragged = slide_over_a_layer_on_the_table(0.1, 0.5, true, 0.002, 0.0005, stats);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(held[size_t(k)].x(), k == 1 ? 0.01 : 0.0, 1e-15) << k;
    EXPECT_GT(dragged[size_t(k)].x(), (k == 1 ? 0.01 : 0.0) + 1e-6) << k;
  }
}

TEST(MeshChecks, TriangleIntersectionCases) {
  using V = Eigen::Vector3d;
  const V a0(0, 0, 0), a1(1, 0, 0), a2(0, 1, 0);
  EXPECT_TRUE(sim_detail::triangles_intersect(a0, a1, a2, V(0.2, 0.2, -1), V(0.2, 0.2, 1), V(0.3, 0.9, 0.5)));
  EXPECT_FALSE(sim_detail::triangles_intersect(a0, a1, a2, V(0, 0, 0.01), V(1, 0, 0.01), V(0, 1, 0.01)));
  EXPECT_FALSE(sim_detail::triangles_intersect(a0, a1, a2, V(2, 2, -1), V(2, 2, 1), V(3, 2, 0)));
}

}  // namespace
}  // namespace clothloop
