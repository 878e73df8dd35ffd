// Spring constraint files (the paper's "3D cloth points and their spring constraints"): exact
// round trips, errors that name the file and line, and both backends simulating the loaded springs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "clothloop/core/errors.h"
#include "clothloop/sim/constraints.h"
#include "clothloop/sim/simulator.h"
#include "cloth_links.h"  // sim/src
#include "support/temp_dir.h"

namespace clothloop {
namespace {

using testing::read_bytes;
using testing::scratch_dir;
using testing::write_text;

ClothState small_cloth(int nodes = 8) {
  Scene scene = default_scene();
  scene.cloth.resolution = {nodes, nodes};
  return flat_cloth(scene, 0.0);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(Constraints, SaveLoadSaveIsByteIdenticalAndBitExact) {
  const auto dir = scratch_dir();
  std::vector<SpringConstraint> springs = derived_constraints(small_cloth());
  // Values that need all 17 digits, and the extremes of the accepted range [1e-6, 10] m.
  springs.push_back({0, 7, 0.1, SpringKind::kShear});
  springs.push_back({1, 9, 1.0 / 3.0, SpringKind::kBending});
  springs.push_back({2, 3, std::nextafter(0.0128, 1.0), SpringKind::kStructural});
  springs.push_back({4, 5, std::nextafter(1e-6, 1.0), SpringKind::kStructural});
  springs.push_back({5, 6, std::nextafter(10.0, 0.0), SpringKind::kStructural});
  save_constraints(dir / "a.springs", springs);
  const std::vector<SpringConstraint> loaded = load_constraints(dir / "a.springs", 64);
  save_constraints(dir / "b.springs", loaded);
  EXPECT_EQ(read_bytes(dir / "a.springs"), read_bytes(dir / "b.springs"));
  ASSERT_EQ(loaded.size(), springs.size());
  for (size_t k = 0; k < springs.size(); ++k) {
    EXPECT_EQ(loaded[k].a, springs[k].a);
    EXPECT_EQ(loaded[k].b, springs[k].b);
    EXPECT_TRUE(same_bits(loaded[k].rest_length, springs[k].rest_length)) << "row " << k;
    EXPECT_EQ(loaded[k].kind, springs[k].kind);
  }
}

TEST(Constraints, CommentsBlankLinesAndCrlfAreAccepted) {
  const auto dir = scratch_dir();
  write_text(dir / "c.springs", "# springs of a tiny cloth\r\n\r\n0 1 0.5 structural   # edge\r\n"
                                "  1\t2 0.25 shear\r\n2 0 1e-2 bending\n");
  const auto springs = load_constraints(dir / "c.springs", 3);
  ASSERT_EQ(springs.size(), 3u);
  EXPECT_EQ(springs[1].a, 1);
  EXPECT_EQ(springs[1].b, 2);
  EXPECT_EQ(springs[1].rest_length, 0.25);
  EXPECT_EQ(springs[1].kind, SpringKind::kShear);
  EXPECT_EQ(springs[2].kind, SpringKind::kBending);
  EXPECT_EQ(springs[2].rest_length, 0.01);
}

/// The message of the InputError that loading `text` (a cloth of 4 nodes) throws.
std::string error_of(const std::string& text, const std::string& name = "bad.springs") {
  const auto dir = scratch_dir();
  write_text(dir / name, text);
  try {
    load_constraints(dir / name, 4);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Constraints, BadFilesNameTheFileAndLine) {
  const std::string header = "# a b rest kind\n0 1 0.1 structural\n";
  struct Case {
    std::string row, says;
  };
  const Case cases[] = {
      {"0 4 0.1 structural", "unknown node index 4"},    // 4 nodes: 0..3
      {"-1 2 0.1 structural", "unknown node index -1"},
      {"0 1 -0.1 structural", "rest length"},
      {"0 1 0 structural", "rest length"},
      {"0 1 nan structural", "rest length"},
      {"0 1 inf structural", "rest length"},
      {"2 2 0.1 structural", "itself"},
      {"0 1 0.1 elastic", "unknown spring kind 'elastic'"},
      {"0 1 0.1", "malformed row"},
      {"0 1 0.1 structural extra", "malformed row"},
      {"0 one 0.1 structural", "malformed row"},
      {"0 1.5 0.1 structural", "malformed row"},
      {"0 1 0.1x structural", "not a number"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(header + c.row + "\n");
    EXPECT_NE(e.find("bad.springs:3:"), std::string::npos) << c.row << " -> " << e;
    EXPECT_NE(e.find(c.says), std::string::npos) << c.row << " -> " << e;
  }
}

TEST(Constraints, MissingFileIsAnInputErrorNamingIt) {
  const auto dir = scratch_dir();
  try {
    load_constraints(dir / "nowhere.springs", 4);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere.springs"), std::string::npos) << e.what();
  }
}

TEST(Constraints, SavingAnInvalidSpringIsRefused) {
  const auto dir = scratch_dir();
  EXPECT_THROW(save_constraints(dir / "x.springs", {{1, 1, 0.1, SpringKind::kShear}}), std::invalid_argument);
  EXPECT_THROW(save_constraints(dir / "x.springs", {{0, 1, -1, SpringKind::kShear}}), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.springs"));
}

TEST(Constraints, DerivedConstraintsAreTheGridSpringsWithFlatRestLengths) {
  ClothState state = small_cloth(8);
  state.mesh.positions[10].z() += 0.05;  // crumpled positions must not change the rest lengths
  const auto springs = derived_constraints(state);
  // 8 × 8 grid: 2·8·7 structural, 2·7·7 shear, 2·8·6 bending.
  int count[3] = {0, 0, 0};
  for (const auto& s : springs) ++count[int(s.kind)];
  EXPECT_EQ(count[0], 112);
  EXPECT_EQ(count[1], 98);
  EXPECT_EQ(count[2], 96);
  for (const auto& s : springs)
    if (s.kind == SpringKind::kStructural) {
      EXPECT_DOUBLE_EQ(s.rest_length, state.rest_spacing[0]);
    }
  // A state that has explicit constraints still exports what its grid would give.
  state.constraints = {{0, 1, 0.3, SpringKind::kStructural}};
  EXPECT_EQ(derived_constraints(state).size(), springs.size());
}

TEST(Constraints, ClothLinksAreTheExplicitListWhenPresent) {
  ClothState state = small_cloth(4);
  state.constraints = {{0, 5, 0.02, SpringKind::kShear}, {3, 2, 0.01, SpringKind::kStructural}};
  const auto links = sim_detail::cloth_links(state);
  ASSERT_EQ(links.size(), 2u);
  EXPECT_EQ(links[0].a, 0);
  EXPECT_EQ(links[0].b, 5);
  EXPECT_EQ(links[0].rest_length, 0.02);
  EXPECT_EQ(links[1].kind, SpringKind::kStructural);
}

TEST(Constraints, ConstraintsNamingMissingNodesAreRejectedBySimulators) {
  ClothState state = small_cloth(4);
  state.constraints = {{0, 16, 0.02, SpringKind::kShear}};  // 16 nodes: 0..15
  for (const SimBackend backend : {SimBackend::bullet, SimBackend::massspring}) {
    Scene scene = default_scene();
    scene.sim.backend = backend;
    EXPECT_THROW(make_simulator(scene, state), InputError) << name_of(backend);
  }
}

/// Mean length of the grid's structural links after `duration` s of free flight (no table, no
/// friction), relative to the grid spacing, when the springs loaded are the grid's own with
/// rest lengths scaled by `rest_scale`.
double mean_structural_ratio_after_flight(SimBackend backend, double rest_scale, double duration) {
  Scene scene = default_scene();
  scene.sim.backend = backend;
  scene.cloth.resolution = {12, 12};
  ClothState state = flat_cloth(scene, 0.5);
  const std::vector<SpringConstraint> grid = derived_constraints(state);
  state.constraints = grid;
  for (auto& c : state.constraints) c.rest_length *= rest_scale;
  auto sim = make_simulator(scene, state);
  run_for(*sim, duration);
  const ClothState s = sim->state();
  double sum = 0;
  int count = 0;
  for (const SpringConstraint& c : grid)
    if (c.kind == SpringKind::kStructural) {
      sum += (s.mesh.positions[size_t(c.a)] - s.mesh.positions[size_t(c.b)]).norm() / c.rest_length;
      ++count;
    }
  return sum / count;
}

TEST(Constraints, BothBackendsSimulateTheLoadedSpringsNotTheGrid) {
  // Loaded rest lengths 20 % shorter than the grid's: the cloth contracts to them in flight. With
  // the grid's own lengths it keeps its size, so the test fails if the list were ignored.
  for (const SimBackend backend : {SimBackend::bullet, SimBackend::massspring}) {
    EXPECT_NEAR(mean_structural_ratio_after_flight(backend, 1.0, 0.2), 1.0, 0.01) << name_of(backend);
    EXPECT_NEAR(mean_structural_ratio_after_flight(backend, 0.8, 0.2), 0.8, 0.03) << name_of(backend);
  }
}

TEST(Constraints, StateFilesRoundTripBitExactWithConstraintsPresent) {
  // The PLY carries no constraints; everything else stays bit-exact.
  const auto dir = scratch_dir();
  ClothState state = small_cloth(6);
  state.mesh.positions[3].z() = 0.1 / 3;
  state.constraints = derived_constraints(state);
  save_state(dir / "s.ply", state);
  const ClothState loaded = load_state(dir / "s.ply", {}, 1.0, 0.002);
  EXPECT_TRUE(loaded.constraints.empty());
  EXPECT_EQ(state_to_ply(loaded), state_to_ply(state));
  for (size_t i = 0; i < state.size(); ++i) EXPECT_EQ(loaded.mesh.positions[i], state.mesh.positions[i]);
}

}  // namespace
}  // namespace clothloop
