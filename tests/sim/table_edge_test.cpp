// The table is a box, not an infinite plane: cloth hanging over an edge meets its side face.
// Pulling such a cloth back onto the table must slide it up over the edge, not lift the
// hanging nodes onto the top (where friction would freeze them and tear the cloth).
#include <gtest/gtest.h>

#include <cmath>

#include "clothloop/core/scene.h"
#include "clothloop/sim/simulator.h"

namespace clothloop {
namespace {

/// The default cloth with its centre `overhang` metres beyond the +x table edge... minus:
/// `overhang` is how much of the cloth's width lies beyond the edge before it drops.
ClothState cloth_over_edge(const Scene& scene, double overhang) {
  ClothState state = flat_cloth(scene, 0.0);
  const double shift = scene.table.size[0] / 2 - scene.cloth.size[0] / 2 + overhang;
  for (auto& x : state.mesh.positions) x.x() += shift;
  return state;
}

/// Deepest a node lies inside the table box (m); ≤ 0 when none is inside.
double deepest_inside_table(const ClothState& s, const Scene& scene) {
  const double hx = scene.table.size[0] / 2, hy = scene.table.size[1] / 2;
  double deepest = 0;
  for (const auto& x : s.mesh.positions) {
    const double depth = std::min({hx - std::abs(x.x()), hy - std::abs(x.y()), -x.z()});
    deepest = std::max(deepest, depth);
  }
  return deepest;
}

TEST(TableEdge, OverhangingPartHangsBesideTheTableNotInsideIt) {
  const Scene scene = default_scene();
  auto sim = make_simulator(scene, cloth_over_edge(scene, 0.2));
  run_for(*sim, 1.5);
  const ClothState s = sim->state();
  double lowest = 0;
  for (const auto& x : s.mesh.positions) lowest = std::min(lowest, x.z());
  EXPECT_LT(lowest, -0.1) << "the overhanging 20 cm should hang down";
  EXPECT_LT(deepest_inside_table(s, scene), 0.001);
  EXPECT_LT(max_structural_strain(s), 0.1);
}

TEST(TableEdge, HangingClothPulledBackSlidesOverTheEdgeWithoutTearing) {
  const Scene scene = default_scene();
  auto sim = make_simulator(scene, cloth_over_edge(scene, 0.2));
  run_for(*sim, 1.5);
  // Grasp the middle of the border that lies on the table and pull it 15 cm away from the
  // edge: the hanging part is dragged back up over the edge.
  const double inner_edge_x = scene.table.size[0] / 2 + 0.2 - scene.cloth.size[0];
  execute_drag(*sim, scene.gripper, scene.cloth.thickness, {inner_edge_x + 0.01, 0.0}, 0.05, {-0.15, 0.0});
  settle(*sim, scene.sim);
  const ClothState s = sim->state();
  EXPECT_LT(deepest_inside_table(s, scene), 0.001);
  int hanging = 0;
  for (const auto& x : s.mesh.positions) hanging += x.z() < -0.01;
  EXPECT_LT(hanging, int(s.size()) / 10) << "most of the cloth should be back on the table";
  EXPECT_LT(max_structural_strain(s), 0.1);
}

}  // namespace
}  // namespace clothloop
