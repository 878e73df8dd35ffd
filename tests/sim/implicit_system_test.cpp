// The backward-Euler system that bending and shear integrate through (sim/src/bending.h,
// ImplicitSystem): its three-coordinate solve is Eigen's per-coordinate SimplicialLDLT solve,
// bit for bit, and solves the system it was given.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cmath>
#include <cstdint>
#include <vector>

#include "bending.h"

namespace clothloop::sim_detail {
namespace {

using Eigen::Vector3d;

/// Deterministic values in [-1, 1) (a 64-bit LCG), so the test needs no seed of its own.
struct Values {
  std::uint64_t state = 12345;
  double next() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(state >> 11) / double(1ULL << 53) * 2 - 1;
  }
};

/// A grid cloth's bending matrix with masses, kinematic nodes (a held corner and a pinned row
/// stretch), right-hand sides and given velocities that exercise every branch: zero entries of
/// the right-hand side (skipped by the sweep) and kinematic columns (the coupling).
struct Problem {
  Eigen::SparseMatrix<double> K = grid_bending_matrix(9, 11, 0.01, 0.012);
  std::vector<double> masses;
  std::vector<char> kinematic;
  std::vector<Vector3d> rhs, v;
  double weight = 2.5e-3;

  Problem() {
    Values values;
    const size_t n = size_t(K.rows());
    for (size_t i = 0; i < n; ++i) {
      masses.push_back(1e-4 * (1.5 + values.next()));
      kinematic.push_back(i == 0 || (i >= 40 && i < 44) || i == n - 1);
      Vector3d r(values.next(), values.next(), values.next());
      if (i % 7 == 3) r[int(i % 3)] = 0.0;  // a zero coordinate
      rhs.push_back(1e-4 * r);
      v.emplace_back(values.next(), values.next(), values.next());
    }
  }
};

/// The solve before the three-coordinate one: Eigen, one coordinate at a time.
std::vector<Vector3d> eigen_per_coordinate(ImplicitSystem& system, const Problem& problem) {
  const Eigen::Index n = Eigen::Index(problem.v.size());
  std::vector<Vector3d> v = problem.v;
  for (int d = 0; d < 3; ++d) {
    Eigen::VectorXd rhs(n), kinematic_v(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const bool held = problem.kinematic[size_t(i)];
      kinematic_v[i] = held ? problem.v[size_t(i)][d] : 0.0;
      rhs[i] = held ? problem.v[size_t(i)][d] : problem.rhs[size_t(i)][d];
    }
    rhs -= system.coupling * kinematic_v;
    const Eigen::VectorXd solution = system.solver.solve(rhs);
    for (Eigen::Index i = 0; i < n; ++i)
      if (!problem.kinematic[size_t(i)]) v[size_t(i)][d] = solution[i];
  }
  return v;
}

TEST(ImplicitSystem, SolvesTheThreeCoordinatesExactlyAsEigenSolvesEachOne) {
  const Problem problem;
  ImplicitSystem system;
  ASSERT_TRUE(system.factorise(problem.K, problem.masses, problem.kinematic, problem.weight));
  const std::vector<Vector3d> expected = eigen_per_coordinate(system, problem);
  std::vector<Vector3d> rhs = problem.rhs, v = problem.v;
  system.solve(rhs, v, problem.kinematic);
  for (size_t i = 0; i < v.size(); ++i)
    for (int d = 0; d < 3; ++d) EXPECT_EQ(v[i][d], expected[i][d]) << "node " << i << " coordinate " << d;
}

// (M + w K) v' = rhs on the free rows, with the kinematic nodes at their given velocity.
TEST(ImplicitSystem, SolutionSatisfiesTheBackwardEulerSystemWithKinematicNodesHeld) {
  const Problem problem;
  ImplicitSystem system;
  ASSERT_TRUE(system.factorise(problem.K, problem.masses, problem.kinematic, problem.weight));
  std::vector<Vector3d> rhs = problem.rhs, v = problem.v;
  system.solve(rhs, v, problem.kinematic);
  const size_t n = v.size();
  std::vector<Vector3d> Kv(n, Vector3d::Zero());
  multiply(problem.K, v, Kv);
  // Backward stability: the residual is rounding of the terms |A| |v|, not of their sum.
  std::vector<double> row_scale(n, 0.0);
  for (int col = 0; col < problem.K.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(problem.K, col); it; ++it)
      row_scale[size_t(it.row())] += problem.weight * std::abs(it.value()) * v[size_t(col)].norm();
  for (size_t i = 0; i < n; ++i) {
    if (problem.kinematic[i]) {
      EXPECT_EQ(v[i], problem.v[i]) << "kinematic node " << i;
      continue;
    }
    const Vector3d residual = problem.masses[i] * v[i] + problem.weight * Kv[i] - problem.rhs[i];
    EXPECT_LT(residual.norm(), 1e-13 * (row_scale[i] + problem.rhs[i].norm())) << "node " << i;
  }
}

}  // namespace
}  // namespace clothloop::sim_detail
