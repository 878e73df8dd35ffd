// Cloth self-collision: a cloth folded in half settles as two layers that do not pass through
// each other, and the mesh checker that this relies on finds real intersections.
#include <gtest/gtest.h>

#include <cmath>

#include "clothloop/sim/physical_checks.h"  // folded_cloth
#include "clothloop/sim/simulator.h"
#include "mesh_checks.h"  // sim/src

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

TEST(MeshChecks, TriangleIntersectionCases) {
  using V = Eigen::Vector3d;
  const V a0(0, 0, 0), a1(1, 0, 0), a2(0, 1, 0);
  EXPECT_TRUE(sim_detail::triangles_intersect(a0, a1, a2, V(0.2, 0.2, -1), V(0.2, 0.2, 1), V(0.3, 0.9, 0.5)));
  EXPECT_FALSE(sim_detail::triangles_intersect(a0, a1, a2, V(0, 0, 0.01), V(1, 0, 0.01), V(0, 1, 0.01)));
  EXPECT_FALSE(sim_detail::triangles_intersect(a0, a1, a2, V(2, 2, -1), V(2, 2, 1), V(3, 2, 0)));
}

}  // namespace
}  // namespace clothloop
