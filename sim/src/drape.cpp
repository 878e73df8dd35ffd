#include "clothloop/sim/drape.h"

#include <cmath>
#include <vector>

#include "clothloop/sim/simulator.h"
#include "clothloop/sim/state_report.h"

namespace clothloop {

DrapeResult run_drape(const Scene& scene, const DrapeSetup& setup) {
  Scene drape = scene;
  const double areal_density = scene.cloth.mass / (scene.cloth.size[0] * scene.cloth.size[1]);
  drape.cloth.size = {setup.cloth_side, setup.cloth_side};
  drape.cloth.resolution = {setup.nodes, setup.nodes};
  drape.cloth.mass = areal_density * setup.cloth_side * setup.cloth_side;
  drape.table.size = {setup.table_side, setup.table_side};
  drape.sim.settle_max_time = setup.settle_max_time;
  const ClothState flat = flat_cloth(drape, 0.001);
  auto sim = make_simulator(drape, flat);
  // Clamped over the table as between the tester's two discs (drape.h).
  std::vector<int> clamped;
  const double half = setup.table_side / 2;
  for (size_t i = 0; i < flat.size(); ++i) {
    const Eigen::Vector3d& x = flat.mesh.positions[i];
    if (setup.clamp && std::abs(x.x()) < half && std::abs(x.y()) < half) clamped.push_back(int(i));
  }
  if (!clamped.empty()) sim->grasp(clamped);
  const SettleResult settled = settle(*sim, drape.sim);
  DrapeResult r;
  r.settled = settled.settled;
  r.settle_time = settled.duration_s;
  r.state = sim->state();
  const double table = setup.table_side * setup.table_side, cloth = setup.cloth_side * setup.cloth_side;
  r.coefficient = (projected_area(r.state) - table) / (cloth - table);
  r.max_strain = max_structural_strain(r.state);
  return r;
}

}  // namespace clothloop
