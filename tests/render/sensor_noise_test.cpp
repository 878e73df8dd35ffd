// The Kinect-like sensor model against its own definition: σ(z) = 1.5 mm (z / 1 m)²,
// 1 mm quantisation, dropouts at discontinuities, determinism.
#include "clothloop/render/sensor_noise.h"

#include <gtest/gtest.h>

#include <cmath>

#include "clothloop/core/errors.h"

namespace clothloop {
namespace {

struct Stats {
  double mean = 0, sd = 0;
  int valid = 0;
};

Stats stats(const cv::Mat1f& image) {
  double sum = 0, sum2 = 0;
  int n = 0;
  for (float z : cv::Mat_<float>(image))
    if (std::isfinite(z)) {
      sum += z;
      sum2 += double(z) * z;
      ++n;
    }
  const double mean = sum / n;
  return {mean, std::sqrt(std::max(0.0, sum2 / n - mean * mean)), n};
}

TEST(SensorNoise, NoneReturnsTheExactDepth) {
  cv::Mat1f depth(20, 30, 0.8f);
  depth(3, 4) = NAN;
  const cv::Mat1f out = apply_sensor_noise(depth, SensorNoise::none, 7);
  EXPECT_TRUE(std::isnan(out(3, 4)));
  EXPECT_EQ(out(10, 10), 0.8f);
  EXPECT_NE(out.data, depth.data);  // a copy, the input stays untouched
}

TEST(SensorNoise, KinectSigmaAtOneMetreMatchesTheModel) {
  const cv::Mat1f plane(480, 640, 1.0f);
  const Stats s = stats(apply_sensor_noise(plane, SensorNoise::kinect, 42));
  // Quantising to q adds q²/12 of variance (Sheppard's correction): expected ≈ 1.53 mm.
  const double model = 0.0015;
  EXPECT_NEAR(s.sd, model, 0.1 * model);
  EXPECT_NEAR(s.sd, std::sqrt(model * model + 0.001 * 0.001 / 12), 0.02 * model);
  EXPECT_NEAR(s.mean, 1.0, 1e-4);  // unbiased
}

TEST(SensorNoise, SigmaGrowsWithTheSquareOfDepth) {
  KinectNoise model;
  model.quantisation = 0;  // isolate the Gaussian part
  const Stats near = stats(apply_sensor_noise(cv::Mat1f(300, 300, 0.7f), SensorNoise::kinect, 1, model));
  const Stats far = stats(apply_sensor_noise(cv::Mat1f(300, 300, 2.0f), SensorNoise::kinect, 1, model));
  EXPECT_NEAR(near.sd, 0.0015 * 0.49, 0.05 * 0.0015 * 0.49);
  EXPECT_NEAR(far.sd, 0.0015 * 4.0, 0.05 * 0.006);
}

TEST(SensorNoise, ReadingsAreQuantisedToMillimetres) {
  const cv::Mat1f out = apply_sensor_noise(cv::Mat1f(50, 50, 1.2345f), SensorNoise::kinect, 3);
  for (float z : cv::Mat_<float>(out))
    if (std::isfinite(z)) {
      ASSERT_NEAR(z * 1000.0, std::round(z * 1000.0), 1e-3);
    }
}

TEST(SensorNoise, DropsOutAtDepthDiscontinuitiesOnly) {
  // Left half at 0.9 m, right half at 1.0 m: a 10 cm step between columns 49 and 50.
  cv::Mat1f depth(40, 100, 1.0f);
  depth(cv::Rect(0, 0, 50, 40)).setTo(0.9f);
  const cv::Mat1f out = apply_sensor_noise(depth, SensorNoise::kinect, 5);
  for (int r = 1; r < 39; ++r)
    for (int c = 1; c < 99; ++c) {
      const bool at_step = c == 49 || c == 50;
      EXPECT_EQ(std::isnan(out(r, c)), at_step) << r << "," << c;
    }
  KinectNoise wide;
  wide.edge_band_px = 3;  // three pixels on each side
  const cv::Mat1f out3 = apply_sensor_noise(depth, SensorNoise::kinect, 5, wide);
  for (int c = 40; c < 60; ++c) EXPECT_EQ(std::isnan(out3(20, c)), c >= 47 && c <= 52) << c;
  // A small step (2 mm, cloth lying on the table) is not a discontinuity.
  cv::Mat1f cloth(40, 100, 1.0f);
  cloth(cv::Rect(0, 0, 50, 40)).setTo(0.998f);
  EXPECT_EQ(stats(apply_sensor_noise(cloth, SensorNoise::kinect, 5)).valid, 40 * 100);
}

TEST(SensorNoise, DropoutProbabilityThinsTheEdgeBand) {
  cv::Mat1f depth(400, 100, 1.0f);
  depth(cv::Rect(0, 0, 50, 400)).setTo(0.9f);
  KinectNoise model;
  model.edge_dropout_probability = 0.3;
  const cv::Mat1f out = apply_sensor_noise(depth, SensorNoise::kinect, 21, model);
  int dropped = 0;
  for (int r = 0; r < 400; ++r) dropped += std::isnan(out(r, 49)) + std::isnan(out(r, 50));
  EXPECT_NEAR(dropped / 800.0, 0.3, 0.05);  // binomial sd ≈ 0.016
  EXPECT_EQ(stats(out).valid, 400 * 100 - dropped);  // nothing away from the step
}

TEST(SensorNoise, NoReadingNextToTheSilhouette) {
  cv::Mat1f depth(30, 30, NAN);
  depth(cv::Rect(10, 10, 10, 10)).setTo(1.0f);
  const cv::Mat1f out = apply_sensor_noise(depth, SensorNoise::kinect, 9);
  EXPECT_EQ(stats(out).valid, 8 * 8);  // the outer ring of the square drops out
  EXPECT_TRUE(std::isnan(out(10, 15)));
  EXPECT_TRUE(std::isfinite(out(11, 15)));
}

TEST(SensorNoise, IsDeterministicForASeed) {
  const cv::Mat1f plane(60, 80, 1.0f);
  const cv::Mat1f a = apply_sensor_noise(plane, SensorNoise::kinect, 11);
  const cv::Mat1f b = apply_sensor_noise(plane, SensorNoise::kinect, 11);
  const cv::Mat1f c = apply_sensor_noise(plane, SensorNoise::kinect, 12);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0);
}

TEST(SensorNoise, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(parse_choice<SensorNoise>("none", "x"), SensorNoise::none);
  EXPECT_EQ(parse_choice<SensorNoise>("kinect", "x"), SensorNoise::kinect);
  try {
    parse_choice<SensorNoise>("kinnect", "scene.yaml: camera.noise");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.yaml: camera.noise"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("kinnect"), std::string::npos);
  }
}

}  // namespace
}  // namespace clothloop
