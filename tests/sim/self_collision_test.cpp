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
  // nearest below it, and rests on it (not floating, not squashed into it).
  const double dx = s.rest_spacing[0];
  const int crease_cols = int(std::ceil(M_PI * 0.005 / dx)) + 3;
  const int upper_from = s.mesh.cols / 2 + crease_cols, lower_to = s.mesh.cols / 2 - crease_cols;
  int compared = 0;
  for (int r = 0; r < s.mesh.rows; ++r)
    for (int cu = upper_from; cu < s.mesh.cols; ++cu) {
      const Eigen::Vector3d& upper = s.mesh.positions[size_t(s.mesh.node(r, cu))];
      int best = -1;
      double best_distance = INFINITY;
      for (int cl = 0; cl < lower_to; ++cl) {
        const double d = std::abs(s.mesh.positions[size_t(s.mesh.node(r, cl))].x() - upper.x());
        if (d < best_distance) best_distance = d, best = cl;
      }
      if (best < 0 || best_distance > dx) continue;
      const Eigen::Vector3d& lower = s.mesh.positions[size_t(s.mesh.node(r, best))];
      EXPECT_GT(upper.z(), lower.z() + 0.5 * scene.cloth.thickness) << "row " << r << " col " << cu;
      EXPECT_LT(upper.z() - lower.z(), 0.006) << "row " << r << " col " << cu;
      ++compared;
    }
  EXPECT_GT(compared, s.mesh.rows * (s.mesh.cols / 2 - crease_cols) / 2);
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
