// Issue 15 item 2: pulls sized by the wrinkle (planner.pull_sizing: slack). A wrinkle holds the
// cloth its cross-section has beyond its flat base; the pull takes that out and lifts the grasp
// over the ridge. Checked against the tent formula, against the true excess arc length of
// rendered Gaussian ridges for both perception methods, and in the heuristic's actions.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "clothloop/planner/planner.h"
#include "perception/synthetic.h"

namespace clothloop {
namespace {

TEST(WrinkleSlack, IsTheTentsExtraClothForMeasuredHeightAndWidth) {
  Wrinkle w;
  w.height_mm = 30.0;
  w.width_mm = 40.0;
  const WrinkleSlack s = wrinkle_slack(w, HeightMap{});
  EXPECT_DOUBLE_EQ(s.height_m, 0.03);
  EXPECT_DOUBLE_EQ(s.width_m, 0.04);
  EXPECT_NEAR(s.slack_m, 2 * std::sqrt(0.02 * 0.02 + 0.03 * 0.03) - 0.04, 1e-15);
  w.height_mm = 0.0;  // no height: no slack
  EXPECT_DOUBLE_EQ(wrinkle_slack(w, HeightMap{}).slack_m, 0.0);
}

/// The cloth a Gaussian ridge of amplitude a and width σ (m) holds per unit length beyond its
/// flat base: ∫ (sqrt(1 + y'²) − 1) dx, numerically.
double gaussian_excess_length(double a, double sigma) {
  double excess = 0;
  const double dx = sigma / 2000;
  for (double x = -8 * sigma; x <= 8 * sigma; x += dx) {
    const double slope = -a * x / (sigma * sigma) * std::exp(-x * x / (2 * sigma * sigma));
    excess += (std::sqrt(1 + slope * slope) - 1) * dx;
  }
  return excess;
}

struct RidgeSlack {
  double truth = 0, geometry = 0, clustering = 0;
};

/// Both analyses of a 0.3 m × 0.3 m cloth with one Gaussian ridge along world x.
RidgeSlack slack_of_ridge(double amplitude_m, double sigma_m) {
  const Camera camera = test::test_camera();
  const cv::Mat1f depth = test::render_depth(
      camera, test::cloth(-0.15, 0.15, -0.15, 0.15, 0.002, test::ridge(amplitude_m, sigma_m, 0.0, 0.0, 0.0)));
  PerceptionOptions options = PerceptionOptions::known_table(Plane{}, 0.09);
  options.method = WrinkleMethod::clustering;  // and the geometry analysis for the local index
  const Perception p = perceive(depth, camera, options);
  RidgeSlack r{gaussian_excess_length(amplitude_m, sigma_m), 0, 0};
  EXPECT_TRUE(p.clustering && p.geometry);
  if (!p.clustering || !p.geometry || p.clustering->wrinkles.empty() || p.geometry->wrinkles.empty()) return r;
  r.geometry = wrinkle_slack(p.geometry->wrinkles.front(), p.height_map).slack_m;
  r.clustering = wrinkle_slack(p.clustering->wrinkles.front(), p.height_map).slack_m;
  return r;
}

TEST(WrinkleSlack, MeasuresTheClothARenderedRidgeHolds) {
  struct Ridge {
    double amplitude, sigma;  // m
  };
  for (const Ridge& ridge : {Ridge{0.01, 0.01}, Ridge{0.02, 0.01}, Ridge{0.03, 0.01}, Ridge{0.02, 0.02}}) {
    const RidgeSlack s = slack_of_ridge(ridge.amplitude, ridge.sigma);
    SCOPED_TRACE(::testing::Message() << "ridge " << ridge.amplitude << " m high, σ " << ridge.sigma << " m: true "
                                      << s.truth << " m, geometry " << s.geometry << " m, clustering "
                                      << s.clustering << " m");
    std::cout << "ridge " << ridge.amplitude << " m, σ " << ridge.sigma << " m: true slack " << s.truth
              << " m, geometry " << s.geometry << " m, clustering " << s.clustering << " m\n";
    // Within 35 % of the truth (measured 0.69–0.87: the tent of the measured height and width
    // holds a little less than the Gaussian), and the two methods within 20 % of each other
    // (measured 0.87–1.16), so both plan pulls of one size for one wrinkle.
    EXPECT_NEAR(s.geometry / s.truth, 1.0, 0.35);
    EXPECT_NEAR(s.clustering / s.truth, 1.0, 0.35);
    EXPECT_NEAR(s.clustering / s.geometry, 1.0, 0.2);
  }
}

TEST(PullSizing, SlackSetsTheDistanceAndLiftsOverTheRidge) {
  const Camera camera = test::test_camera();
  const cv::Mat1f depth = test::render_depth(
      camera, test::cloth(-0.15, 0.15, -0.15, 0.15, 0.002, test::ridge(0.03, 0.01, 0.0, 0.0, 0.0)));
  const Perception p = perceive(depth, camera, PerceptionOptions::known_table(Plane{}, 0.09));
  ASSERT_TRUE(p.geometry && !p.geometry->wrinkles.empty());
  PlannerParams params;
  params.pull_sizing = PullSizing::slack;
  const auto action = plan_heuristic(p.height_map, p.wrinkles, params, PlannerMethod::geometry);
  ASSERT_TRUE(action);
  const WrinkleSlack slack = wrinkle_slack(p.wrinkles[size_t(action->wrinkle_rank - 1)], p.height_map);
  EXPECT_NEAR(action->distance, std::clamp(slack.slack_m, params.pull_min, params.pull_max), 1e-12);
  ASSERT_TRUE(action->lift);
  EXPECT_NEAR(*action->lift, std::min(slack.height_m + kSlackLiftClearance, kMaxSlackLift), 1e-12);
  EXPECT_GT(*action->lift, slack.height_m);  // carried over the ridge
  // The force keeps the distance's place between the bounds.
  EXPECT_NEAR((action->force - params.force_min) / (params.force_max - params.force_min),
              (action->distance - params.pull_min) / (params.pull_max - params.pull_min), 1e-12);
  // The paper's rule leaves the lift to the gripper.
  params.pull_sizing = PullSizing::strength;
  const auto paper = plan_heuristic(p.height_map, p.wrinkles, params, PlannerMethod::geometry);
  ASSERT_TRUE(paper);
  EXPECT_FALSE(paper->lift);
}

}  // namespace
}  // namespace clothloop
