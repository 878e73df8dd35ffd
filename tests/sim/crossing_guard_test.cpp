// Continuous collision tests and the crossing guard: a point or an edge moving through a
// triangle or an edge within one step is found at the time it happens, and the guard leaves a
// step's motion free of crossings where the proximity passes alone would not.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <vector>

#include "clothloop/core/cloth_mesh.h"
#include "continuous_collision.h"  // sim/src
#include "crossing_guard.h"        // sim/src
#include "mesh_checks.h"           // sim/src

namespace clothloop::sim_detail {
namespace {

using V = Eigen::Vector3d;

Motion still(const V& x) { return {x, x}; }

TEST(ContinuousCollision, PointThroughTriangleIsFoundAtTheTimeItCrosses) {
  // Point from z = +0.3 to z = −0.1 through the plane z = 0: t = 0.75; normal towards where it
  // came from (+z).
  const auto hit = vertex_face_impact({V(0.2, 0.2, 0.3), V(0.2, 0.2, -0.1)}, still(V(0, 0, 0)), still(V(1, 0, 0)),
                                      still(V(0, 1, 0)), 1e-6);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->time, 0.75, 1e-9);
  EXPECT_NEAR(hit->normal.z(), 1.0, 1e-12);
  // Relative position of the point from the face point it touches is Σ weights x.
  EXPECT_NEAR(hit->weights[0], 1.0, 1e-12);
  EXPECT_NEAR(hit->weights[1] + hit->weights[2] + hit->weights[3], -1.0, 1e-12);
}

TEST(ContinuousCollision, TriangleSweepingOverAStillPointIsACrossingToo) {
  // Only the triangle moves (down through the point): the same crossing, seen relatively.
  const auto hit = vertex_face_impact(still(V(0.2, 0.2, 0)), {V(0, 0, -0.2), V(0, 0, 0.2)},
                                      {V(1, 0, -0.2), V(1, 0, 0.2)}, {V(0, 1, -0.2), V(0, 1, 0.2)}, 1e-6);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->time, 0.5, 1e-9);
  EXPECT_NEAR(hit->normal.z(), 1.0, 1e-12);  // the face started below the point
}

TEST(ContinuousCollision, PointPassingBesideTheTriangleOrStayingInItsPlaneIsNot) {
  EXPECT_FALSE(vertex_face_impact({V(1.2, 1.2, 0.3), V(1.2, 1.2, -0.1)}, still(V(0, 0, 0)), still(V(1, 0, 0)),
                                  still(V(0, 1, 0)), 1e-6));
  // A flat cloth sliding in its plane: coplanar all along, never a change of side.
  EXPECT_FALSE(vertex_face_impact({V(1.5, 0.2, 0), V(1.1, 0.2, 0)}, still(V(0, 0, 0)), still(V(1, 0, 0)),
                                  still(V(0, 1, 0)), 1e-6));
  // Approaching and stopping 1 mm short of the face.
  EXPECT_FALSE(vertex_face_impact({V(0.2, 0.2, 0.3), V(0.2, 0.2, 0.001)}, still(V(0, 0, 0)), still(V(1, 0, 0)),
                                  still(V(0, 1, 0)), 1e-4));
}

TEST(ContinuousCollision, PointEndingOnTheFaceCountsAsTouching) {
  const auto hit = vertex_face_impact({V(0.2, 0.2, 0.3), V(0.2, 0.2, 1e-7)}, still(V(0, 0, 0)), still(V(1, 0, 0)),
                                      still(V(0, 1, 0)), 1e-4);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->time, 1.0);
  EXPECT_GT(hit->normal.z(), 0.99);
}

TEST(ContinuousCollision, EdgeThroughEdgeIsFoundAtTheTimeItCrosses) {
  // Edge along x at height z = 0.4 → −0.4 through a still edge along y at z = 0: t = 0.5.
  const auto hit = edge_edge_impact({V(-1, 0, 0.4), V(-1, 0, -0.4)}, {V(1, 0, 0.4), V(1, 0, -0.4)},
                                    still(V(0, -1, 0)), still(V(0, 1, 0)), 1e-6);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->time, 0.5, 1e-9);
  EXPECT_NEAR(hit->normal.z(), 1.0, 1e-12);  // the moving edge came from above
  // The touching points are the middles of both edges.
  EXPECT_NEAR(hit->weights[0], 0.5, 1e-9);
  EXPECT_NEAR(hit->weights[2], -0.5, 1e-9);
}

TEST(ContinuousCollision, EdgesPassingEachOtherByAreNot) {
  // The moving edge passes beyond the end of the still one.
  EXPECT_FALSE(edge_edge_impact({V(-1, 2, 0.4), V(-1, 2, -0.4)}, {V(1, 2, 0.4), V(1, 2, -0.4)}, still(V(0, -1, 0)),
                                still(V(0, 1, 0)), 1e-6));
  // Parallel edges crossing each other's line only (no common normal) are left to vertex–face.
  EXPECT_FALSE(edge_edge_impact({V(0, 0, 0.4), V(0, 0, -0.4)}, {V(1, 0, 0.4), V(1, 0, -0.4)}, still(V(0, 1, 0)),
                                still(V(1, 1, 0)), 1e-6));
}

/// A 2 × 2 cm square of two triangles at z = 0 and a separate triangle above it.
struct TwoSheets {
  std::vector<std::array<int, 3>> faces{{0, 1, 2}, {0, 2, 3}, {4, 5, 6}};
  std::vector<V> x_start{V(0, 0, 0),          V(0.02, 0, 0),        V(0.02, 0.02, 0),      V(0, 0.02, 0),
                         V(0.005, 0.005, 0.004), V(0.015, 0.005, 0.004), V(0.010, 0.015, 0.004)};
  std::vector<double> inverse_mass = std::vector<double>(7, 1.0);
  std::vector<char> on_table = std::vector<char>(7, 0);
};

/// Height of the (deformed) sheet, faces 0 and 1, under the point p.
double sheet_height_at(const TwoSheets& s, const std::vector<V>& x, const V& p) {
  for (int f = 0; f < 2; ++f) {
    const auto& face = s.faces[size_t(f)];
    const Eigen::Vector2d a = x[size_t(face[0])].head<2>(), b = x[size_t(face[1])].head<2>(),
                          c = x[size_t(face[2])].head<2>(), q = p.head<2>();
    Eigen::Matrix2d m;
    m << b - a, c - a;
    const Eigen::Vector2d uv = m.inverse() * (q - a);
    if (uv.minCoeff() < 0 || uv.sum() > 1) continue;
    return (1 - uv.sum()) * x[size_t(face[0])].z() + uv[0] * x[size_t(face[1])].z() + uv[1] * x[size_t(face[2])].z();
  }
  return -1;
}

bool intersect(const std::vector<std::array<int, 3>>& faces, const std::vector<V>& x) {
  ClothMesh mesh;
  mesh.faces = faces;
  mesh.positions = x;
  return !self_intersections(mesh).empty();
}

/// The step in which the triangle falls 7 mm, wholly through the sheet, and its positions after
/// the guard (tolerance 0.1 mm, separation 0.5 mm).
struct GuardedFall {
  std::vector<V> unguarded, x;
  std::vector<char> touched = std::vector<char>(7, 0);
  GuardStats stats;
};
GuardedFall guarded_fall(const TwoSheets& s) {
  GuardedFall fall;
  fall.unguarded = s.x_start;
  for (int k = 4; k < 7; ++k) fall.unguarded[size_t(k)].z() = -0.003;
  fall.x = fall.unguarded;
  CrossingGuard guard(s.faces, 0.01, 1e-4, 5e-4);
  guard.apply(fall.x, s.x_start, s.inverse_mass, {s.on_table, V::UnitZ()}, fall.touched);
  fall.stats = guard.stats();
  return fall;
}

TEST(CrossingGuard, TriangleFallingThroughASheetInOneStepIsStoppedOnItsSide) {
  const TwoSheets s;
  ASSERT_FALSE(intersect(s.faces, s.x_start));
  const GuardedFall fall = guarded_fall(s);
  // Wholly through by the end of the step: no check of the end state alone could tell.
  ASSERT_FALSE(intersect(s.faces, fall.unguarded));
  EXPECT_GT(fall.stats.impacts, 0);
  // Pushed apart inelastically: the sheet is carried down with the falling triangle, which
  // stays above it.
  for (int k = 4; k < 7; ++k) {
    const double below = sheet_height_at(s, fall.x, fall.x[size_t(k)]);
    EXPECT_GT(fall.x[size_t(k)].z(), below) << "node " << k << " went through";
    EXPECT_LT(below, 0.0);
  }
  EXPECT_FALSE(intersect(s.faces, fall.x));
  EXPECT_TRUE(fall.touched[4] && fall.touched[0]);
}

TEST(CrossingGuard, SheetLyingOnTheTableStaysAndTheUpperLayerIsLifted) {
  TwoSheets s;
  for (int k = 0; k < 4; ++k) s.on_table[size_t(k)] = 1;
  const GuardedFall fall = guarded_fall(s);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(fall.x[size_t(k)].z(), 0.0) << "the table holds node " << k;
  for (int k = 4; k < 7; ++k) EXPECT_NEAR(fall.x[size_t(k)].z(), 5e-4, 1e-9);  // the separation above
  EXPECT_FALSE(intersect(s.faces, fall.x));
}

TEST(CrossingGuard, HeldSheetStaysWhereTheGripperHasItAndTheTriangleStopsAbove) {
  TwoSheets s;
  for (int k = 0; k < 4; ++k) s.inverse_mass[size_t(k)] = 0;  // held: only the gripper moves them
  const GuardedFall fall = guarded_fall(s);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(fall.x[size_t(k)], s.x_start[size_t(k)]);
  for (int k = 4; k < 7; ++k) EXPECT_GT(fall.x[size_t(k)].z(), 0.0);
  EXPECT_FALSE(intersect(s.faces, fall.x));
}

// With friction (ContactParams::guard_friction) an impact also shortens the pair's sliding by up
// to μ × its normal correction (Bridson et al. 2002 §7.2): the triangle falling 7 mm through the
// held sheet while sliding 2 mm sideways is stopped 3.5 mm below where it would have gone, so at
// μ = 0.5 it keeps at most 2 − 1.75 = 0.25 mm of its slide; frictionless it keeps all 2 mm.
TEST(CrossingGuard, FrictionShortensTheSlideOfAnImpactByMuTimesItsCorrection) {
  TwoSheets s;
  for (int k = 0; k < 4; ++k) s.inverse_mass[size_t(k)] = 0;
  for (double mu : {0.0, 0.5}) {
    std::vector<V> x = s.x_start;
    for (int k = 4; k < 7; ++k) x[size_t(k)] += V(0.002, 0, -0.007);
    std::vector<char> touched(7, 0);
    CrossingGuard guard(s.faces, 0.01, 1e-4, 5e-4, mu);
    guard.apply(x, s.x_start, s.inverse_mass, {s.on_table, V::UnitZ()}, touched);
    EXPECT_FALSE(intersect(s.faces, x));
    for (int k = 4; k < 7; ++k) {
      const V moved = x[size_t(k)] - s.x_start[size_t(k)];
      EXPECT_NEAR(x[size_t(k)].z(), 5e-4, 1e-9) << "node " << k;  // the separation above the sheet
      if (mu == 0) EXPECT_NEAR(moved.x(), 0.002, 1e-9) << "node " << k;
      else EXPECT_NEAR(moved.x(), 0.002 - mu * 0.0035, 1e-9) << "node " << k;
    }
  }
}

// The broad phase works in a frame moving with the cloth (spatial_hash.h, StepFrame): a common
// translation of every node changes no distance at any moment of the step, so the guard must
// find the same crossing and stop it the same way, however fast the two sheets fly together.
TEST(CrossingGuard, TheSameFallIsStoppedWhileBothSheetsFlyTogether) {
  const V flight(0.04, -0.03, -0.02);  // m in the step: 12 m/s at 1/240 s
  TwoSheets s;
  std::vector<V> x = s.x_start;
  for (int k = 4; k < 7; ++k) x[size_t(k)].z() = -0.003;
  for (V& p : x) p += flight;
  ASSERT_FALSE(intersect(s.faces, x));  // wholly through at the end, as at rest
  std::vector<char> touched(7, 0);
  CrossingGuard guard(s.faces, 0.01, 1e-4, 5e-4);
  guard.apply(x, s.x_start, s.inverse_mass, {s.on_table, V::UnitZ()}, touched);
  EXPECT_GT(guard.stats().impacts, 0);
  const GuardedFall at_rest = guarded_fall(s);
  for (size_t k = 0; k < 7; ++k) EXPECT_LT((x[k] - flight - at_rest.x[k]).norm(), 1e-9) << "node " << k;
  for (int k = 4; k < 7; ++k) EXPECT_GT(x[size_t(k)].z(), sheet_height_at(s, x, x[size_t(k)])) << "node " << k;
}

/// A flat n × n sheet of `spacing` (m) at z = 0, two triangles per cell.
struct Sheet {
  std::vector<std::array<int, 3>> faces;
  std::vector<V> x;
};
Sheet flat_sheet(int n, double spacing) {
  Sheet sheet;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) sheet.x.push_back(V(i * spacing, j * spacing, 0));
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i;
      sheet.faces.push_back({a, a + 1, a + n + 1});
      sheet.faces.push_back({a, a + n + 1, a + n});
    }
  return sheet;
}

// Before the moving frame, a sheet sliding at 12 m/s swept boxes 10 cm long in every step and
// the guard paired every node with most of the sheet's faces.
TEST(CrossingGuard, ASheetFlyingAsAWholeHasTheBroadPhaseOfASheetAtRest) {
  const Sheet sheet = flat_sheet(20, 0.01);
  const size_t n = sheet.x.size();
  const std::vector<double> inverse_mass(n, 1.0);
  const std::vector<char> on_table(n, 0);
  auto pairs_after_one_step = [&](const V& motion) {
    CrossingGuard guard(sheet.faces, 0.01, 1e-4, 5e-4);
    std::vector<V> x = sheet.x;
    for (V& p : x) p += motion;
    std::vector<char> touched(n, 0);
    guard.apply(x, sheet.x, inverse_mass, {on_table, V::UnitZ()}, touched);
    EXPECT_EQ(guard.stats().impacts, 0);
    EXPECT_EQ(guard.stats().broad_phases, 1);
    return guard.stats().vertex_face_pairs + guard.stats().edge_edge_pairs;
  };
  const long at_rest = pairs_after_one_step(V(0, 0, 5e-4));  // below the frame's threshold
  const long flying = pairs_after_one_step(V(0.05, 0.0, -0.01));
  EXPECT_GT(at_rest, 0);
  EXPECT_LE(flying, at_rest) << "at rest " << at_rest;
}

}  // namespace
}  // namespace clothloop::sim_detail
