// Whole-cloth behaviour that belongs to the material and the table, not to the mesh: a fabric
// draped over a small table (Cusick's drape test, squared to fit our box table). Minutes of
// simulation in all, so not in the sanitizer subset. The resolution and backend studies that
// docs/simulation.md quotes are made with bench/material_study.cpp.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>

#include "clothloop/core/fabric.h"
#include "clothloop/core/scene.h"
#include "clothloop/sim/drape.h"
#include "clothloop/sim/state_report.h"

namespace clothloop {
namespace {

TEST(ProjectedArea, FlatClothCoversItsOwnAreaAndAFoldedOneHalf) {
  Scene scene = default_scene();
  scene.cloth.resolution = {13, 13};  // a column of nodes on x = 0
  const double area = scene.cloth.size[0] * scene.cloth.size[1];
  EXPECT_NEAR(projected_area(flat_cloth(scene, 0.0)), area, 0.01 * area);
  ClothState folded = flat_cloth(scene, 0.0);  // fold the +x half over the −x half
  for (auto& x : folded.mesh.positions)
    if (x.x() > 0) x = Eigen::Vector3d(-x.x(), x.y(), x.z() + 0.004);
  EXPECT_NEAR(projected_area(folded), area / 2, 0.02 * area);
}

/// The preset's fabric at its typical weight, draped over the 0.18 m table at `nodes`² nodes.
DrapeResult drape(const std::string& preset_name, int nodes = 30) {
  const FabricPreset* preset = find_fabric_preset(preset_name);
  Scene scene = default_scene();
  scene.cloth.material = preset_name;
  scene.cloth.fabric = preset->material;
  scene.cloth.mass = preset->areal_density * scene.cloth.size[0] * scene.cloth.size[1];
  DrapeSetup setup;
  setup.nodes = nodes;
  return run_drape(scene, setup);
}

TEST(Drape, DenimDrapesLessThanCottonAndTheCornersHoldTheirLinks) {
  // 30 × 30 nodes on Bullet. Each corner flap hangs from the few links at the table's corner;
  // the rim contact lets them wrap it (before: 10.5 % strain there for cotton, now 5 %).
  const DrapeResult cotton = drape("cotton"), denim = drape("denim");
  EXPECT_TRUE(cotton.settled);
  EXPECT_TRUE(denim.settled);
  EXPECT_GT(denim.coefficient, cotton.coefficient + 0.1) << "denim (G = 400 µN·m) is far stiffer than cotton (60)";
  EXPECT_GT(cotton.coefficient, 0.2) << "a 25 mm bending length holds the flaps out";
  EXPECT_LT(cotton.coefficient, 0.9);
  EXPECT_LT(cotton.max_strain, 0.08);
  EXPECT_LT(denim.max_strain, 0.08);
}

TEST(Drape, TheStretchSolveHoldsTheCornerLinksAtFortyNodes) {
  // At 40 × 40 the corner flap hangs from a chain too long for Gauss–Seidel link rounds: 15–17 %
  // strain was left at the table's corners; the fast projection (contact_layer.h) leaves 8–9 %.
  const DrapeResult cotton = drape("cotton", 40);
  EXPECT_TRUE(cotton.settled);
  EXPECT_LT(cotton.max_strain, 0.12);
}

}  // namespace
}  // namespace clothloop
