// Geometry-based wrinkle analysis (paper §3.3) on synthetic height maps with known truth,
// plus a smoke run on the two real Kinect depth images.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <iostream>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "clothloop/core/depth_image.h"
#include "clothloop/core/errors.h"
#include "clothloop/perception/geometry.h"
#include "clothloop/perception/height_map.h"
#include "geometry_internal.h"  // perception/src: the stages that work in bands of rows

namespace clothloop {
namespace {

constexpr double kMmPerPx = 1.9;  // a 640×480 camera with fx = 525 at 1 m

/// Height map of an analytic height field h(x, y) in mm, x = u·s, y = v·s (s mm per pixel).
HeightMap analytic_map(int width, int height, const std::function<double(double, double)>& h,
                       double mm_per_px = kMmPerPx) {
  HeightMap map;
  map.height_mm = cv::Mat1f(height, width);
  map.mask = cv::Mat1b(height, width, uchar(255));
  map.mm_per_px = mm_per_px;
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) map.height_mm(v, u) = float(h(u * mm_per_px, v * mm_per_px));
  return map;
}

/// Cross-section of a smooth wrinkle: a raised cosine of `height_mm` over the base width
/// `base_mm` (zero slope at the crest and at the base), at distance `d_mm` from the crest.
double raised_cosine(double d_mm, double height_mm, double base_mm) {
  const double x = std::abs(d_mm) / (0.5 * base_mm);
  return x < 1 ? 0.5 * height_mm * (1 + std::cos(std::numbers::pi * x)) : 0.0;
}

/// A straight ridge along the segment a–b (mm) with raised-cosine cross-section and rounded
/// ends, on flat cloth 5 mm above the table.
std::function<double(double, double)> straight_ridge(Eigen::Vector2d a, Eigen::Vector2d b,
                                                     double height_mm, double base_mm) {
  return [=](double x, double y) {
    const Eigen::Vector2d p(x, y), ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return 5.0 + raised_cosine((p - (a + t * ab)).norm(), height_mm, base_mm);
  };
}

void add_noise(HeightMap& map, double sigma_mm, unsigned seed) {
  std::mt19937 random(seed);
  std::normal_distribution<double> noise(0.0, sigma_mm);
  for (auto& h : map.height_mm) h = float(h + noise(random));
}

double angle_between_lines_deg(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double c = std::abs(a.normalized().dot(b.normalized()));
  return std::acos(std::min(1.0, c)) * 180.0 / std::numbers::pi;
}

// --- 1. Shape index and types ----------------------------------------------------------------

TEST(GeometryShape, ShapeIndexOfPrincipalCurvatures) {
  EXPECT_DOUBLE_EQ(shape_index(1.0, 1.0), 1.0);     // cap
  EXPECT_DOUBLE_EQ(shape_index(-1.0, -1.0), -1.0);  // cup
  EXPECT_DOUBLE_EQ(shape_index(1.0, 0.0), 0.5);     // ridge
  EXPECT_DOUBLE_EQ(shape_index(0.0, -1.0), -0.5);   // rut
  EXPECT_NEAR(shape_index(1.0, -1.0), 0.0, 1e-15);  // symmetric saddle
  EXPECT_EQ(classify_shape(1e-4, 0.0, 0.01), ShapeType::flat);
  EXPECT_EQ(classify_shape(0.1, 0.0999, 0.01), ShapeType::cap);
  EXPECT_EQ(classify_shape(-0.1, -0.0999, 0.01), ShapeType::cup);
  EXPECT_TRUE(is_convex(ShapeType::ridge) && is_convex(ShapeType::cap) &&
              is_convex(ShapeType::dome) && is_convex(ShapeType::saddle_ridge));
  EXPECT_FALSE(is_convex(ShapeType::saddle) || is_convex(ShapeType::rut) ||
               is_convex(ShapeType::flat) || is_convex(ShapeType::cup));
}

// z = a x² + b y² (mm) about the image centre: at the apex the principal curvatures are −2a
// and −2b crest positive, so the type is known exactly. The B-spline fit reproduces quadrics,
// so this tests sign conventions through the whole pipeline.
TEST(GeometryShape, QuadricsGiveTheirKoenderinkType) {
  struct Case {
    double kappa_1, kappa_2;  // crest-positive principal curvatures (1/mm)
    ShapeType type;
  };
  const Case cases[] = {
      {0.04, 0.04, ShapeType::cap},         {0.04, 0.02, ShapeType::dome},
      {0.04, 0.0, ShapeType::ridge},        {0.04, -0.012, ShapeType::saddle_ridge},
      {0.04, -0.04, ShapeType::saddle},     {0.012, -0.04, ShapeType::saddle_rut},
      {0.0, -0.04, ShapeType::rut},         {-0.02, -0.04, ShapeType::trough},
      {-0.04, -0.04, ShapeType::cup},
  };
  const int w = 100, h = 80;
  const double cx = (w / 2) * kMmPerPx, cy = (h / 2) * kMmPerPx;
  for (const Case& c : cases) {
    const HeightMap map = analytic_map(w, h, [&](double x, double y) {
      return 50.0 - 0.5 * c.kappa_1 * (x - cx) * (x - cx) - 0.5 * c.kappa_2 * (y - cy) * (y - cy);
    });
    const GeometryResult r = analyse_geometry(map);
    const double ka = r.kappa_a(h / 2, w / 2), kb = r.kappa_b(h / 2, w / 2);
    EXPECT_NEAR(ka, std::max(c.kappa_1, c.kappa_2), 2e-4) << to_string(c.type);
    EXPECT_NEAR(kb, std::min(c.kappa_1, c.kappa_2), 2e-4) << to_string(c.type);
    EXPECT_EQ(ShapeType(r.shape_type(h / 2, w / 2)), c.type)
        << "expected " << to_string(c.type) << ", S = " << r.shape_index(h / 2, w / 2);
    EXPECT_EQ(r.convex_mask(h / 2, w / 2) != 0, is_convex(c.type)) << to_string(c.type);
    if (c.kappa_1 != c.kappa_2) {
      // κa's direction is the axis with the larger crest curvature: u for κ1 > κ2.
      const cv::Vec2f d = r.direction_a(h / 2, w / 2);
      const double along_u = std::abs(d[0]);
      EXPECT_NEAR(along_u, c.kappa_1 > c.kappa_2 ? 1.0 : 0.0, 1e-3) << to_string(c.type);
    }
  }
}

// --- 2. B-spline surface ----------------------------------------------------------------------

TEST(GeometryBSpline, ReproducesAGlobalCubicExactly) {
  const int w = 130, h = 95;
  const auto cubic = [](double x, double y) {
    x /= 100.0, y /= 100.0;  // metres-ish scale keeps the terms comparable
    return 20.0 + 3 * x - 2 * y + 4 * x * x - 3 * x * y + 2 * y * y + 1.5 * x * x * x -
           2 * x * x * y + 0.7 * x * y * y - 1.2 * y * y * y;
  };
  const HeightMap map = analytic_map(w, h, cubic);
  const cv::Mat1f fit = fit_bspline_surface(map);
  double worst = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      worst = std::max(worst, std::abs(double(fit(v, u)) - cubic(u * kMmPerPx, v * kMmPerPx)));
  EXPECT_LT(worst, 1e-3);  // float storage of ~20–60 mm values: ~1e-5 mm; bound leaves room
}

// One tiling of a surface the patches cannot represent exactly (wavelength 30 px): the error
// of the step between neighbouring pixels is no larger across a patch boundary (u = 24.5,
// 49.5, ...) than mid-patch, so the joined patches show no step.
TEST(GeometryBSpline, PatchesJoinWithoutSteps) {
  const auto wave = [](double x, double y) {
    return 10.0 + 3.0 * std::sin(x / (30 * kMmPerPx) * 2 * std::numbers::pi + 0.4) +
           0.01 * y;
  };
  const HeightMap map = analytic_map(250, 100, wave);
  GeometryParams one;
  one.tilings = 1;
  const cv::Mat1f fit = fit_bspline_surface(map, one);
  const auto step_error = [&](int u) {
    double sum = 0;
    for (int v = 25; v < 75; ++v)
      sum += std::abs((fit(v, u + 1) - fit(v, u)) -
                      (wave((u + 1) * kMmPerPx, v * kMmPerPx) - wave(u * kMmPerPx, v * kMmPerPx)));
    return sum / 50;
  };
  double across = 0, inside = 0;
  for (int k = 1; k < 9; ++k) {
    across = std::max(across, step_error(25 * k - 1));
    for (int u = 25 * k + 3; u < 25 * k + 22; ++u) inside = std::max(inside, step_error(u));
  }
  EXPECT_LT(across, 1.5 * inside + 1e-3) << "across " << across << " inside " << inside;
}

TEST(GeometryBSpline, FitsOnlyOnTheMaskAndIgnoresMissingReadings) {
  // A cubic cloth on a table far below: the table and NaN holes must not pull the fit.
  const int w = 120, h = 90;
  const auto cubic = [](double x, double y) { return 30.0 + 0.05 * x - 0.03 * y + 1e-4 * x * y; };
  HeightMap map = analytic_map(w, h, cubic);
  map.mask.setTo(0);
  cv::circle(map.mask, {60, 45}, 35, cv::Scalar(255), cv::FILLED);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      if (!map.mask(v, u)) map.height_mm(v, u) = 0.0f;  // the table
  for (int k = 0; k < 40; ++k) map.height_mm(30 + k % 7, 50 + k / 7) = NAN;  // a hole of no reading
  const cv::Mat1f fit = fit_bspline_surface(map);
  double worst = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (!map.mask(v, u)) {
        EXPECT_TRUE(std::isnan(fit(v, u)));
        continue;
      }
      ASSERT_TRUE(std::isfinite(fit(v, u))) << u << "," << v;
      worst = std::max(worst, std::abs(double(fit(v, u)) - cubic(u * kMmPerPx, v * kMmPerPx)));
    }
  EXPECT_LT(worst, 0.01);
}

TEST(GeometryBSpline, RemovesWhiteNoise) {
  const int w = 200, h = 150;
  const auto smooth = [](double x, double y) {
    return 20.0 + 6.0 * std::sin(x / 40.0) * std::cos(y / 55.0);
  };
  HeightMap map = analytic_map(w, h, smooth);
  const double sigma = 1.5;
  add_noise(map, sigma, 7);
  const cv::Mat1f fit = fit_bspline_surface(map);
  double sum_sq = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const double e = fit(v, u) - smooth(u * kMmPerPx, v * kMmPerPx);
      sum_sq += e * e;
    }
  const double rms = std::sqrt(sum_sq / (w * h));
  EXPECT_LT(rms, sigma / 3.0) << "rms " << rms;
}

// --- 3–7. Wrinkles ----------------------------------------------------------------------------

// At 1 mm/px (a camera at about 0.5 m) the 20 mm ridge spans 20 px and is resolved by the
// 25-px patches; at 1.9 mm/px (the default camera at 1 m) it spans 10 px, the fit widens it
// and only height, length, centre and direction keep their accuracy (docs/perception.md).
// The fit's sums and the derivative filters work on bands of rows; a band that saw a row of
// context too few or too many, or a patch counted in two bands, would change the values next
// to the band edges. An off-centre cloth with holes and ridges across and along the bands.
TEST(GeometryBands, EveryStageGivesTheSameBitsForAnyBandHeight) {
  using namespace geometry_detail;
  const auto ridges = [](double x, double y) {
    return straight_ridge({30, 40}, {250, 160}, 9.0, 20.0)(x, y) + straight_ridge({60, 200}, {240, 30}, 6.0, 14.0)(x, y);
  };
  HeightMap map = analytic_map(170, 130, ridges);
  map.mask.setTo(0);
  cv::ellipse(map.mask, {90, 60}, {70, 52}, 20, 0, 360, cv::Scalar(255), cv::FILLED);
  for (int k = 0; k < 60; ++k) map.height_mm(70 + k % 9, 40 + k / 9) = NAN;  // no reading
  add_noise(map, 0.2, 7);
  const GeometryParams params;
  const cv::Mat1b valid = valid_pixels(map);
  const auto same_bits = [](const cv::Mat& a, const cv::Mat& b) {
    return a.size() == b.size() && a.type() == b.type() && a.isContinuous() && b.isContinuous() &&
           std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
  };
  const int whole = 100000;
  const cv::Mat1f surface = fit_surface_everywhere(map.height_mm, valid, params, whole);
  Curvatures reference;
  principal_curvatures(surface, map.mask, 1.6, 5, kMmPerPx, reference, whole);
  const cv::Mat1b reference_ridges = detect_ridges(surface, map.mask, kMmPerPx, params, whole);
  ASSERT_GT(cv::countNonZero(reference_ridges), 100);  // both ridges are found
  for (const int band_rows : {1, 2, 24, 25, 26, kImageBandRows}) {
    EXPECT_TRUE(same_bits(fit_surface_everywhere(map.height_mm, valid, params, band_rows), surface))
        << "fit, bands of " << band_rows;
    Curvatures c;
    principal_curvatures(surface, map.mask, 1.6, 5, kMmPerPx, c, band_rows);
    EXPECT_TRUE(same_bits(c.kappa_a, reference.kappa_a)) << "κa, bands of " << band_rows;
    EXPECT_TRUE(same_bits(c.kappa_b, reference.kappa_b)) << "κb, bands of " << band_rows;
    EXPECT_TRUE(same_bits(c.direction_a, reference.direction_a)) << "direction, bands of " << band_rows;
    EXPECT_TRUE(same_bits(detect_ridges(surface, map.mask, kMmPerPx, params, band_rows), reference_ridges))
        << "ridges, bands of " << band_rows;
  }
  Curvatures c;
  EXPECT_THROW(fit_surface_everywhere(map.height_mm, valid, params, 0), std::invalid_argument);
  EXPECT_THROW(principal_curvatures(surface, map.mask, 1.6, 5, kMmPerPx, c, 0), std::invalid_argument);
}

TEST(GeometryWrinkles, StraightRidgeIsOneMeasuredWrinkle) {
  for (const double mm_per_px : {1.0, kMmPerPx}) {
    SCOPED_TRACE(mm_per_px);
    const double angle = 20.0 * std::numbers::pi / 180.0, length_mm = 180.0;
    const Eigen::Vector2d dir(std::cos(angle), std::sin(angle)), centre_mm(250, 190);
    const Eigen::Vector2d centre_px = centre_mm / mm_per_px;
    const HeightMap map = analytic_map(
        int(500 / mm_per_px), int(380 / mm_per_px),
        straight_ridge(centre_mm - 0.5 * length_mm * dir, centre_mm + 0.5 * length_mm * dir, 10.0,
                       20.0),
        mm_per_px);
    const GeometryResult r = analyse_geometry(map);
    ASSERT_EQ(r.wrinkles.size(), 1u);
    const Wrinkle& wr = r.wrinkles[0];
    ASSERT_TRUE(wr.height_mm && wr.width_mm);
    EXPECT_NEAR(*wr.height_mm, 10.0, 1.5);
    if (mm_per_px < 1.5) {
      EXPECT_NEAR(*wr.width_mm, 20.0, 5.0);
    }
    // The crest runs on over the rounded ends: the wrinkle's extent is 180 + 2 × 10 mm.
    EXPECT_NEAR(wr.length_mm, length_mm + 20.0, 0.15 * (length_mm + 20.0));
    EXPECT_LT((wr.centre_px - centre_px).norm(), 5.0);
    EXPECT_LT(angle_between_lines_deg(wr.direction_px, dir), 10.0);
    EXPECT_NEAR(wr.score, wr.length_px * *wr.height_mm, 1e-9);
    EXPECT_NEAR(r.local_wrinkledness, wr.score, 1e-9);
    EXPECT_GT(wr.triplets.size(), 0.7 * wr.ridge_px.size());
  }
}

// The paper's own triplets stop at the convex/concave contour, the inflection lines of the
// raised cosine (a quarter of the base from the crest): half the height, half the width.
TEST(GeometryWrinkles, PaperTripletsStopAtTheContour) {
  const double mm_per_px = 1.0;
  GeometryParams params;
  params.triplet_to_foot = false;
  const HeightMap map = analytic_map(400, 300, straight_ridge({100, 150}, {300, 150}, 10.0, 20.0),
                                     mm_per_px);
  const GeometryResult r = analyse_geometry(map, params);
  ASSERT_EQ(r.wrinkles.size(), 1u);
  // Inflection lines: 5 mm and 10 mm for the exact surface; the fit's smoothing moves them
  // inwards a little. Far from the feet (10 mm high, 20 mm wide).
  EXPECT_NEAR(*r.wrinkles[0].height_mm, 4.5, 1.5);
  EXPECT_NEAR(*r.wrinkles[0].width_mm, 9.0, 3.0);
  // Each contour point lies on the contour mask (within a pixel).
  for (const Triplet& t : r.wrinkles[0].triplets)
    for (const Eigen::Vector2d& c : {t.contour_a_px, t.contour_b_px}) {
      bool near = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
          near = near || r.contour_mask(int(std::lround(c.y())) + dv, int(std::lround(c.x())) + du);
      EXPECT_TRUE(near) << c.transpose();
    }
}

TEST(GeometryWrinkles, CurvedRidgeFollowsTheArc) {
  // A ridge along a 100° arc of radius 70 px.
  const int w = 240, h = 200;
  const Eigen::Vector2d c_px(120, 150);
  const double radius_px = 70, half_span = 50.0 * std::numbers::pi / 180.0;
  const auto arc = [&](double x, double y) {
    const Eigen::Vector2d p = Eigen::Vector2d(x, y) / kMmPerPx - c_px;
    double phi = std::atan2(p.y(), p.x()) + std::numbers::pi / 2;  // 0 = straight up
    phi = std::clamp(phi, -half_span, half_span);
    const Eigen::Vector2d q = c_px + radius_px * Eigen::Vector2d(std::sin(phi), -std::cos(phi));
    return 5.0 + raised_cosine((Eigen::Vector2d(x, y) / kMmPerPx - q).norm() * kMmPerPx, 10.0,
                               20.0);
  };
  const GeometryResult r = analyse_geometry(analytic_map(w, h, arc));
  ASSERT_EQ(r.wrinkles.size(), 1u);
  const Wrinkle& wr = r.wrinkles[0];
  // Mean distance of the fitted curve from the arc, sampled along the wrinkle's extent.
  const Eigen::Vector2d normal(-wr.direction_px.y(), wr.direction_px.x());
  const Eigen::Vector2d origin = wr.centre_px - wr.polynomial[0] * normal;
  const double s0 = (wr.endpoints_px[0] - origin).dot(wr.direction_px);
  const double s1 = (wr.endpoints_px[1] - origin).dot(wr.direction_px);
  EXPECT_GT(s1 - s0, 0.8 * 2 * radius_px * std::sin(half_span));  // covers most of the chord
  double sum = 0;
  const int samples = 50;
  for (int i = 0; i <= samples; ++i) {
    const double s = s0 + (s1 - s0) * i / samples;
    double value = 0, power = 1;
    for (double a : wr.polynomial) value += a * power, power *= s;
    const Eigen::Vector2d p = origin + s * wr.direction_px + value * normal;
    sum += std::abs((p - c_px).norm() - radius_px);
  }
  EXPECT_LT(sum / (samples + 1), 2.0);
}

TEST(GeometryWrinkles, TwoParallelRidgesAreTwoWrinkles) {
  const int w = 200, h = 160;
  const double sep_mm = 15 * kMmPerPx;
  const auto first = straight_ridge({100, 150 - sep_mm / 2}, {280, 150 - sep_mm / 2}, 8.0, 20.0);
  const auto second = straight_ridge({100, 150 + sep_mm / 2}, {280, 150 + sep_mm / 2}, 8.0, 20.0);
  const HeightMap map = analytic_map(w, h, [&](double x, double y) {
    return std::max(first(x, y), second(x, y));
  });
  const GeometryResult r = analyse_geometry(map);
  ASSERT_EQ(r.wrinkles.size(), 2u);
  const double v0 = r.wrinkles[0].centre_px.y(), v1 = r.wrinkles[1].centre_px.y();
  EXPECT_NEAR(std::abs(v0 - v1), 15.0, 2.0);
  for (const Wrinkle& wr : r.wrinkles)
    EXPECT_LT(angle_between_lines_deg(wr.direction_px, {1, 0}), 5.0);
}

TEST(GeometryWrinkles, NoisyRidgeIsStillMeasured) {
  const int w = 260, h = 200;
  const HeightMap clean = analytic_map(w, h, straight_ridge({120, 190}, {380, 190}, 10.0, 20.0));
  HeightMap map = clean;
  add_noise(map, 1.5, 11);
  const GeometryResult r = analyse_geometry(map);
  ASSERT_GE(r.wrinkles.size(), 1u);
  const Wrinkle& top = r.wrinkles[0];
  EXPECT_NEAR(*top.height_mm, 10.0, 2.5);
  EXPECT_LT((top.centre_px - Eigen::Vector2d(250 / kMmPerPx, 100)).norm(), 10.0);
  EXPECT_LT(angle_between_lines_deg(top.direction_px, {1, 0}), 10.0);
}

TEST(GeometryWrinkles, NoiseOnFlatClothIsNoWrinkle) {
  HeightMap map = analytic_map(260, 200, [](double, double) { return 5.0; });
  add_noise(map, 1.5, 3);
  const GeometryResult r = analyse_geometry(map);
  for (const Wrinkle& w : r.wrinkles) ADD_FAILURE() << "height " << *w.height_mm;
  EXPECT_EQ(r.local_wrinkledness, 0.0);
}

TEST(GeometryWrinkles, LongerHigherRidgeRanksFirst) {
  const int w = 260, h = 200;
  const auto big = straight_ridge({80, 110}, {400, 110}, 12.0, 20.0);
  const auto small = straight_ridge({150, 270}, {300, 270}, 6.0, 20.0);
  const GeometryResult r = analyse_geometry(
      analytic_map(w, h, [&](double x, double y) { return std::max(big(x, y), small(x, y)); }));
  ASSERT_EQ(r.wrinkles.size(), 2u);
  EXPECT_NEAR(r.wrinkles[0].centre_px.y(), 110 / kMmPerPx, 3.0);
  EXPECT_NEAR(r.wrinkles[1].centre_px.y(), 270 / kMmPerPx, 3.0);
  EXPECT_GT(r.wrinkles[0].score, r.wrinkles[1].score);
  EXPECT_GT(*r.wrinkles[0].height_mm, *r.wrinkles[1].height_mm);
  EXPECT_GT(r.wrinkles[0].length_px, r.wrinkles[1].length_px);
  EXPECT_NEAR(r.local_wrinkledness, r.wrinkles[0].score + r.wrinkles[1].score, 1e-9);
}

TEST(GeometryWrinkles, IsDeterministicAndDrawable) {
  HeightMap map = analytic_map(200, 150, straight_ridge({80, 140}, {300, 140}, 10.0, 20.0));
  add_noise(map, 0.5, 5);
  const GeometryResult a = analyse_geometry(map), b = analyse_geometry(map);
  ASSERT_EQ(a.wrinkles.size(), b.wrinkles.size());
  for (std::size_t i = 0; i < a.wrinkles.size(); ++i)
    EXPECT_EQ(a.wrinkles[i].score, b.wrinkles[i].score);
  const cv::Mat3b image = draw_geometry(a);
  EXPECT_EQ(image.size(), map.height_mm.size());
  // Ridges are drawn red.
  int red = 0;
  for (const auto& p : image) red += p == cv::Vec3b(0, 0, 255);
  EXPECT_GT(red, 0);
}

TEST(GeometryInput, RejectsBadMapsAndParameters) {
  HeightMap map = analytic_map(50, 40, [](double, double) { return 1.0; });
  GeometryParams params;
  params.ridge_threshold_per_mm = {0.1};  // three levels need three thresholds
  EXPECT_THROW(analyse_geometry(map, params), InputError);
  map.mm_per_px = 0;
  EXPECT_THROW(analyse_geometry(map), InputError);
  EXPECT_THROW(analyse_geometry(HeightMap{}), InputError);
}

TEST(GeometryInput, EmptyClothIsNoWrinkle) {
  HeightMap map = analytic_map(80, 60, [](double, double) { return 0.0; });
  map.mask.setTo(0);
  const GeometryResult r = analyse_geometry(map);
  EXPECT_TRUE(r.wrinkles.empty());
  EXPECT_EQ(cv::countNonZero(r.convex_mask), 0);
  EXPECT_EQ(r.local_wrinkledness, 0.0);
}

// --- 8. Real Kinect images --------------------------------------------------------------------

TEST(GeometryReal, RealDepthImagesRun) {
  for (const char* name : {"cloD00023.png", "cloD02321.png"}) {
    const cv::Mat1f depth = read_depth_image(std::string(TEST_DATA_DIR) + "/real/" + name);
    const HeightMap map = make_height_map(depth, Camera::kinect_v1());
    ASSERT_GT(cv::countNonZero(map.mask), 10000) << name;
    const GeometryResult r = analyse_geometry(map, kinect_geometry_params());
    EXPECT_EQ(r.ridge_mask.size(), depth.size());
    // The default (synthetic-data) parameters run too and find at least as many wrinkles.
    const GeometryResult fine = analyse_geometry(map);
    EXPECT_GE(fine.wrinkles.size(), r.wrinkles.size()) << name;
    double sum = 0;
    for (const Wrinkle& w : r.wrinkles) {
      EXPECT_GE(*w.height_mm, 1.5) << name;
      EXPECT_GE(w.length_px, 10) << name;
      sum += w.score;
    }
    EXPECT_NEAR(r.local_wrinkledness, sum, 1e-6 * (1 + sum));
    for (std::size_t i = 1; i < r.wrinkles.size(); ++i)
      EXPECT_GE(r.wrinkles[i - 1].score, r.wrinkles[i].score);
    std::cout << name << ": " << r.wrinkles.size() << " wrinkles, local wrinkledness "
              << r.local_wrinkledness << "\n";
  }
}

}  // namespace
}  // namespace clothloop
