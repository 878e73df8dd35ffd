// In-plane shear as a material property (issue 11): a patch held along one edge on a tilted,
// frictionless table shears under its own weight as the fabric's shear stiffness S says, on
// both backends and at two mesh resolutions. Before the implicit shear (sim/src/shear.h),
// Bullet's shear links were position-based distance constraints as rigid as the structural
// ones: the patch hardly sheared, and how much depended on the solver, not on S.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "clothloop/core/fabric.h"
#include "clothloop/core/scene.h"
#include "clothloop/core/table.h"
#include "clothloop/sim/cloth_state.h"
#include "clothloop/sim/simulator.h"

namespace clothloop {
namespace {

/// How far the free edge slid down the slope (m, table frame), at two times.
struct ShearResponse {
  double deflection = 0;  ///< after 1.5 s
  double earlier = 0;     ///< after 1 s (to see that it has come to rest)
  double lift = 0;        ///< m: highest node above the table plane (the patch stays flat)
};

constexpr double kWidth = 0.2, kHeight = 0.4;  // m: across the slope (x), along it (y)
constexpr double kAreal = 0.4;                  // kg/m² (the cotton preset's weight)
constexpr double kTiltDeg = 45;

/// A cotton patch flat on a frictionless table tilted by kTiltDeg about x, its −x edge (a column
/// of nodes along the slope) held. Every column of cells is then a strip sheared by the weight
/// of the cloth beyond it: with nearly rigid structural links (Y = 2000 N/m against S = 30 N/m)
/// the node columns only slide along each other, and the two diagonals of spring constant S in
/// each cell resist, so the cells between columns at x and x + dx shear by
/// γ(x) = ρ g sin θ (W − x − dx/2) / S and the free edge slides down by
/// Σ γ dx = ρ g sin θ W² / (2 S), at any mesh spacing (the midpoint rule is exact for a linear γ).
/// The stretch stiffness adds an in-plane bending of the patch of 3 S W² / (Y H²) ≈ 1 % of that
/// on the mass-spring backend (Bullet's structural links are inextensible).
ShearResponse shear_patch(SimBackend backend, int cols, int rows, double dt) {
  Scene scene = default_scene();
  scene.sim.backend = backend;
  scene.cloth.material = "cotton";
  scene.cloth.fabric = find_fabric_preset("cotton")->material;
  scene.cloth.size = {kWidth, kHeight};
  scene.cloth.resolution = {cols, rows};
  scene.cloth.mass = kAreal * kWidth * kHeight;
  scene.cloth.self_collision = false;
  scene.table.friction = 0.0;
  scene.table.tilt_deg = kTiltDeg;
  scene.sim.timestep = dt;
  const ClothState flat = flat_cloth(scene, 0.0);
  auto sim = make_simulator(scene, flat);
  std::vector<int> held, free_edge;
  for (int r = 0; r < rows; ++r) {
    held.push_back(flat.mesh.node(r, 0));
    free_edge.push_back(flat.mesh.node(r, cols - 1));
  }
  sim->grasp(held);
  const Eigen::Matrix3d to_table = Table(scene.table).X_WT.linear().transpose();
  const double downhill = -std::copysign(1.0, (to_table * gravity_W()).y());  // table y pointing uphill: +1
  auto deflection = [&] {
    const ClothState s = sim->state();
    double sum = 0;
    for (int i : free_edge) sum += (to_table * (flat.mesh.positions[size_t(i)] - s.mesh.positions[size_t(i)])).y();
    return downhill * sum / double(free_edge.size());
  };
  ShearResponse r;
  run_for(*sim, 1.0);
  r.earlier = deflection();
  run_for(*sim, 0.5);
  r.deflection = deflection();
  const ClothState s = sim->state();
  for (size_t i = 0; i < s.size(); ++i)
    r.lift = std::max(r.lift, (to_table * (s.mesh.positions[i] - flat.mesh.positions[i])).z());
  return r;
}

void expect_shear_stiffness(SimBackend backend, int cols, int rows, double dt) {
  const double S = find_fabric_preset("cotton")->material.shear_stiffness;
  const double expected = kAreal * kGravity * std::sin(kTiltDeg * M_PI / 180) * kWidth * kWidth / (2 * S);
  const ShearResponse r = shear_patch(backend, cols, rows, dt);
  EXPECT_NEAR(r.deflection, expected, 0.05 * expected)
      << cols << " × " << rows << " nodes: the free edge slid " << 1000 * r.deflection << " mm down the slope, S says "
      << 1000 * expected << " mm";
  EXPECT_NEAR(r.earlier, r.deflection, 0.01 * expected) << "still moving after 1 s";
  EXPECT_LT(r.lift, 0.002) << "the patch should stay flat on the table";
}

// Bullet at dt = 1/1920 s: its structural links are position corrections after the implicit
// shear solve, and that splitting leaves the patch softer at larger steps (by 17 / 32 % at
// 11 × 21 / 21 × 41 nodes at dt 1/240 with 30 iterations, 8 / 20 % at the default 1/480 with
// 15; docs/simulation.md "Shear as an implicit force", "Timestep"); the limit is the
// material's S, and that is what is tested here.
TEST(Shear, BulletPatchShearsUnderItsWeightAsTheShearStiffnessSaysOnACoarseMesh) {
  expect_shear_stiffness(SimBackend::bullet, 11, 21, 1.0 / 1920);  // 20 mm cells
}

TEST(Shear, BulletPatchShearsUnderItsWeightAsTheShearStiffnessSaysOnAFinerMesh) {
  expect_shear_stiffness(SimBackend::bullet, 16, 31, 1.0 / 1920);  // 13 mm cells
}

TEST(Shear, MassSpringPatchShearsUnderItsWeightAsTheShearStiffnessSays) {
  // The same material on the other solver (its shear springs, k = S, were right already), at
  // the default step: everything but the band and the contact is in one implicit solve.
  expect_shear_stiffness(SimBackend::massspring, 21, 41, 1.0 / 240);
}

}  // namespace
}  // namespace clothloop
