// Issue 12 item 4: the planner's pull strength means the same for both perception methods. The
// clustering and the geometry analysis of one synthetic ridge each score it in their own unit
// (Σ feature over pixels, mm; length px × height mm), yet their pulls must agree.
#include <gtest/gtest.h>

#include <cmath>

#include "clothloop/planner/planner.h"
#include "perception/synthetic.h"

namespace clothloop {
namespace {

struct Strengths {
  double clustering = 0, geometry = 0;
  double clustering_score = 0, geometry_score = 0;
};

/// Both analyses of a 0.3 m × 0.3 m cloth with one Gaussian ridge along world x; the planner's
/// strength for each method's top wrinkle, with a score_for_max no ridge here reaches.
Strengths strengths_of_ridge(double amplitude_m, double sigma_m, double length_m) {
  const Camera camera = test::test_camera();
  const cv::Mat1f depth = test::render_depth(
      camera, test::cloth(-length_m / 2, length_m / 2, -0.15, 0.15, 0.002,
                          test::ridge(amplitude_m, sigma_m, 0.0, 0.0, 0.0)));
  PerceptionOptions options = PerceptionOptions::known_table(Plane{}, 0.09);
  options.method = WrinkleMethod::clustering;  // and the geometry analysis for the local index
  const Perception p = perceive(depth, camera, options);
  EXPECT_TRUE(p.clustering && p.geometry);
  if (!p.clustering || !p.geometry || p.clustering->wrinkles.empty() || p.geometry->wrinkles.empty()) return {};
  PlannerParams params;
  params.score_for_max = 1e6;
  const Wrinkle& c = p.clustering->wrinkles.front();
  const Wrinkle& g = p.geometry->wrinkles.front();
  return {pull_strength(c, PlannerMethod::clustering, params), pull_strength(g, PlannerMethod::geometry, params),
          c.score, g.score};
}

TEST(PullStrength, ClusteringAndGeometryAgreeOnTheSameRidge) {
  // Within 15 % over heights 10–20 mm, widths σ 5–20 mm and lengths 0.15–0.3 m (measured:
  // clustering / geometry 0.93–1.10 over 5–30 mm, σ 5–20 mm, 0.15–0.3 m).
  struct Ridge {
    double amplitude, sigma, length;  // m
  };
  std::vector<Strengths> seen;
  for (const Ridge& r : {Ridge{0.01, 0.005, 0.3}, Ridge{0.01, 0.01, 0.3}, Ridge{0.02, 0.01, 0.3},
                         Ridge{0.01, 0.02, 0.3}, Ridge{0.02, 0.01, 0.15}}) {
    const Strengths s = strengths_of_ridge(r.amplitude, r.sigma, r.length);
    SCOPED_TRACE(::testing::Message() << "ridge " << r.amplitude << " m high, σ " << r.sigma << " m, " << r.length
                                      << " m long");
    ASSERT_GT(s.geometry, 0.0);
    EXPECT_NEAR(s.clustering / s.geometry, 1.0, 0.15);
    // The scores themselves keep their own units: clustering's is about five times geometry's.
    EXPECT_GT(s.clustering_score / s.geometry_score, 3.0);
    seen.push_back(s);
  }
  // Both grow with the ridge: twice as high, about twice as strong.
  EXPECT_NEAR(seen[2].geometry / seen[1].geometry, 2.0, 0.2);
  EXPECT_NEAR(seen[2].clustering / seen[1].clustering, 2.0, 0.2);
}

}  // namespace
}  // namespace clothloop
