// State files: exact round trips, imports from other tools, and clear errors for bad files.
#include <gtest/gtest.h>

#include <cmath>

#include "clothloop/core/errors.h"
#include "clothloop/sim/simulator.h"
#include "simulation_checks.h"  // sim/src: the blow-up checks
#include "support/temp_dir.h"

namespace clothloop {
namespace {

using testing::read_bytes;
using testing::scratch_dir;
using testing::write_text;

ClothState moved_cloth() {
  Scene scene = default_scene();
  scene.cloth.resolution = {12, 9};
  auto sim = make_simulator(scene, flat_cloth(scene, 0.03));
  run_for(*sim, 0.05);  // non-trivial positions and velocities
  return sim->state();
}

TEST(StateIo, SaveLoadSaveIsByteIdentical) {
  const auto dir = scratch_dir();
  const ClothState state = moved_cloth();
  save_state(dir / "a.ply", state);
  const ClothState loaded = load_state(dir / "a.ply", {}, 1.0, 0.002);
  save_state(dir / "b.ply", loaded);
  EXPECT_EQ(read_bytes(dir / "a.ply"), read_bytes(dir / "b.ply"));
  ASSERT_EQ(loaded.size(), state.size());
  EXPECT_EQ(loaded.mesh.rows, 9);
  EXPECT_EQ(loaded.mesh.cols, 12);
  EXPECT_EQ(loaded.rest_spacing, state.rest_spacing);
  for (size_t i = 0; i < state.size(); ++i) {
    EXPECT_EQ(loaded.mesh.positions[i], state.mesh.positions[i]);  // bit for bit
    EXPECT_EQ(loaded.velocities[i], state.velocities[i]);
    EXPECT_EQ(loaded.masses[i], state.masses[i]);
  }
  EXPECT_EQ(loaded.mesh.faces, state.mesh.faces);
}

TEST(StateIo, AsciiPlyMeshWithoutVelocitiesGetsZeroVelocityAndEvenMass) {
  const auto dir = scratch_dir();
  write_text(dir / "tri.ply",
             "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
             "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  const ClothState s = load_state(dir / "tri.ply", {}, 0.4, 0.002);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s.mesh.faces.size(), 2u);  // the quad is split into two triangles
  EXPECT_FALSE(s.mesh.is_grid());
  EXPECT_DOUBLE_EQ(s.masses[2], 0.1);
  EXPECT_EQ(s.velocities[3], Eigen::Vector3d::Zero());
}

TEST(StateIo, ParticleGridTextBecomesAGridWithItsFlatSpacing) {
  const auto dir = scratch_dir();
  // A 3 × 4 grid, spacing 2 cm along columns and 3 cm along rows, lifted at one node;
  // extra columns are ignored.
  std::string text = "# i j x y z vx\n";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j)
      text += std::to_string(i) + " " + std::to_string(j) + " " + std::to_string(0.02 * j) + " " +
              std::to_string(0.03 * i) + " " + (i == 1 && j == 1 ? "0.005" : "0") + " 7\n";
  write_text(dir / "grid.txt", text);
  const ClothState s = load_state(dir / "grid.txt", {}, 0.12, 0.002);
  EXPECT_EQ(s.mesh.rows, 3);
  EXPECT_EQ(s.mesh.cols, 4);
  EXPECT_NEAR(s.rest_spacing[0], 0.02, 1e-12);
  EXPECT_NEAR(s.rest_spacing[1], 0.03, 1e-12);
  EXPECT_NEAR(s.mesh.positions[size_t(s.mesh.node(1, 1))].z(), 0.005, 1e-12);
  EXPECT_EQ(s.mesh.faces.size(), size_t(2 * 2 * 3));
  // It simulates like a generated cloth: it falls flat and keeps its spacing.
  Scene scene = default_scene();
  auto sim = make_simulator(scene, s);
  settle(*sim, scene.sim);
  EXPECT_LT(max_structural_strain(sim->state()), 0.05);
}

TEST(StateIo, ObjWithYUpCentimetresIsTurnedScaledAndPlaced) {
  const auto dir = scratch_dir();
  // A square in the x–z plane of a y-up file, 100 units = 1 m after --scale 0.01, at y = 50.
  write_text(dir / "cloth.obj", "v 0 50 0\nv 100 50 0\nv 100 50 -100\nv 0 50 -100\nf 1 2 3\nf 1/1 3/3 4/4\n");
  ImportOptions options;
  options.up = 'y';
  options.scale = 0.01;
  const ClothState raw = load_state(dir / "cloth.obj", options, 0.1, 0.002);
  for (const auto& x : raw.mesh.positions) EXPECT_NEAR(x.z(), 0.5, 1e-12);  // file y is up
  EXPECT_NEAR(raw.mesh.positions[2].y(), 1.0, 1e-12);                      // file −z is world +y
  options.place = true;
  const ClothState placed = load_state(dir / "cloth.obj", options, 0.1, 0.002);
  for (const auto& x : placed.mesh.positions) {
    EXPECT_NEAR(x.z(), 0.001, 1e-12);  // lowest node rests on the table (half a thickness up)
    EXPECT_NEAR(std::abs(x.x()), 0.5, 1e-12);
    EXPECT_NEAR(std::abs(x.y()), 0.5, 1e-12);
  }
}

std::string load_error(const std::filesystem::path& path) {
  try {
    load_state(path, {}, 0.1, 0.002);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StateIo, BadFilesAreNamedWithWhatIsWrong) {
  const auto dir = scratch_dir();
  EXPECT_NE(load_error(dir / "missing.ply").find("not found"), std::string::npos);
  // Truncated binary state: cut our own file in half.
  save_state(dir / "good.ply", moved_cloth());
  const std::string bytes = read_bytes(dir / "good.ply");
  write_text(dir / "truncated.ply", bytes.substr(0, bytes.size() / 2));
  EXPECT_NE(load_error(dir / "truncated.ply").find("truncated"), std::string::npos);
  // NaN coordinate in an ascii PLY: the message names the line and the vertex.
  write_text(dir / "nan.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
             "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  const std::string nan_error = load_error(dir / "nan.ply");
  EXPECT_NE(nan_error.find("nan.ply:11"), std::string::npos) << nan_error;
  EXPECT_NE(nan_error.find("vertex 1"), std::string::npos) << nan_error;
  write_text(dir / "badface.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_NE(load_error(dir / "badface.obj").find("vertex 8"), std::string::npos);
  write_text(dir / "hole.txt", "0 0 0 0 0\n0 1 1 0 0\n1 0 0 1 0\n");
  EXPECT_NE(load_error(dir / "hole.txt").find("incomplete"), std::string::npos);
  write_text(dir / "words.txt", "0 0 0 0 0\n0 1 x 0 0\n");
  EXPECT_NE(load_error(dir / "words.txt").find("words.txt:2"), std::string::npos);
  write_text(dir / "state.stl", "solid\n");
  EXPECT_NE(load_error(dir / "state.stl").find("unknown state format"), std::string::npos);
}

std::string simulation_error(const ClothState& state) {
  auto sim = make_simulator(default_scene(), state);
  try {
    run_for(*sim, 0.1);
  } catch (const SimulationError& e) {
    return e.what();
  }
  return "";
}

TEST(Simulation, BlownUpClothStopsWithAClearError) {
  ClothState state = flat_cloth(default_scene(), 0.0);
  EXPECT_EQ(simulation_error(state), "");
  state.velocities[7] = {NAN, 0, 0};
  const std::string e = simulation_error(state);
  EXPECT_NE(e.find("non-finite"), std::string::npos) << e;
  EXPECT_NE(e.find("blew up"), std::string::npos) << e;
}

TEST(Simulation, ExtremeStrainIsReportedWithTheLink) {
  ClothState state = flat_cloth(default_scene(), 0.0);
  const auto links = sim_detail::cloth_links(state);
  EXPECT_NO_THROW(sim_detail::check_strain(state.mesh.positions, links, 0.0));
  state.mesh.positions[41].z() += 0.05;  // node (1, 1) pulled 5 cm out of a 1.3 cm grid
  try {
    sim_detail::check_strain(state.mesh.positions, links, 1.5);
    FAIL() << "expected a SimulationError";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("41"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("t = 1.5"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace clothloop
