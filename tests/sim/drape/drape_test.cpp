// Whole-cloth behaviour that belongs to the material and the table, not to the mesh: a fabric
// draped over a small table (Cusick's drape test, squared to fit our box table). Minutes of
// simulation in all, so not in the sanitizer subset. The resolution and backend studies that
// docs/simulation.md quotes are made with bench/material_study.cpp.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <string>

#include "clothloop/core/fabric.h"
#include "clothloop/core/scene.h"
#include "clothloop/sim/drape.h"
#include "clothloop/sim/simulator.h"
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
DrapeResult drape(const std::string& preset_name, int nodes = 30, SimBackend backend = SimBackend::bullet) {
  const FabricPreset* preset = find_fabric_preset(preset_name);
  Scene scene = default_scene();
  scene.sim.backend = backend;
  scene.cloth.material = preset_name;
  scene.cloth.fabric = preset->material;
  scene.cloth.mass = preset->areal_density * scene.cloth.size[0] * scene.cloth.size[1];
  DrapeSetup setup;
  setup.nodes = nodes;
  return run_drape(scene, setup);
}

TEST(Drape, DenimDrapesLessThanCottonAndTheCornersHoldTheirLinks) {
  // 30 × 30 nodes on Bullet, clamped over the table (drape.h). Each corner flap hangs from the
  // few links at the table's corner; the rim contact lets them wrap it (before: 10.5 % strain
  // there for cotton, then 5 %; clamped, 2 %).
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
  // strain was left at the table's corners; the fast projection (contact_layer.h) left 8–9 %
  // with the cloth free on the table, 3 % clamped.
  const DrapeResult cotton = drape("cotton", 40);
  EXPECT_TRUE(cotton.settled);
  EXPECT_LT(cotton.max_strain, 0.12);
}

TEST(Drape, CottonOnBulletAgreesWithinTenPercentAtFortyAndSixtyNodes) {
  // Issue 11. Before, with the cloth free on the table and the bending's damping in its elastic
  // solve (bending.h), the flaps kinked over the rim more on the finer mesh: DC 0.467 / 0.41.
  // Now 0.62 / 0.59.
  const DrapeResult coarse = drape("cotton", 40), fine = drape("cotton", 60);
  EXPECT_TRUE(coarse.settled);
  EXPECT_TRUE(fine.settled);
  EXPECT_NEAR(coarse.coefficient, fine.coefficient, 0.1 * fine.coefficient);
}

TEST(Drape, CottonOnBulletAgreesWithinTenPercentAtThirtyAndFortyNodes) {
  // Issue 11. With Bullet's position-based shear links every cell was a rigid square and the
  // coarser mesh draped stiffer: DC 0.680 / 0.616 (10.4 %). With the shear an implicit force
  // of the fabric's S (sim/src/shear.h) and the edge rounds on structural links: 0.720 / 0.702.
  const DrapeResult coarse = drape("cotton", 30), fine = drape("cotton", 40);
  EXPECT_TRUE(coarse.settled);
  EXPECT_TRUE(fine.settled);
  EXPECT_NEAR(coarse.coefficient, fine.coefficient, 0.1 * fine.coefficient);
}

TEST(Drape, CottonDrapesAlikeOnBothBackendsAtFortyNodes) {
  // Issue 11: the same material on both solvers. At 40² Bullet 0.62, mass-spring 0.64 (with the
  // bending's damping in its elastic solve Bullet read 0.545, 15 % below).
  const DrapeResult bullet = drape("cotton", 40), massspring = drape("cotton", 40, SimBackend::massspring);
  EXPECT_TRUE(massspring.settled);
  EXPECT_NEAR(bullet.coefficient, massspring.coefficient, 0.1 * massspring.coefficient);
}

/// How far the two flaps of a 0.3 m cotton strip laid across a 0.18 m wide table reach beyond
/// its rims (m, mean of both): a drape without corners, each flap a heavy elastica hanging over
/// the rim. `nodes` along the strip, square cells across its 24 mm.
double strip_reach(int nodes, double dt) {
  const FabricPreset* preset = find_fabric_preset("cotton");
  Scene scene = default_scene();
  scene.cloth.fabric = preset->material;
  const double length = 0.3, spacing = length / (nodes - 1);
  const int across = int(std::lround(0.024 / spacing)) + 1;
  scene.cloth.size = {length, spacing * (across - 1)};
  scene.cloth.resolution = {nodes, across};
  scene.cloth.mass = preset->areal_density * scene.cloth.size[0] * scene.cloth.size[1];
  scene.table.size = {0.18, 0.5};
  scene.sim.timestep = dt;
  scene.sim.settle_max_time = 5.0;
  auto sim = make_simulator(scene, flat_cloth(scene, 0.001));
  EXPECT_TRUE(settle(*sim, scene.sim).settled);
  const ClothState s = sim->state();
  return (-s.mesh.positions[0].x() + s.mesh.positions[size_t(nodes - 1)].x()) / 2 - 0.09;
}

TEST(Drape, AFlapOverTheRimDoesNotDependOnTheTimestepOnAFineMesh) {
  // 80 nodes (3.8 mm cells, c = 25 mm), at the default step and at a quarter of it. Before the
  // split (bending.h) the flap hung 15.6 mm out at dt 1/240 s against 23.1 mm at 1/960 (a kink
  // at the rim), then 21.3 against 23.1 mm (30 position iterations at both); at the default
  // 1/480 s with 15 iterations, 20.7 against 23.0 mm.
  const double step = default_scene().sim.timestep;
  const double coarse_dt = strip_reach(80, step), fine_dt = strip_reach(80, step / 4);
  EXPECT_GT(fine_dt, 0.015);
  EXPECT_NEAR(coarse_dt, fine_dt, 0.15 * fine_dt);
}

}  // namespace
}  // namespace clothloop
