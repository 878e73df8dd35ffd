// The fast projection (Goldenthal et al. 2007, sim/src/fast_projection.*): one global solve per
// iteration brings every link of a long hanging chain or strip back to its rest length, where
// Gauss–Seidel passes need of the order of N² passes for N links.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

#include "cloth_links.h"      // sim/src
#include "fast_projection.h"  // sim/src

namespace clothloop {
namespace {

using sim_detail::FastProjection, sim_detail::Link, sim_detail::LinkKind;
using Eigen::Vector3d;

constexpr double kSpacing = 0.005;

/// A strip of `rows` × `cols` nodes hanging from its top row (pinned, inverse mass 0) with
/// structural links only, stretched as a Gauss–Seidel solve leaves it: the link below row r
/// longer by `stretch` × (rows − r) / rows, and bowed sideways by 2 % of its length.
struct Strip {
  std::vector<Vector3d> x;
  std::vector<double> inverse_mass;
  std::vector<Link> links;
  int cols;
  int node(int r, int c) const { return r * cols + c; }
};

Strip hanging_strip(int rows, int cols, double stretch) {
  Strip s{{}, {}, {}, cols};
  double z = 0;
  for (int r = 0; r < rows; ++r) {
    if (r > 0) z -= kSpacing * (1 + stretch * double(rows - r) / rows);
    for (int c = 0; c < cols; ++c) {
      s.x.emplace_back(c * kSpacing, 0.02 * rows * kSpacing * std::sin(M_PI * r / rows), z);
      s.inverse_mass.push_back(r == 0 ? 0.0 : 1e5);
    }
  }
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      if (c + 1 < cols) s.links.push_back({s.node(r, c), s.node(r, c + 1), kSpacing, LinkKind::kStructural});
      if (r + 1 < rows) s.links.push_back({s.node(r, c), s.node(r + 1, c), kSpacing, LinkKind::kStructural});
    }
  return s;
}

TEST(FastProjection, AHangingChainOfFortyLinksComesBackToItsLengthInOneSolve) {
  Strip s = hanging_strip(41, 1, 0.3);  // 30 % at the top: what the corner of a 60² drape showed
  FastProjection projection(s.links, s.x.size());
  ASSERT_GT(projection.max_strain(s.x), 0.25);
  std::vector<char> moved(s.x.size(), 0);
  const auto result = projection.project(s.x, s.inverse_mass, 1e-6, 0.0, 10, moved);
  EXPECT_LT(result.max_strain, 1e-6);
  EXPECT_LE(result.iterations, 5) << "Gauss–Seidel passes would need of the order of 40² = 1600";
  EXPECT_EQ(s.x[0], Vector3d::Zero()) << "the pinned node stays";
  EXPECT_FALSE(moved[0]);
}

TEST(FastProjection, AHangingStripConvergesWithinAFewSolves) {
  Strip s = hanging_strip(60, 12, 0.2);
  const std::vector<Vector3d> start = s.x;
  FastProjection projection(s.links, s.x.size());
  std::vector<char> moved(s.x.size(), 0);
  const auto result = projection.project(s.x, s.inverse_mass, 1e-4, 0.0, 10, moved);
  EXPECT_LT(result.max_strain, 1e-4);
  EXPECT_LE(result.iterations, 5);
  for (int c = 0; c < s.cols; ++c) EXPECT_EQ(s.x[size_t(c)], start[size_t(c)]) << "pinned top row";
}

TEST(FastProjection, LinksWithinTheBandKeepTheirLength) {
  // A soft fabric may stretch a little: only links beyond the band are shortened, to its edge.
  std::vector<Vector3d> x{{0, 0, 0}, {0, 0, -0.0101}, {0, 0, -0.0251}};  // strains 1 % and 50 %
  const std::vector<double> w{0, 1, 1};
  const std::vector<Link> links{{0, 1, 0.01, LinkKind::kStructural}, {1, 2, 0.01, LinkKind::kStructural}};
  FastProjection projection(links, x.size());
  std::vector<char> moved(x.size(), 0);
  projection.project(x, w, 0.021, 0.02, 10, moved);
  EXPECT_NEAR((x[1] - x[0]).norm(), 0.0101, 1e-7);
  EXPECT_NEAR((x[2] - x[1]).norm(), 0.0102, 1e-7);
}

TEST(FastProjection, AContactConstraintKeepsANodeOnItsPlane) {
  // Node 1 may only slide in the plane z = const (freedom I − e_z e_zᵀ); the chain below it is
  // pulled up to length instead of node 1 being pulled down.
  std::vector<Vector3d> x{{0, 0, 0}, {0.01, 0, 0}, {0.01, 0, -0.02}};
  const std::vector<double> w{0, 1, 1};
  const std::vector<Link> links{{0, 1, 0.01, LinkKind::kStructural}, {1, 2, 0.01, LinkKind::kStructural}};
  std::vector<Eigen::Matrix3d> freedom(3, Eigen::Matrix3d::Identity());
  freedom[1] = Eigen::Matrix3d::Identity() - Vector3d::UnitZ() * Vector3d::UnitZ().transpose();
  FastProjection projection(links, x.size());
  std::vector<char> moved(x.size(), 0);
  for (int k = 0; k < 5; ++k) projection.iterate(x, w, 0.0, moved, &freedom);
  EXPECT_EQ(x[1].z(), 0.0);
  EXPECT_LT(projection.max_strain(x), 1e-6);
}

}  // namespace
}  // namespace clothloop
