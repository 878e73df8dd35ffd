// Clustering-based wrinkles (paper §3.2) on synthetic cloths with known ridges.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "clothloop/perception/clustering.h"
#include "clothloop/perception/height_map.h"
#include "perception/synthetic.h"

namespace clothloop {
namespace {

using test::cloth;
using test::render_depth;
using test::ridge;
using test::test_camera;

constexpr double kHalf = 0.15;        // cloth 0.3 m × 0.3 m ≈ 158 px square
constexpr double kThickness = 0.002;
constexpr double kAmplitude = 0.010;  // 10 mm ridges...
constexpr double kSigma = 0.004;      // ...σ = 4 mm
constexpr double kPi = std::numbers::pi;

HeightMap height_map_of(const test::HeightField& extra) {
  const Camera camera = test_camera();
  return make_height_map(render_depth(camera, cloth(-kHalf, kHalf, -kHalf, kHalf, kThickness, extra)), camera);
}

// Image direction of a world direction (angle from +x towards +y): the camera flips y.
Eigen::Vector2d image_direction(double angle) { return {std::cos(angle), -std::sin(angle)}; }

double angle_between_lines_deg(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / kPi;
}

// Distance (px) from an image point to the image of the world line through (x, y) at `angle`.
double distance_to_line_px(const Eigen::Vector2d& p, double x, double y, double angle) {
  const Eigen::Vector3d a = test_camera().project({x, y, kThickness + kAmplitude});
  const Eigen::Vector2d d = image_direction(angle);
  const Eigen::Vector2d q = p - a.head<2>();
  return std::abs(q.x() * d.y() - q.y() * d.x());
}

TEST(Clustering, FlatClothHasNoWrinkles) {
  const ClusteringResult result = analyse_clustering(height_map_of(nullptr));
  EXPECT_TRUE(result.wrinkles.empty());
  EXPECT_EQ(cv::countNonZero(result.wrinkled), 0);
  EXPECT_LT(result.feature_mean_mm, 1e-3);
}

TEST(Clustering, OneStraightRidgeIsOneWrinkleOnIt) {
  for (const double angle : {kPi / 2, kPi / 6, 0.0}) {
    SCOPED_TRACE("ridge at " + std::to_string(angle * 180 / kPi) + " deg");
    const HeightMap map = height_map_of(ridge(kAmplitude, kSigma, 0.0, 0.0, angle));
    const ClusteringResult result = analyse_clustering(map);
    ASSERT_EQ(result.wrinkles.size(), 1u);
    const Wrinkle& w = result.wrinkles[0];
    EXPECT_LT(distance_to_line_px(w.centre_px, 0.0, 0.0, angle), 5.0);
    // The ridge crosses the cloth through its centre: the wrinkle centre is near the middle.
    const Eigen::Vector3d middle = test_camera().project({0.0, 0.0, kThickness});
    EXPECT_LT((w.centre_px - middle.head<2>()).norm(), 5.0);
    EXPECT_LT(angle_between_lines_deg(w.direction_px, image_direction(angle)), 10.0);
    EXPECT_NEAR(w.direction_px.norm(), 1.0, 1e-12);
    EXPECT_GE(w.direction_px.x(), 0.0);
    // The ridge spans the cloth (≈ 158 px at 0°/90°, more on the diagonal): endpoints near the
    // cloth's border, on the ridge line.
    EXPECT_GT(w.length_px, 120.0);
    EXPECT_NEAR(w.length_mm, w.length_px * map.mm_per_px, 1e-9);
    // (8 px: where the ridge meets the cloth border the wrinkled band widens a little.)
    for (const auto& end : w.endpoints_px) EXPECT_LT(distance_to_line_px(end, 0.0, 0.0, angle), 8.0);
    EXPECT_FALSE(w.height_mm.has_value());
    EXPECT_FALSE(w.width_mm.has_value());
    EXPECT_GT(w.score, 0.0);
    // Score = Σ F over the wrinkle's pixels (here: all wrinkled pixels).
    double total = 0.0;
    for (int v = 0; v < map.height_mm.rows; ++v)
      for (int u = 0; u < map.height_mm.cols; ++u)
        if (result.wrinkled(v, u)) total += result.feature_mm(v, u);
    EXPECT_NEAR(w.score, total, 1e-6 * total);
    EXPECT_EQ(w.pixel_count, cv::countNonZero(result.wrinkled));
    EXPECT_GE(w.ridge_px.size(), 2u);
  }
}

TEST(Clustering, TwoRidges60PxApartAreTwoWrinkles) {
  const double gap = 60.0 / 525.0;  // 60 px at 1 m
  const HeightMap map = height_map_of(test::sum(ridge(kAmplitude, kSigma, -gap / 2, 0.0, kPi / 2),
                                                ridge(kAmplitude, kSigma, gap / 2, 0.0, kPi / 2)));
  const ClusteringResult result = analyse_clustering(map);
  ASSERT_EQ(result.wrinkles.size(), 2u);
  // Each ridge has exactly one wrinkle on it.
  for (const double x : {-gap / 2, gap / 2}) {
    int matched = 0;
    for (const Wrinkle& w : result.wrinkles)
      if (distance_to_line_px(w.centre_px, x, 0.0, kPi / 2) < 5.0) {
        ++matched;
        EXPECT_LT(angle_between_lines_deg(w.direction_px, {0, 1}), 10.0);
      }
    EXPECT_EQ(matched, 1) << "ridge at x = " << x;
  }
  EXPECT_GE(result.wrinkles[0].score, result.wrinkles[1].score);
}

TEST(Clustering, TwoRidges15PxApartMergeIntoOneWrinkle) {
  // The paper (§3.3 opening): patches overlapping adjacent wrinkles merge them. Here the two
  // wrinkled bands touch, so one wrinkle lies between the ridges, along them.
  const double gap = 15.0 / 525.0;
  const HeightMap map = height_map_of(test::sum(ridge(kAmplitude, kSigma, -gap / 2, 0.0, kPi / 2),
                                                ridge(kAmplitude, kSigma, gap / 2, 0.0, kPi / 2)));
  const ClusteringResult result = analyse_clustering(map);
  ASSERT_EQ(result.wrinkles.size(), 1u);
  EXPECT_LT(distance_to_line_px(result.wrinkles[0].centre_px, 0.0, 0.0, kPi / 2), 3.0);
  EXPECT_LT(angle_between_lines_deg(result.wrinkles[0].direction_px, {0, 1}), 10.0);
}

TEST(Clustering, WrinklesAreRankedByScore) {
  // A tall and a low ridge, far apart: the tall one ranks first.
  const HeightMap map = height_map_of(test::sum(ridge(0.015, kSigma, -0.08, 0.0, kPi / 2),
                                                ridge(0.006, kSigma, 0.08, 0.0, kPi / 2)));
  const ClusteringResult result = analyse_clustering(map);
  ASSERT_EQ(result.wrinkles.size(), 2u);
  EXPECT_LT(distance_to_line_px(result.wrinkles[0].centre_px, -0.08, 0.0, kPi / 2), 5.0);
  EXPECT_GT(result.wrinkles[0].score, result.wrinkles[1].score);
  // Every K-means centre of a kept wrinkle points at a valid rank.
  for (const int w : result.cluster_wrinkle) EXPECT_LT(w, int(result.wrinkles.size()));
}

TEST(Clustering, IsDeterministic) {
  const HeightMap map = height_map_of(test::sum(ridge(kAmplitude, kSigma, 0.02, 0.0, 0.3),
                                                ridge(0.008, kSigma, -0.05, 0.03, 1.2)));
  const ClusteringResult a = analyse_clustering(map), b = analyse_clustering(map);
  ASSERT_EQ(a.wrinkles.size(), b.wrinkles.size());
  for (size_t i = 0; i < a.wrinkles.size(); ++i) {
    EXPECT_EQ(a.wrinkles[i].centre_px, b.wrinkles[i].centre_px);
    EXPECT_EQ(a.wrinkles[i].score, b.wrinkles[i].score);
  }
  EXPECT_EQ(a.cluster_centres_px, b.cluster_centres_px);
}

TEST(Clustering, ParametersAreHonoured) {
  const double gap = 60.0 / 525.0;
  const HeightMap map = height_map_of(test::sum(ridge(kAmplitude, kSigma, -gap / 2, 0.0, kPi / 2),
                                                ridge(kAmplitude, kSigma, gap / 2, 0.0, kPi / 2)));
  ClusteringParams params;
  params.merge_distance_px = 80;  // wider than the ridges' spacing: one wrinkle
  EXPECT_EQ(analyse_clustering(map, params).wrinkles.size(), 1u);
  params = {};
  params.min_feature_mm = 1e3;  // nothing is that rough
  EXPECT_TRUE(analyse_clustering(map, params).wrinkles.empty());
  params = {};
  params.pixels_per_cluster = 50;  // more, smaller clusters; still two wrinkles
  const ClusteringResult fine = analyse_clustering(map, params);
  EXPECT_EQ(fine.wrinkles.size(), 2u);
  EXPECT_GT(fine.cluster_centres_px.size(), analyse_clustering(map).cluster_centres_px.size());
}

// Brute-force AMD for comparison: the definition, pixel by pixel.
cv::Mat1f brute_force_amd(const cv::Mat1f& h, const cv::Mat1b& mask, int size) {
  cv::Mat1f out(h.size(), 0.0f);
  const int back = size / 2, forward = size - 1 - size / 2;
  for (int v = 0; v < h.rows; ++v)
    for (int u = 0; u < h.cols; ++u) {
      if (!mask(v, u) || !std::isfinite(h(v, u))) continue;
      double sum = 0, count = 0;
      for (int q = v - back; q <= v + forward; ++q)
        for (int p = u - back; p <= u + forward; ++p)
          if (q >= 0 && p >= 0 && q < h.rows && p < h.cols && mask(q, p) && std::isfinite(h(q, p)))
            sum += h(q, p), ++count;
      const double mean = sum / count;
      double deviation = 0;
      for (int q = v - back; q <= v + forward; ++q)
        for (int p = u - back; p <= u + forward; ++p)
          if (q >= 0 && p >= 0 && q < h.rows && p < h.cols && mask(q, p) && std::isfinite(h(q, p)))
            deviation += std::abs(h(q, p) - mean);
      out(v, u) = float(deviation / count);
    }
  return out;
}

TEST(AbsoluteMeanDeviation, MatchesTheDefinitionExactly) {
  std::mt19937 random(3);
  std::uniform_real_distribution<float> height(0.0f, 20.0f);
  cv::Mat1f h(60, 70);
  cv::Mat1b mask(h.size());
  for (int v = 0; v < h.rows; ++v)
    for (int u = 0; u < h.cols; ++u) {
      h(v, u) = (random() % 17 == 0) ? std::numeric_limits<float>::quiet_NaN() : height(random);
      mask(v, u) = (u + v > 20 && random() % 9 != 0) ? 255 : 0;  // irregular, touching the border
    }
  for (const int size : {1, 5, 10, 20}) {
    const cv::Mat1f fast = absolute_mean_deviation(h, mask, size), slow = brute_force_amd(h, mask, size);
    double worst = 0;
    for (int v = 0; v < h.rows; ++v)
      for (int u = 0; u < h.cols; ++u) worst = std::max(worst, double(std::abs(fast(v, u) - slow(v, u))));
    EXPECT_LT(worst, 1e-4) << "patch " << size;
  }
}

TEST(AbsoluteMeanDeviation, OfAStepIsKnown) {
  // A step of 10 mm across a 10-pixel patch: half the pixels at 0, half at 10 → AMD = 5 mm
  // where the patch straddles the step evenly.
  cv::Mat1f h(30, 30, 0.0f);
  h.colRange(15, 30).setTo(10.0f);
  const cv::Mat1b mask(h.size(), uchar(255));
  const cv::Mat1f amd = absolute_mean_deviation(h, mask, 10);
  EXPECT_NEAR(amd(15, 15), 5.0f, 1e-5);  // patch columns 10..19: five at 0, five at 10
  EXPECT_NEAR(amd(15, 3), 0.0f, 1e-6);
  EXPECT_NEAR(amd(15, 27), 0.0f, 1e-6);
}

}  // namespace
}  // namespace clothloop
