// Flatness indexes (paper §4.2): global wrinkledness and coverage on cloths with known truth.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "clothloop/core/cloth_mesh.h"
#include "clothloop/perception/flatness.h"
#include "clothloop/perception/height_map.h"
#include "flatness_internal.h"  // perception/src: the banded plane fits
#include "perception/synthetic.h"

namespace clothloop {
namespace {

using test::cloth;
using test::render_depth;
using test::ridge;
using test::test_camera;

constexpr double kHalf = 0.15;
constexpr double kThickness = 0.002;
constexpr double kPi = std::numbers::pi;

HeightMap height_map_of(const test::HeightField& surface) {
  const Camera camera = test_camera();
  return make_height_map(render_depth(camera, surface), camera);
}

// Three parallel ridges of `amplitude` (m), σ = 4 mm, on the cloth.
test::HeightField ridged_cloth(double amplitude) {
  return cloth(-kHalf, kHalf, -kHalf, kHalf, kThickness,
               test::sum(ridge(amplitude, 0.004, -0.06, 0, kPi / 2),
                         test::sum(ridge(amplitude, 0.004, 0.0, 0, kPi / 2), ridge(amplitude, 0.004, 0.06, 0, kPi / 2))));
}

TEST(GlobalWrinkledness, FlatClothIsZero) {
  const HeightMap map = height_map_of(cloth(-kHalf, kHalf, -kHalf, kHalf, kThickness));
  EXPECT_NEAR(global_wrinkledness(map), 0.0, 1e-9);  // its edge step does not count
  const auto histogram = normal_direction_histogram(map);
  EXPECT_EQ(histogram.size(), 41u);  // 1 + 5 rings × 8 sectors
  EXPECT_EQ(histogram[0], double(cv::countNonZero(map.mask)));
}

TEST(GlobalWrinkledness, GrowsMonotonicallyWithRidgeAmplitude) {
  // A 2 mm ridge (σ = 4 mm) is at most 17° steep, 14° after smoothing: still inside the
  // vertical bin, so the entropy cannot grow before that; beyond it grows strictly.
  const double flat = global_wrinkledness(height_map_of(ridged_cloth(0.0)));
  EXPECT_GE(global_wrinkledness(height_map_of(ridged_cloth(0.002))), flat);
  double previous = flat;
  for (const double amplitude_mm : {4.0, 6.0, 8.0, 12.0, 16.0}) {
    const double value = global_wrinkledness(height_map_of(ridged_cloth(amplitude_mm * 1e-3)));
    EXPECT_GT(value, previous + 0.01) << amplitude_mm << " mm";
    EXPECT_LT(value, std::log(41.0));
    previous = value;
  }
}

TEST(GlobalWrinkledness, UniformSlopeFallsInOneKnownBin) {
  // A plane tilted 20° rising towards world +x (image +u): normals tilt towards image −u,
  // azimuth 180°, ring 15–30°: bin 1 + 0·8 + 4. Entropy 0 (one bin).
  const double slope = std::tan(20 * kPi / 180);
  const HeightMap map = height_map_of(cloth(-kHalf, kHalf, -kHalf, kHalf, 0.06, [=](double x, double) { return slope * x; }));
  const auto histogram = normal_direction_histogram(map);
  const double total = cv::countNonZero(map.mask);
  EXPECT_GT(histogram[1 + 4] / total, 0.99);
  EXPECT_LT(global_wrinkledness(map), 0.1);
}

TEST(GlobalWrinkledness, EqualSplitBetweenTwoBinsIsLn2) {
  // A roof: two planes tilted ±25° (ring 15–30°, azimuths 0° and 180°), equal areas.
  const double slope = std::tan(25 * kPi / 180);
  const HeightMap map = height_map_of(cloth(-kHalf, kHalf, -kHalf, kHalf, 0.08, [=](double x, double) { return -slope * std::abs(x); }));
  NormalHistogramParams params;
  params.smoothing_sigma_px = 0;  // keep the crest sharp: only its own column is misbinned
  const auto histogram = normal_direction_histogram(map, params);
  const double total = cv::countNonZero(map.mask);
  EXPECT_NEAR(histogram[1 + 0] / total, 0.5, 0.01);  // x > 0: falls towards +x, azimuth 0°
  EXPECT_NEAR(histogram[1 + 4] / total, 0.5, 0.01);  // x < 0: azimuth 180°
  // The entropy is that of the histogram: ln 2 plus what the crest's two pixel columns (1.3 %
  // of the cloth, in the vertical bin) add, −0.013·ln 0.013 + … ≈ 0.06.
  double expected = 0.0;
  for (const double count : histogram)
    if (count > 0) expected -= count / total * std::log(count / total);
  EXPECT_NEAR(global_wrinkledness(map, params), expected, 1e-12);
  EXPECT_GT(expected, std::log(2.0));
  EXPECT_LT(expected, std::log(2.0) + 0.07);
}

TEST(GlobalWrinkledness, SlopesDoNotDependOnTheBandHeightOfThePlaneFits) {
  // An off-centre cloth with ridges across and along the bands, so every band boundary cuts
  // through slopes: a band that saw too few context rows (or too many zero rows) would change
  // the slopes next to its edges.
  const HeightMap map = height_map_of(cloth(-0.12, 0.09, -0.08, 0.13, kThickness,
                                            test::sum(ridge(0.012, 0.005, -0.02, 0.01, 0.3),
                                                      ridge(0.008, 0.004, 0.03, -0.02, kPi / 2 + 0.2))));
  cv::Mat1f whole_u, whole_v;
  cv::Mat1b whole_on;
  flatness_detail::plane_fit_gradients(map, 1.0, 100000, whole_u, whole_v, whole_on);
  ASSERT_GT(cv::countNonZero(whole_on), 10000);
  ASSERT_GT(cv::norm(whole_u, cv::NORM_INF), 0.3);  // the ridges are steep
  const auto same_bits = [](const cv::Mat1f& a, const cv::Mat1f& b) {
    return a.size() == b.size() && a.isContinuous() && b.isContinuous() &&
           std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
  };
  for (const double sigma : {1.0, 2.0})
    for (const int band_rows : {1, 2, 5, 17, flatness_detail::kGradientBandRows}) {
      cv::Mat1f reference_u, reference_v, grad_u, grad_v;
      cv::Mat1b reference_on, on;
      flatness_detail::plane_fit_gradients(map, sigma, 100000, reference_u, reference_v, reference_on);
      flatness_detail::plane_fit_gradients(map, sigma, band_rows, grad_u, grad_v, on);
      EXPECT_TRUE(same_bits(grad_u, reference_u)) << "sigma " << sigma << ", bands of " << band_rows;
      EXPECT_TRUE(same_bits(grad_v, reference_v)) << "sigma " << sigma << ", bands of " << band_rows;
      EXPECT_EQ(cv::countNonZero(on != reference_on), 0);
    }
  EXPECT_THROW(flatness_detail::plane_fit_gradients(map, 1.0, 0, whole_u, whole_v, whole_on), std::invalid_argument);
}

TEST(Coverage, FlatClothIsOne) {
  const HeightMap map = height_map_of(cloth(-kHalf, kHalf, -kHalf, kHalf, kThickness));
  EXPECT_NEAR(coverage_from_mask(map, 0.3 * 0.3), 1.0, 0.01);
  EXPECT_NEAR(projected_area_from_mask(map), 0.09, 0.0009);
}

TEST(Coverage, ClothFoldedInHalfIsHalfFromTheMask) {
  // Folded along x = 0: two layers over the left half.
  const HeightMap map = height_map_of(cloth(-kHalf, 0.0, -kHalf, kHalf, 2 * kThickness));
  EXPECT_NEAR(coverage_from_mask(map, 0.3 * 0.3), 0.5, 0.03);
}

ClothMesh grid_cloth(int n, double size) {
  ClothMesh mesh;
  mesh.rows = mesh.cols = n;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      mesh.positions.emplace_back(-size / 2 + size * c / (n - 1), -size / 2 + size * r / (n - 1), kThickness / 2);
  mesh.faces = grid_faces(n, n);
  return mesh;
}

TEST(Coverage, FromTheMeshFlatAndFolded) {
  ClothMesh mesh = grid_cloth(41, 0.5);
  EXPECT_NEAR(coverage_from_mesh(mesh, 0.25), 1.0, 0.01);
  // Rotated by 30° about z (not grid-aligned): still all of it.
  ClothMesh rotated = mesh;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(kPi / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto& p : rotated.positions) p = turn * p;
  EXPECT_NEAR(coverage_from_mesh(rotated, 0.25), 1.0, 0.01);
  // Folded in half: the right half lies mirrored on the left one. The union counts once.
  for (auto& p : mesh.positions)
    if (p.x() > 0) p = {-p.x(), p.y(), 1.5 * kThickness};
  EXPECT_NEAR(surface_area(mesh), 0.25, 1e-3);  // the sum of triangle areas is still the cloth's
  EXPECT_NEAR(coverage_from_mesh(mesh, 0.25), 0.5, 0.03);
  EXPECT_NEAR(coverage_from_mesh(mesh, 0.25, 0.0005), 0.5, 0.005);
  // Crumpled into a quarter: folded again along y.
  for (auto& p : mesh.positions)
    if (p.y() > 0) p = {p.x(), -p.y(), p.z() + 3 * kThickness};
  EXPECT_NEAR(coverage_from_mesh(mesh, 0.25), 0.25, 0.02);
}

TEST(Flatness, AssemblesAndNormalisesWhenCalibrated) {
  Calibration calibration;
  calibration.global = CalibrationRange{0.5, 3.0};
  calibration.coverage = CalibrationRange{1.0, 0.4};
  const Flatness uncalibrated = make_flatness(1.0, std::nullopt, 0.7);
  EXPECT_EQ(uncalibrated.global.raw, 1.0);
  EXPECT_FALSE(uncalibrated.global.normalised);
  EXPECT_FALSE(uncalibrated.local);
  const Flatness calibrated = make_flatness(1.75, 10.0, 0.7, calibration);
  EXPECT_NEAR(*calibrated.global.normalised, 50.0, 1e-12);
  ASSERT_TRUE(calibrated.local);
  EXPECT_EQ(calibrated.local->raw, 10.0);
  EXPECT_FALSE(calibrated.local->normalised);  // no local range in the calibration
  EXPECT_NEAR(*calibrated.coverage.normalised, 50.0, 1e-12);
}

}  // namespace
}  // namespace clothloop
