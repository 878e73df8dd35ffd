// inspect_state: self-intersections, strain and residual speed of a state, against states
// built to have known values.
#include <gtest/gtest.h>

#include "clothloop/core/scene.h"
#include "clothloop/sim/physical_checks.h"
#include "clothloop/sim/state_report.h"

namespace clothloop {
namespace {

Scene small_scene() {
  Scene scene = default_scene();
  scene.cloth.resolution = {12, 12};
  return scene;
}

TEST(StateReport, FlatClothAtRestHasNothingToReport) {
  const StateReport r = inspect_state(flat_cloth(small_scene(), 0.0));
  EXPECT_EQ(r.nodes, 144);
  EXPECT_EQ(r.faces, 2 * 11 * 11);
  EXPECT_EQ(r.intersecting_triangle_pairs, 0);
  EXPECT_LT(r.max_strain, 1e-12);
  EXPECT_EQ(r.max_speed, 0.0);
}

TEST(StateReport, StretchAndSpeedAreMeasured) {
  ClothState s = flat_cloth(small_scene(), 0.0);
  for (auto& x : s.mesh.positions) x.x() *= 1.1;  // every x-link 10 % longer
  s.velocities[7] = {0.3, 0.4, 0.0};
  const StateReport r = inspect_state(s);
  EXPECT_NEAR(r.max_strain, 0.1, 1e-9);
  EXPECT_NEAR(r.max_strain_signed, 0.1, 1e-9);
  EXPECT_DOUBLE_EQ(r.max_speed, 0.5);
  EXPECT_DOUBLE_EQ(r.mean_speed, 0.5 / 144);
}

// A 12 × 12 grid has 11 × 12 links along x and as many along y.
TEST(StateReport, StretchAndCompressionAreMeasuredAndCountedApart) {
  ClothState s = flat_cloth(small_scene(), 0.0);
  for (auto& x : s.mesh.positions) x.x() *= 1.2, x.y() *= 0.95;  // x-links +20 %, y-links −5 %
  StateReport r = inspect_state(s);
  EXPECT_NEAR(r.max_stretch, 0.2, 1e-9);
  EXPECT_NEAR(r.max_compression, 0.05, 1e-9);
  EXPECT_EQ(r.stretched_links, 11 * 12);
  EXPECT_EQ(r.compressed_links, 0);  // within kReportedStrain

  s = flat_cloth(small_scene(), 0.0);
  for (auto& x : s.mesh.positions) x.y() *= 0.85;  // y-links −15 %
  r = inspect_state(s);
  EXPECT_NEAR(r.max_stretch, 0.0, 1e-9);
  EXPECT_NEAR(r.max_compression, 0.15, 1e-9);
  EXPECT_NEAR(r.max_strain_signed, -0.15, 1e-9);
  EXPECT_EQ(r.stretched_links, 0);
  EXPECT_EQ(r.compressed_links, 11 * 12);
}

TEST(StateReport, ALayerPushedThroughAnotherIsCounted) {
  const Scene scene = small_scene();
  ClothState folded = folded_cloth(scene, 0.005);
  EXPECT_EQ(inspect_state(folded).intersecting_triangle_pairs, 0);
  // Tilt the upper layer down away from the crease: near it the layer stays above the lower
  // one, at the far end it is 2 cm below, so the layers cross along a line.
  double lowest = 1e9, crease_x = -1e9;
  for (const auto& x : folded.mesh.positions) {
    lowest = std::min(lowest, x.z());
    crease_x = std::max(crease_x, x.x());
  }
  const double half = scene.cloth.size[0] / 2;
  for (auto& x : folded.mesh.positions)
    if (x.z() > lowest + 0.009) x.z() -= 0.03 * (crease_x - x.x()) / half;
  EXPECT_GT(inspect_state(folded).intersecting_triangle_pairs, 0);
}

}  // namespace
}  // namespace clothloop
