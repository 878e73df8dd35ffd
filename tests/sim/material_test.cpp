// The fabric as a material in physical units: the bending energy against the plate's, the
// cantilever against the heavy elastica on both backends at several meshes, timesteps and
// solver settings, air drag against the terminal velocity of a falling sheet, and sliding that
// no internal damping slows.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "bending.h"
#include "clothloop/core/scene.h"
#include "clothloop/sim/cantilever.h"
#include "clothloop/sim/simulator.h"
#include "cloth_links.h"
#include "physics_fixtures.h"

namespace clothloop {
namespace {

using Eigen::Vector3d;
using fixtures::kG;

// ---------------------------------------------------------------------------------------------
// The heavy elastica the cantilever is measured against

TEST(Elastica, StiffStripFollowsLinearBeamTheory) {
  // c ≫ L: tip deflection w L⁴ / (8 G) = L⁴ / (8 c³), chord angle ≈ L³ / (8 c³).
  EXPECT_NEAR(elastica_chord_angle(1.0, 5.0), 1.0 / (8 * 125.0), 1e-5);
}

TEST(Elastica, PeirceBendingLengthIsHalfTheOverhangAtFortyOneAndAHalfDegrees) {
  // ASTM D1388: a strip of bending length c bends to a 41.5° chord at overhang 2c (Peirce's
  // approximation, within a degree of the exact elastica).
  EXPECT_NEAR(elastica_chord_angle(0.1, 0.05) * 180 / M_PI, 41.5, 1.0);
}

TEST(Elastica, FitInvertsTheChordAngle) {
  for (double c : {0.01, 0.02, 0.05}) EXPECT_NEAR(fit_bending_length(0.05, elastica_chord_angle(0.05, c)), c, 1e-6 * c);
}

// ---------------------------------------------------------------------------------------------
// The discrete bending energy

struct Grid {
  std::vector<Vector3d> rest;
  std::vector<std::array<int, 3>> faces;
  double area = 0;
};
Grid grid(int n, double size) {
  Grid g;
  const double h = size / (n - 1);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) g.rest.emplace_back(c * h - size / 2, r * h - size / 2, 0);
  g.faces = grid_faces(n, n);
  g.area = size * size;
  return g;
}

double energy(const Eigen::SparseMatrix<double>& Q, const std::vector<Vector3d>& x, double rigidity) {
  std::vector<Vector3d> qx;
  sim_detail::multiply(Q, x, qx);
  double e = 0;
  for (size_t i = 0; i < x.size(); ++i) e += x[i].dot(qx[i]);
  return 0.5 * rigidity * e;
}

/// The sheet bent isometrically onto a cylinder of curvature κ with its axis at `axis_deg`.
std::vector<Vector3d> on_cylinder(const Grid& g, double kappa, double axis_deg) {
  const Vector3d axis(std::cos(axis_deg * M_PI / 180), std::sin(axis_deg * M_PI / 180), 0);
  const Vector3d across(-axis.y(), axis.x(), 0);
  std::vector<Vector3d> x;
  for (const Vector3d& p : g.rest) {
    const double s = p.dot(across), t = p.dot(axis);  // arc length across the axis is kept
    x.push_back(t * axis + std::sin(kappa * s) / kappa * across + Vector3d(0, 0, (1 - std::cos(kappa * s)) / kappa));
  }
  return x;
}

TEST(BendingEnergy, CylinderInAnyDirectionHasThePlatesEnergy) {
  // Bent onto a cylinder of curvature κ with its axis along x, y, a diagonal or 30° off, the
  // grid sheet stores (G/2) κ² A whatever the direction relative to the mesh (a dihedral-angle
  // energy on this triangulation is three times too stiff along one diagonal); the free edges
  // parallel to the axis hold no curvature across them (2.5 % of the area here).
  const Grid g = grid(41, 0.5);
  const auto Q = sim_detail::grid_bending_matrix(41, 41, 0.5 / 40, 0.5 / 40);
  const double G = 20e-6, kappa = 2.0;
  for (double axis_deg : {0.0, 90.0, 45.0, -45.0, 30.0}) {
    const double expected = 0.5 * G * kappa * kappa * g.area;
    EXPECT_NEAR(energy(Q, on_cylinder(g, kappa, axis_deg), G), expected, 0.04 * expected) << "axis at " << axis_deg << "°";
  }
}

TEST(BendingEnergy, SaddleCostsAsMuchAsTheCylinder) {
  // κ₁ = −κ₂ = κ: (G/2)(κ₁² + κ₂²) = G κ² per area. (A mean-curvature energy, (κ₁ + κ₂)², would
  // store none and let a narrow strip escape bending by curling sideways.)
  const Grid g = grid(41, 0.2);
  const auto Q = sim_detail::grid_bending_matrix(41, 41, 0.2 / 40, 0.2 / 40);
  const double kappa = 0.5;
  std::vector<Vector3d> x;
  for (const Vector3d& p : g.rest) x.emplace_back(p.x(), p.y(), 0.5 * kappa * (p.x() * p.x() - p.y() * p.y()));
  const double expected = kappa * kappa * g.area;
  EXPECT_NEAR(energy(Q, x, 1.0), expected, 0.05 * expected);
}

TEST(BendingEnergy, OtherMeshesUseTheIsotropicCotangentEnergy) {
  // The mesh form (cotangent Laplacian) on the same cylinder: within 10 % in every direction.
  const Grid g = grid(41, 0.5);
  const auto Q = sim_detail::bending_matrix(g.rest, g.faces);
  const double G = 20e-6, kappa = 2.0;
  for (double axis_deg : {0.0, 90.0, 45.0, -45.0, 30.0}) {
    const double expected = 0.5 * G * kappa * kappa * g.area;
    EXPECT_NEAR(energy(Q, on_cylinder(g, kappa, axis_deg), G), expected, 0.1 * expected) << "axis at " << axis_deg << "°";
  }
}

TEST(BendingEnergy, RigidMotionsAndTheFlatSheetStoreNone) {
  const Grid g = grid(21, 0.3);
  for (const auto& Q : {sim_detail::grid_bending_matrix(21, 21, 0.015, 0.015), sim_detail::bending_matrix(g.rest, g.faces)}) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()).matrix();
  std::vector<Vector3d> moved;
  for (const Vector3d& p : g.rest) moved.push_back(R * p + Vector3d(0.3, -1.0, 2.0));
  std::vector<Vector3d> force;
  sim_detail::multiply(Q, moved, force);
  for (const Vector3d& f : force) EXPECT_LT(f.norm(), 1e-9);
  sim_detail::multiply(Q, g.rest, force);
  for (const Vector3d& f : force) EXPECT_LT(f.norm(), 1e-9);
  }
}

TEST(BendingEnergy, ConvergesWithTheMesh) {
  // The same cylinder at three resolutions: the energy changes by less than 5 %.
  double previous = 0;
  for (int n : {21, 41, 81}) {
    const Grid g = grid(n, 0.4);
    std::vector<Vector3d> x;
    for (const Vector3d& p : g.rest) x.emplace_back(std::sin(3 * p.x()) / 3, p.y(), (1 - std::cos(3 * p.x())) / 3);
    const double e = energy(sim_detail::grid_bending_matrix(n, n, 0.4 / (n - 1), 0.4 / (n - 1)), x, 1.0);
    if (previous > 0) {
      EXPECT_NEAR(e, previous, 0.05 * previous) << n << " nodes a side";
    }
    previous = e;
  }
}

// ---------------------------------------------------------------------------------------------
// The cantilever: a bending length that is the material's, not the mesh's or the solver's

/// 20 µN·m at 0.4 kg/m² (the default cloth's weight): c = (G/w)^(1/3) ≈ 17.2 mm.
Scene cantilever_scene(SimBackend backend) {
  Scene scene = default_scene();
  scene.sim.backend = backend;
  scene.cloth.fabric.bending_rigidity = 20e-6;
  return scene;
}

void expect_bending_length(const Scene& scene, const CantileverSetup& setup, const std::string& what) {
  const CantileverResult r = run_cantilever(scene, setup);
  EXPECT_NEAR(r.expected_bending_length, 0.0172, 0.0002);
  EXPECT_NEAR(r.bending_length, r.expected_bending_length, 0.15 * r.expected_bending_length)
      << what << ": chord " << r.chord_angle * 180 / M_PI << "°, strain " << r.max_strain;
}

TEST(Cantilever, BulletBendingLengthIsTheMaterialsAtThreeResolutions) {
  const Scene scene = cantilever_scene(SimBackend::bullet);
  for (auto [along, across] : {std::pair{20, 3}, std::pair{40, 5}, std::pair{80, 9}}) {
    expect_bending_length(scene, {along, across}, std::to_string(along) + "×" + std::to_string(across));
  }
}

TEST(Cantilever, BulletBendingLengthDoesNotDependOnTimestepOrIterations) {
  Scene scene = cantilever_scene(SimBackend::bullet);
  scene.sim.timestep = 1.0 / 480;
  expect_bending_length(scene, {}, "dt 1/480");
  scene = cantilever_scene(SimBackend::bullet);
  scene.sim.solver_iterations = 10;
  expect_bending_length(scene, {}, "10 iterations");
  scene.sim.solver_iterations = 100;
  expect_bending_length(scene, {}, "100 iterations");
}

TEST(Cantilever, MassSpringBendingLengthIsTheMaterialsAtThreeResolutions) {
  Scene scene = cantilever_scene(SimBackend::massspring);
  // Fine strips have sub-milligram nodes on N/m springs: the solve must converge further than
  // the default 1e-4 for the bending to come through (docs/massspring.md).
  scene.massspring.cg_tolerance = 1e-7;
  scene.massspring.cg_iterations = 2000;
  for (auto [along, across] : {std::pair{20, 3}, std::pair{40, 5}, std::pair{80, 9}}) {
    expect_bending_length(scene, {along, across}, std::to_string(along) + "×" + std::to_string(across));
  }
}

// ---------------------------------------------------------------------------------------------
// Damping and drag

TEST(AirDrag, FallingSheetReachesTheFlatPlatesTerminalVelocity) {
  // A horizontal sheet falling flat: m g = ½ ρ C_d A v², v = √(2 m g / (ρ C_d A)) = 2.33 m/s
  // for 0.4 kg/m² and C_d = 1.2. The sheet stays flat while it falls (edges included).
  for (const SimBackend backend : {SimBackend::bullet, SimBackend::massspring}) {
    Scene scene = default_scene();
    scene.sim.backend = backend;
    scene.cloth.resolution = {12, 12};
    scene.cloth.self_collision = false;
    const double density = scene.cloth.mass / (scene.cloth.size[0] * scene.cloth.size[1]);
    const double terminal = std::sqrt(2 * density * kG / (kAirDensity * scene.cloth.fabric.air_drag));
    auto sim = make_simulator(scene, flat_cloth(scene, 10.0));
    run_for(*sim, 2.5);  // about 7 time constants v_t / g
    double vz = 0;
    for (const auto& v : sim->state().velocities) vz += v.z() / double(sim->state().size());
    EXPECT_NEAR(-vz, terminal, 0.05 * terminal) << name_of(backend);
  }
}

TEST(Damping, ClothSlidesDownAFrictionlessSlopeAtGSinTheta) {
  // Internal damping acts on deformation only, air drag on motion along the normal: neither
  // slows a sheet sliding in its own plane. s = g sin θ t² / 2 within 2 %.
  for (const SimBackend backend : {SimBackend::bullet, SimBackend::massspring}) {
    Scene scene = default_scene();
    scene.sim.backend = backend;
    scene.table.tilt_deg = 15;
    scene.table.friction = 0;
    auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
    const Vector3d start = fixtures::centre(sim->state());
    run_for(*sim, 0.5);
    const double travelled = (fixtures::centre(sim->state()) - start).norm();
    const double expected = 0.5 * kG * std::sin(15 * M_PI / 180) * 0.25;
    EXPECT_NEAR(travelled, expected, 0.02 * expected) << name_of(backend);
  }
}

// ---------------------------------------------------------------------------------------------
// Stretch and shear in N/m

TEST(Membrane, SpringConstantsGiveTheFabricsStretchAndShearStiffness) {
  FabricMaterial f;
  f.stretch_stiffness = 1500;
  f.shear_stiffness = 40;
  // k_structural + k_shear = Y (uniaxial), k_shear = S (shear), no bending springs
  EXPECT_DOUBLE_EQ(sim_detail::membrane_spring_constant(SpringKind::kStructural, f) +
                       sim_detail::membrane_spring_constant(SpringKind::kShear, f), 1500);
  EXPECT_DOUBLE_EQ(sim_detail::membrane_spring_constant(SpringKind::kShear, f), 40);
  EXPECT_DOUBLE_EQ(sim_detail::membrane_spring_constant(SpringKind::kBending, f), 0);
}

TEST(Membrane, HangingKnitStretchesAsItsStiffnessSays) {
  // Mass-spring: a 0.3 m knit strip (60 N/m) hung by its top row stretches under its own
  // weight by ε(s) = w s / Y at depth s below the free end: the top link by w L / Y ≈ 0.9 %.
  Scene scene = default_scene();
  scene.sim.backend = SimBackend::massspring;
  scene.cloth.material = "knit";
  scene.cloth.fabric = find_fabric_preset("knit")->material;
  scene.cloth.size = {0.1, 0.3};
  scene.cloth.resolution = {6, 16};
  scene.cloth.mass = 0.18 * 0.03;
  scene.cloth.self_collision = false;
  ClothState strip = flat_cloth(scene, 1.0);
  for (auto& x : strip.mesh.positions) x = Vector3d(x.x(), 0, 1.0 + x.y());  // hang it in the xz plane
  auto sim = make_simulator(scene, strip);
  std::vector<int> top;
  for (int c = 0; c < 6; ++c) top.push_back(strip.mesh.node(15, c));
  sim->grasp(top);
  run_for(*sim, 3.0);
  const ClothState s = sim->state();
  const double w = 0.18 * kG, Y = scene.cloth.fabric.stretch_stiffness;
  const double length = (s.mesh.positions[size_t(s.mesh.node(15, 2))] - s.mesh.positions[size_t(s.mesh.node(0, 2))]).norm();
  // ∫ w s / Y ds over the strip: elongation w L² / (2 Y)
  const double expected = 0.3 * (1 + w * 0.3 / (2 * Y));
  EXPECT_NEAR(length, expected, 0.25 * (expected - 0.3)) << "elongation " << (length - 0.3) * 1000 << " mm";
}

}  // namespace
}  // namespace clothloop
