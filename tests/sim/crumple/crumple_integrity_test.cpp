// Crumpled states are physically valid: seeded grasp-and-drop crumples of the default scene end
// with no intersecting triangle pairs, on both backends (the crossing guard, docs/contact.md).
// Minutes of simulation in all, so outside the sanitizer subset.
#include <gtest/gtest.h>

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
  // The guard is what keeps them clean: without it the same crumple intersects.
  Scene scene = default_scene();
  scene.cloth.crossing_guard = false;
  EXPECT_GT(crumple_and_inspect(scene, 3, 1).intersecting_triangle_pairs, 0);
}

}  // namespace
}  // namespace clothloop
