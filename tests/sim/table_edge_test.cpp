// The table is a box, not an infinite plane: cloth hanging over an edge meets its side face.
// Pulling such a cloth back onto the table must slide it up over the edge, not lift the
// hanging nodes onto the top (where friction would freeze them and tear the cloth).
#include <gtest/gtest.h>

#include <cmath>

#include "clothloop/core/scene.h"
#include "clothloop/sim/simulator.h"
#include "physics_fixtures.h"

namespace clothloop {
namespace {

using fixtures::cloth_over_edge;
using fixtures::deepest_inside_table;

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
  // Pulled back 15 of the 20 cm, about 5 cm (a tenth of the cloth) may still overhang; a
  // fabric with a 25 mm bending length holds that much out beside the edge, drooping. The
  // cloth wraps the rim (it does not cut it), which takes up part of a cell more: at most 5 of
  // the 40 columns (6.4 cm) droop more than 1 cm.
  int hanging = 0;
  for (const auto& x : s.mesh.positions) hanging += x.z() < -0.01;
  EXPECT_LE(hanging, 5 * scene.cloth.resolution[1]) << "most of the cloth should be back on the table";
  EXPECT_LT(max_structural_strain(s), 0.1);
}

}  // namespace
}  // namespace clothloop
