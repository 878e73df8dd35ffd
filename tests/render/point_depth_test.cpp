// The paper's point-cloud depth path (render_points): hidden-point removal (Katz 2007), Keys
// cubic convolution (Keys 1981) and the range map, against analytic depth and against the
// OSMesa renderer on the same state.
#include "clothloop/render/point_depth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "../../render/src/cubic_convolution.h"  // private helper of render/, tested directly
#include "clothloop/render/renderer.h"
#include "render/test_meshes.h"

namespace clothloop {
namespace {

using test::grid_mesh;

constexpr double cloth_side = 0.5;
constexpr int nodes = 40;
constexpr double spacing = cloth_side / (nodes - 1);  // 12.8 mm between particles
constexpr float nan_f = std::numeric_limits<float>::quiet_NaN();

// Optical-axis depth of the plane n·p = c along the ray of pixel (u, v).
double plane_depth(const Camera& camera, int u, int v, const Eigen::Vector3d& n, double c) {
  const test::Ray ray = test::pixel_ray(camera, u, v);
  return (c - n.dot(ray.origin)) / n.dot(ray.direction);
}

void report(const std::string& what, const DepthDifference& d) {
  std::printf("[ point_depth ] %-38s mean %.4f mm  p95 %.4f mm  max %.4f mm  (%d px)\n", what.c_str(),
              1e3 * d.mean_abs_m, 1e3 * d.p95_abs_m, 1e3 * d.max_abs_m, d.pixels);
}

// Pixels selected by `inside(world point on the reference surface)` and cloth in `mask`.
template <typename Inside>
cv::Mat1b interior_mask(const cv::Mat1f& reference, const Camera& camera, Inside inside) {
  cv::Mat1b mask(reference.size(), uchar(0));
  for (int v = 0; v < reference.rows; ++v)
    for (int u = 0; u < reference.cols; ++u)
      if (std::isfinite(reference(v, u)) && inside(camera.point_in_world(u, v, reference(v, u)))) mask(v, u) = 255;
  return mask;
}

// ---------------------------------------------------------------------------------------------
// Keys 1981 cubic convolution

TEST(KeysKernel, HasTheInterpolatingValuesAndKnownHalfSampleWeights) {
  using detail::keys_kernel;
  EXPECT_DOUBLE_EQ(keys_kernel(0.0, -0.5), 1.0);
  for (double x : {-2.0, -1.0, 1.0, 2.0, 2.5, -3.0}) EXPECT_DOUBLE_EQ(keys_kernel(x, -0.5), 0.0) << x;
  EXPECT_DOUBLE_EQ(keys_kernel(0.5, -0.5), 9.0 / 16);   // Keys' half-sample weights
  EXPECT_DOUBLE_EQ(keys_kernel(1.5, -0.5), -1.0 / 16);
  EXPECT_DOUBLE_EQ(keys_kernel(-0.5, -0.5), keys_kernel(0.5, -0.5));  // symmetric
  // Continuous first derivative at the knots (W'(0) = 0, W'(1) matches from both sides).
  const double e = 1e-7;
  EXPECT_NEAR(detail::keys_kernel_derivative(1.0 - e, -0.5), detail::keys_kernel_derivative(1.0 + e, -0.5), 1e-5);
  EXPECT_NEAR(detail::keys_kernel_derivative(0.3, -0.5),
              (keys_kernel(0.3 + e, -0.5) - keys_kernel(0.3 - e, -0.5)) / (2 * e), 1e-6);
}

TEST(KeysKernel, WeightsSumToOneAndReproduceLinesAndParabolas) {
  for (double s = 0.0; s <= 1.0; s += 0.03125) {
    const detail::KeysWeights w = detail::keys_weights(s, -0.5);
    double sum = 0, first = 0, second = 0, slope_sum = 0, slope_first = 0;
    for (int k = 0; k < 4; ++k) {
      const double x = k - 1;  // sample positions −1, 0, 1, 2
      sum += w.value[size_t(k)];
      first += w.value[size_t(k)] * x;
      second += w.value[size_t(k)] * x * x;
      slope_sum += w.slope[size_t(k)];
      slope_first += w.slope[size_t(k)] * x;
    }
    EXPECT_NEAR(sum, 1.0, 1e-14) << s;         // constants
    EXPECT_NEAR(first, s, 1e-14) << s;         // f = x
    EXPECT_NEAR(second, s * s, 1e-14) << s;    // f = x²: third-order accuracy (a = −1/2 only)
    EXPECT_NEAR(slope_sum, 0.0, 1e-13) << s;   // derivative of a constant
    EXPECT_NEAR(slope_first, 1.0, 1e-13) << s; // derivative of x
  }
  // The test can tell: another a keeps constants and lines but loses the parabola.
  const detail::KeysWeights other = detail::keys_weights(0.5, -0.75);
  double second = 0;
  for (int k = 0; k < 4; ++k) second += other.value[size_t(k)] * (k - 1) * (k - 1);
  EXPECT_GT(std::abs(second - 0.25), 0.05);
}

TEST(KeysGrid, ReproducesLinearAndQuadraticFieldsExactlyIncludingTheBorderCells) {
  const int rows = 7, cols = 9;
  const auto linear = [](double r, double c) { return 0.3 + 2.0 * r - 1.5 * c; };
  const auto quadratic = [](double r, double c) { return 1.0 + 0.5 * r - c + 0.25 * r * r - 0.4 * r * c + 0.3 * c * c; };
  std::vector<Eigen::Vector3d> samples;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) samples.emplace_back(linear(r, c), quadratic(r, c), 0.0);
  detail::KeysGrid grid;
  grid.assign(rows, cols, samples);
  double worst = 0;
  for (double r = 0; r <= rows - 1; r += 0.37)
    for (double c = 0; c <= cols - 1; c += 0.29) {
      const detail::KeysGrid::Sample s = grid.evaluate(r, c);
      worst = std::max({worst, std::abs(s.value.x() - linear(r, c)), std::abs(s.value.y() - quadratic(r, c))});
      EXPECT_NEAR(s.d_row.x(), 2.0, 1e-12);
      EXPECT_NEAR(s.d_col.x(), -1.5, 1e-12);
      EXPECT_NEAR(s.d_row.y(), 0.5 + 0.5 * r - 0.4 * c, 1e-12);
      EXPECT_NEAR(s.d_col.y(), -1.0 - 0.4 * r + 0.6 * c, 1e-12);
    }
  EXPECT_LT(worst, 1e-12);
  // Interpolating: the samples themselves come back.
  EXPECT_NEAR(grid.evaluate(3, 4).value.y(), quadratic(3, 4), 1e-14);
  // Not exact for a cubic (it is a third-order, not a fourth-order method).
  std::vector<Eigen::Vector3d> cubic;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) cubic.emplace_back(double(c) * c * c, 0.0, 0.0);
  grid.assign(rows, cols, cubic);
  EXPECT_GT(std::abs(grid.evaluate(3, 4.25).value.x() - 4.25 * 4.25 * 4.25), 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Hidden-point removal (Katz 2007)

TEST(VisiblePoints, EveryParticleOfAFlatClothIsVisible) {
  const ClothMesh cloth = grid_mesh(nodes, nodes, -0.25, 0.25, -0.25, 0.25, [](double, double) { return 0.002; });
  const std::vector<char> visible = visible_points(cloth.positions, Camera::looking_down(1.0).centre(), 1.0);
  ASSERT_EQ(visible.size(), cloth.positions.size());
  for (size_t i = 0; i < visible.size(); ++i) ASSERT_EQ(visible[i], 1) << i;
}

TEST(VisiblePoints, APointBehindASheetIsHiddenAndInFrontIsVisible) {
  ClothMesh sheet = grid_mesh(11, 11, -0.1, 0.1, -0.1, 0.1, [](double, double) { return 0.1; });
  std::vector<Eigen::Vector3d> points = sheet.positions;
  points.emplace_back(0.01, 0.005, 0.09);   // 1 cm under the sheet: hidden
  points.emplace_back(0.01, 0.005, 0.11);   // 1 cm above: visible
  points.emplace_back(0.3, 0.0, 0.0);       // beside the sheet: visible
  const std::vector<char> visible = visible_points(points, {0.0, 0.0, 1.0}, 1.0);
  const size_t n = sheet.positions.size();
  EXPECT_EQ(visible[n], 0);
  EXPECT_EQ(visible[n + 1], 1);
  EXPECT_EQ(visible[n + 2], 1);
  // Fewer than four points cannot hide anything.
  EXPECT_EQ(visible_points({{0, 0, 0}, {0, 0, 0.1}}, {0, 0, 1}, 1.0), std::vector<char>(2, 1));
  // Nor can points in one plane with the viewpoint (no 3-D hull: all visible, no crash).
  const std::vector<Eigen::Vector3d> flat = {{0.1, 0, 0}, {0.2, 0.1, 0}, {-0.3, 0.2, 0}, {0.1, -0.4, 0}, {0.5, 0.5, 0}};
  EXPECT_EQ(visible_points(flat, {0, 0, 0.0}, 1.0), std::vector<char>(5, 1));
}

// ---------------------------------------------------------------------------------------------
// The range map against analytic depth

TEST(RenderPoints, FlatClothMatchesAnalyticDepthWithinOneMillimetre) {
  const double thickness = 0.002;
  const ClothMesh cloth = grid_mesh(nodes, nodes, -0.25, 0.25, -0.25, 0.25, [&](double, double) { return thickness; });
  const Camera camera = Camera::looking_down(1.0);
  const TableParams table;  // 1.2 m square: the table fills the view around the cloth
  const RenderResult view = render_points(cloth, table, camera);
  ASSERT_EQ(view.depth.size(), cv::Size(640, 480));

  cv::Mat1f analytic(480, 640, nan_f);
  cv::Mat1b interior(480, 640, uchar(0));
  const double margin = 2 * spacing;
  int table_pixels = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const double z = plane_depth(camera, u, v, Eigen::Vector3d::UnitZ(), thickness);
      const Eigen::Vector3d p = camera.point_in_world(u, v, z);
      const double extent = std::max(std::abs(p.x()), std::abs(p.y()));
      if (extent < 0.25 - margin) {
        ASSERT_EQ(view.cloth_mask(v, u), 255) << u << "," << v;
        ASSERT_NEAR(view.depth(v, u), z, 0.001) << u << "," << v;
        analytic(v, u) = float(z);
        interior(v, u) = 255;
      } else if (extent > 0.25 + 0.005 && std::abs(p.x()) < 0.59 && std::abs(p.y()) < 0.59) {
        // The table around the cloth: exact plane z = 0.
        ASSERT_EQ(view.cloth_mask(v, u), 0) << u << "," << v;
        ASSERT_NEAR(view.depth(v, u), plane_depth(camera, u, v, Eigen::Vector3d::UnitZ(), 0.0), 1e-5);
        ++table_pixels;
      }
    }
  EXPECT_GT(table_pixels, 200000);
  const DepthDifference vs_analytic = depth_difference(view.depth, analytic, interior);
  EXPECT_GT(vs_analytic.pixels, 50000);
  EXPECT_LT(vs_analytic.max_abs_m, 1e-4);  // a plane is reproduced exactly by Keys' kernel
  report("flat vs analytic (interior)", vs_analytic);

  // Against OSMesa on the same state: same depth, the same cloth mask up to its border pixels.
  Renderer renderer(640, 480);
  const RenderResult mesh = renderer.render(cloth, table, camera);
  const DepthDifference vs_mesh = depth_difference(view.depth, mesh.depth, interior);
  report("flat vs OSMesa (interior)", vs_mesh);
  EXPECT_LT(vs_mesh.p95_abs_m, 1e-4);
  const int mismatched = cv::countNonZero(view.cloth_mask != mesh.cloth_mask);
  const double side_px = 0.5 * camera.fx / (1.0 - thickness);
  EXPECT_LT(mismatched, 4 * side_px) << "mask differs beyond one border pixel";
  const DepthDifference whole = depth_difference(view.depth, mesh.depth, cv::Mat1b());
  report("flat vs OSMesa (whole image)", whole);
}

TEST(RenderPoints, ClothOnATiltedTableMatchesAnalyticDepth) {
  // The cloth lies on a table tilted 15° about x; the camera looks straight down from 1 m.
  TableParams table;
  table.tilt_deg = 15.0;
  const double thickness = 0.002;
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(15.0 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  ClothMesh cloth = grid_mesh(nodes, nodes, -0.25, 0.25, -0.25, 0.25, [&](double, double) { return thickness; });
  for (auto& p : cloth.positions) p = tilt * p;
  const Eigen::Vector3d normal = tilt * Eigen::Vector3d::UnitZ();
  const Camera camera = Camera::looking_down(1.0);
  const RenderResult view = render_points(cloth, table, camera);

  cv::Mat1f analytic(480, 640, nan_f);
  cv::Mat1b interior(480, 640, uchar(0));
  int table_pixels = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const double z = plane_depth(camera, u, v, normal, thickness);
      const Eigen::Vector3d local = tilt.transpose() * camera.point_in_world(u, v, z);
      const double extent = std::max(std::abs(local.x()), std::abs(local.y()));
      if (extent < 0.25 - 2 * spacing) {
        ASSERT_EQ(view.cloth_mask(v, u), 255) << u << "," << v;
        ASSERT_NEAR(view.depth(v, u), z, 0.001) << u << "," << v;
        analytic(v, u) = float(z);
        interior(v, u) = 255;
      } else if (extent > 0.26 && std::abs(local.x()) < 0.59 && std::abs(local.y()) < 0.59) {
        // The tilted table top around the cloth, from its own analytic plane.
        ASSERT_EQ(view.cloth_mask(v, u), 0) << u << "," << v;
        ASSERT_NEAR(view.depth(v, u), plane_depth(camera, u, v, normal, 0.0), 1e-5) << u << "," << v;
        ++table_pixels;
      }
    }
  EXPECT_GT(table_pixels, 100000);
  const DepthDifference vs_analytic = depth_difference(view.depth, analytic, interior);
  EXPECT_GT(vs_analytic.pixels, 50000);
  report("tilted table 15° vs analytic", vs_analytic);
  Renderer renderer(640, 480);
  const RenderResult mesh = renderer.render(cloth, table, camera);
  report("tilted table 15° vs OSMesa (interior)", depth_difference(view.depth, mesh.depth, interior));
  report("tilted table 15° vs OSMesa (whole)", depth_difference(view.depth, mesh.depth, cv::Mat1b()));
}

TEST(RenderPoints, TiltedPlaneSeenObliquelyMatchesAnalyticDepth) {
  // A cloth plane tilted 20° about x (z = 0.2 + tan 20° · y), camera tilted 12° about a skew
  // axis: depth is not affine in the pixel coordinates, the Keys surface must still be exact.
  const double slope = std::tan(20.0 * M_PI / 180);
  const ClothMesh cloth = grid_mesh(nodes, nodes, -0.25, 0.25, -0.25, 0.25, [&](double, double y) { return 0.2 + slope * y; });
  const Eigen::Vector3d normal(0.0, -slope, 1.0);  // n·p = 0.2
  const Camera camera = test::tilted_camera(1.2, 12.0, {1.0, 0.4, 0.0});
  const RenderResult view = render_points(cloth, TableParams{}, camera);
  cv::Mat1f analytic(480, 640, nan_f);
  cv::Mat1b interior(480, 640, uchar(0));
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const double z = plane_depth(camera, u, v, normal, 0.2);
      const Eigen::Vector3d p = camera.point_in_world(u, v, z);
      // Inside by two node spacings along the cloth (its y spacing is stretched by the slope).
      if (std::abs(p.x()) < 0.25 - 2 * spacing && std::abs(p.y()) < 0.25 - 2 * spacing) {
        ASSERT_EQ(view.cloth_mask(v, u), 255) << u << "," << v;
        ASSERT_NEAR(view.depth(v, u), z, 0.001) << u << "," << v;
        analytic(v, u) = float(z);
        interior(v, u) = 255;
      }
    }
  const DepthDifference vs_analytic = depth_difference(view.depth, analytic, interior);
  EXPECT_GT(vs_analytic.pixels, 30000);
  EXPECT_LT(vs_analytic.max_abs_m, 1e-4);
  report("plane tilted 20°, oblique camera vs analytic", vs_analytic);
  Renderer renderer(640, 480);
  const RenderResult mesh = renderer.render(cloth, TableParams{}, camera);
  report("plane tilted 20° vs OSMesa (interior)", depth_difference(view.depth, mesh.depth, interior));
}

// ---------------------------------------------------------------------------------------------
// Hidden points where layers overlap

// A nodes × nodes cloth (0.5 m along its rows) lying at z0 from y = −0.25 along +y, folded back
// over itself at `lower_length` (arc length along the cloth) around a semicircular crease of
// radius gap / 2, so the upper layer lies `gap` above the lower one.
struct Fold {
  ClothMesh mesh;
  double fold_y = 0, upper_end_y = 0, z0 = 0, gap = 0, lower_length = 0, crease_length = 0;
  bool on_lower(int row) const { return row * spacing < lower_length; }
  bool on_upper(int row) const { return row * spacing > lower_length + crease_length; }
};

Fold folded_cloth(double lower_length, double gap, double z0 = 0.002) {
  Fold fold;
  const double radius = gap / 2;
  fold.z0 = z0;
  fold.gap = gap;
  fold.lower_length = lower_length;
  fold.crease_length = M_PI * radius;
  fold.fold_y = -0.25 + lower_length;
  fold.upper_end_y = fold.fold_y - (cloth_side - lower_length - fold.crease_length);
  fold.mesh.rows = fold.mesh.cols = nodes;
  for (int r = 0; r < nodes; ++r)
    for (int c = 0; c < nodes; ++c) {
      const double x = -0.25 + c * spacing, t = r * spacing;
      if (t <= lower_length) {
        fold.mesh.positions.emplace_back(x, -0.25 + t, z0);
      } else if (t <= lower_length + fold.crease_length) {
        const double angle = (t - lower_length) / radius;
        fold.mesh.positions.emplace_back(x, fold.fold_y + radius * std::sin(angle), z0 + radius * (1 - std::cos(angle)));
      } else {
        fold.mesh.positions.emplace_back(x, fold.fold_y - (t - lower_length - fold.crease_length), z0 + gap);
      }
    }
  fold.mesh.faces = grid_faces(nodes, nodes);
  return fold;
}

TEST(RenderPoints, HiddenPointRemovalHidesTheLowerLayerOfAFold) {
  const Camera camera = Camera::looking_down(1.0);
  const PointDepthParams params;
  const double gap = 0.003;
  // Half over half: the upper layer covers the whole lower one.
  const Fold half = folded_cloth((cloth_side - M_PI * gap / 2) / 2, gap);
  // A third over the rest: part of the lower layer stays in view.
  const Fold third = folded_cloth(0.33, gap);
  for (const Fold* fold : {&half, &third}) {
    SCOPED_TRACE(fold == &half ? "half over half" : "a third over the rest");
    const std::vector<char> visible = visible_points(fold->mesh.positions, camera.centre(), params.hpr_gamma);
    int hidden_checked = 0, visible_checked = 0;
    for (int r = 0; r < nodes; ++r)
      for (int c = 2; c < nodes - 2; ++c) {  // two spacings in from the sides
        const Eigen::Vector3d& p = fold->mesh.positions[size_t(fold->mesh.node(r, c))];
        if (fold->on_upper(r)) {
          EXPECT_EQ(visible[size_t(fold->mesh.node(r, c))], 1) << "upper layer node " << r << "," << c;
          ++visible_checked;
        } else if (fold->on_lower(r) && p.y() > fold->upper_end_y + 2 * spacing && p.y() < fold->fold_y - 2 * spacing) {
          EXPECT_EQ(visible[size_t(fold->mesh.node(r, c))], 0) << "covered lower node " << r << "," << c;
          ++hidden_checked;
        } else if (fold->on_lower(r) && p.y() < fold->upper_end_y - 2 * spacing && p.y() > -0.25 + 2 * spacing) {
          EXPECT_EQ(visible[size_t(fold->mesh.node(r, c))], 1) << "uncovered lower node " << r << "," << c;
          ++visible_checked;
        }
      }
    EXPECT_GT(hidden_checked, 300);
    EXPECT_GT(visible_checked, 400);

    // The range map shows the upper layer over the fold, the lower layer beside it right up
    // to the fold's rim (filled behind the edge), but not without the fill: Katz's operator
    // hides a band of the lower layer beyond the rim that is in fact in view.
    for (bool fill : {true, false}) {
      SCOPED_TRACE(fill ? "filled behind edges" : "raw HPR footprint");
      PointDepthParams p = params;
      p.fill_behind_edges = fill;
      const RenderResult view = render_points(fold->mesh, TableParams{}, camera, p);
      int upper_pixels = 0, lower_pixels = 0, band_pixels = 0, band_holes = 0;
      for (int v = 0; v < 480; ++v)
        for (int u = 0; u < 640; ++u) {
          // Where the pixel ray crosses the upper layer's plane.
          const Eigen::Vector3d q = camera.point_in_world(u, v, 1.0 - fold->z0 - fold->gap);
          if (std::abs(q.x()) > 0.25 - 2 * spacing) continue;
          if (q.y() > fold->upper_end_y + 2 * spacing && q.y() < fold->fold_y - 2 * spacing) {
            ASSERT_EQ(view.cloth_mask(v, u), 255) << u << "," << v;
            ASSERT_NEAR(view.depth(v, u), 1.0 - fold->z0 - fold->gap, 0.001) << u << "," << v;
            ++upper_pixels;
          } else if (q.y() < fold->upper_end_y - 0.002 && q.y() > -0.25 + 2 * spacing) {
            if (!fill && q.y() > fold->upper_end_y - 2 * spacing) {  // HPR's band: not checked...
              const bool band = q.y() > fold->upper_end_y - 0.01;       // ...but mostly holes
              band_pixels += band;
              band_holes += band && view.cloth_mask(v, u) == 0;
              continue;
            }
            ASSERT_EQ(view.cloth_mask(v, u), 255) << u << "," << v;
            ASSERT_NEAR(view.depth(v, u), 1.0 - fold->z0, 0.001) << u << "," << v;
            ++lower_pixels;
          }
        }
      EXPECT_GT(upper_pixels, 10000);
      if (fold == &third) {
        EXPECT_GT(lower_pixels, 10000);
        if (!fill) {
          EXPECT_GT(band_holes, band_pixels / 2);
        }
      }
    }
  }
}

TEST(RenderPoints, FoldAgreesWithOSMesa) {
  const Camera camera = Camera::looking_down(1.0);
  const Fold fold = folded_cloth(0.33, 0.003);
  const RenderResult view = render_points(fold.mesh, TableParams{}, camera);
  Renderer renderer(640, 480);
  const RenderResult mesh = renderer.render(fold.mesh, TableParams{}, camera);
  const cv::Mat1b both = view.cloth_mask & mesh.cloth_mask;
  const DepthDifference d = depth_difference(view.depth, mesh.depth, both);
  report("fold (a third over) vs OSMesa, cloth", d);
  EXPECT_LT(d.mean_abs_m, 0.0005);
  const int mask_mismatch = cv::countNonZero(view.cloth_mask != mesh.cloth_mask);
  EXPECT_LT(mask_mismatch, 0.02 * cv::countNonZero(mesh.cloth_mask));
}

// ---------------------------------------------------------------------------------------------
// depth_difference

TEST(DepthDifference, ReportsMeanAndNearestRankP95OfAKnownOffsetPattern) {
  cv::Mat1f a(50, 40), b(50, 40);
  cv::Mat1b mask(50, 40, uchar(255));
  int k = 0;
  for (int v = 0; v < 50; ++v)
    for (int u = 0; u < 40; ++u) {
      a(v, u) = float(0.8 + 0.001 * u);
      // |a − b| runs through 0.1, 0.2, ..., 10.0 mm, 20 times over, alternating in sign.
      const double offset = 1e-4 * (k % 100 + 1) * (k % 2 ? -1 : 1);
      b(v, u) = float(a(v, u) + offset);
      ++k;
    }
  const DepthDifference d = depth_difference(a, b, mask);
  EXPECT_EQ(d.pixels, 2000);
  EXPECT_NEAR(d.mean_abs_m, 5.05e-3, 1e-6);
  EXPECT_NEAR(d.p95_abs_m, 9.5e-3, 1e-6);
  EXPECT_NEAR(d.max_abs_m, 10e-3, 1e-6);

  // Excluded: pixels outside the mask and pixels without a reading in either image.
  cv::Mat1f a2 = a.clone(), b2 = b.clone();
  mask.rowRange(0, 10).setTo(0);                     // 400 px masked out
  a2.rowRange(10, 15).setTo(nan_f);                  // 200 px without reading in a
  b2.rowRange(15, 20).setTo(nan_f);                  // 200 px without reading in b
  b2.rowRange(20, 50).setTo(0);                      // the rest: made wildly different...
  b2.rowRange(20, 50) += a2.rowRange(20, 50) + 0.003f;  // ...then a constant 3 mm offset
  const DepthDifference e = depth_difference(a2, b2, mask);
  EXPECT_EQ(e.pixels, 1200);
  EXPECT_NEAR(e.mean_abs_m, 0.003, 1e-6);
  EXPECT_NEAR(e.p95_abs_m, 0.003, 1e-6);

  EXPECT_EQ(depth_difference(a, b, cv::Mat1b()).pixels, 2000);  // empty mask: all pixels
  const DepthDifference none = depth_difference(a, b, cv::Mat1b(50, 40, uchar(0)));
  EXPECT_EQ(none.pixels, 0);
  EXPECT_TRUE(std::isnan(none.mean_abs_m));
  EXPECT_THROW(depth_difference(a, cv::Mat1f(10, 10, 0.f), cv::Mat1b()), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Against OSMesa on a wrinkled cloth

// A wrinkled 40×40 cloth: broad bumps up to 2 cm plus a diagonal ripple of ±5 mm.
double wrinkled_height(double x, double y) {
  return 0.007 + 0.02 * std::pow(std::sin(9 * x) * std::cos(7 * y), 2) + 0.005 * std::sin(23 * x + 11 * y);
}

// Exact depth of the analytic height field along the ray of pixel (u, v) (bisection).
double height_field_depth(const Camera& camera, int u, int v) {
  const test::Ray ray = test::pixel_ray(camera, u, v);
  const auto above = [&](double t) {
    const Eigen::Vector3d p = ray.origin + t * ray.direction;
    return p.z() > wrinkled_height(p.x(), p.y());
  };
  double near = 0.5, far = 1.5;
  if (!above(near) || above(far)) return std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (near + far);
    (above(mid) ? near : far) = mid;
  }
  return 0.5 * (near + far);
}

TEST(RenderPoints, WrinkledClothAgreesWithOSMesaAndTheTrueSurface) {
  const ClothMesh cloth = grid_mesh(nodes, nodes, -0.25, 0.25, -0.25, 0.25, wrinkled_height);
  const Camera camera = Camera::looking_down(1.0);
  const TableParams table;
  const RenderResult view = render_points(cloth, table, camera);
  Renderer renderer(640, 480);
  const RenderResult mesh = renderer.render(cloth, table, camera);

  const double inner = 0.25 - 2 * spacing;
  const cv::Mat1b interior = interior_mask(mesh.depth, camera, [&](const Eigen::Vector3d& p) {
    return std::abs(p.x()) < inner && std::abs(p.y()) < inner;
  });
  ASSERT_GT(cv::countNonZero(interior), 50000);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      if (interior(v, u)) {
        ASSERT_EQ(view.cloth_mask(v, u), 255) << u << "," << v;
      }

  const DepthDifference vs_mesh = depth_difference(view.depth, mesh.depth, interior);
  report("wrinkled vs OSMesa (interior)", vs_mesh);
  EXPECT_LT(vs_mesh.mean_abs_m, 0.0005);
  EXPECT_LT(vs_mesh.p95_abs_m, 0.001);
  EXPECT_GT(vs_mesh.max_abs_m, 1e-6);  // a different (smooth) surface, not the same triangles

  cv::Mat1f truth(480, 640, nan_f);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      if (interior(v, u)) truth(v, u) = float(height_field_depth(camera, u, v));
  const DepthDifference points_truth = depth_difference(view.depth, truth, interior);
  const DepthDifference mesh_truth = depth_difference(mesh.depth, truth, interior);
  report("wrinkled point path vs true surface", points_truth);
  report("wrinkled OSMesa vs true surface", mesh_truth);
  // Cubic convolution follows the smooth cloth more closely than flat triangles do.
  EXPECT_LT(points_truth.mean_abs_m, mesh_truth.mean_abs_m);

  // The footprint agrees with OSMesa's cloth mask except along the border.
  const int mismatch = cv::countNonZero(view.cloth_mask != mesh.cloth_mask);
  EXPECT_LT(mismatch, 0.02 * cv::countNonZero(mesh.cloth_mask));
  report("wrinkled vs OSMesa (whole image)", depth_difference(view.depth, mesh.depth, cv::Mat1b()));
}

// ---------------------------------------------------------------------------------------------
// Other behaviour

TEST(RenderPoints, NonGridMeshFallsBackToTheTrianglesAndKeepsTheUpperLayer) {
  // Two unconnected squares (not a grid): the triangle planes give the depth.
  const ClothMesh lower = grid_mesh(10, 10, -0.2, 0.2, -0.2, 0.2, [](double, double) { return 0.010; });
  const ClothMesh upper = grid_mesh(5, 5, 0.0, 0.2, -0.1, 0.1, [](double, double) { return 0.013; });
  const Camera camera = Camera::looking_down(1.0);
  const RenderResult view = render_points(test::merged(lower, upper), TableParams{}, camera);
  const Eigen::Vector3d on_upper = camera.project({0.1, 0.0, 0.013});
  const Eigen::Vector3d on_lower = camera.project({-0.1, 0.0, 0.010});
  EXPECT_NEAR(view.depth(int(on_upper.y()), int(on_upper.x())), 0.987, 1e-5);
  EXPECT_NEAR(view.depth(int(on_lower.y()), int(on_lower.x())), 0.990, 1e-5);
  EXPECT_EQ(view.cloth_mask(int(on_upper.y()), int(on_upper.x())), 255);
}

TEST(RenderPoints, TableHidesClothBelowItsTopAndEmptyClothShowsTheTable) {
  const ClothMesh below = grid_mesh(5, 5, -0.2, 0.2, -0.2, 0.2, [](double, double) { return -0.01; });
  const Camera camera = Camera::looking_down(1.0, 64, 48, 52.5, 52.5);
  const RenderResult view = render_points(below, TableParams{}, camera);
  EXPECT_EQ(cv::countNonZero(view.cloth_mask), 0);
  EXPECT_NEAR(view.depth(24, 32), 1.0, 1e-6);
  const RenderResult empty = render_points(ClothMesh{}, TableParams{}, camera);
  EXPECT_EQ(cv::countNonZero(empty.cloth_mask), 0);
  EXPECT_NEAR(empty.depth(24, 32), 1.0, 1e-6);
  // Outside a small table: no reading, background colour.
  TableParams small;
  small.size = {0.1, 0.1};
  const RenderResult off = render_points(ClothMesh{}, small, camera);
  EXPECT_TRUE(std::isnan(off.depth(0, 0)));
  EXPECT_EQ(off.rgb(0, 0), cv::Vec3b(31, 31, 31));
}

TEST(RenderPoints, ShadesClothAndTableLikeTheRenderer) {
  const ClothMesh cloth = grid_mesh(nodes, nodes, -0.25, 0.25, -0.25, 0.25, wrinkled_height);
  const Camera camera = Camera::looking_down(1.0);
  const RenderResult view = render_points(cloth, TableParams{}, camera);
  Renderer renderer(640, 480);
  const RenderResult mesh = renderer.render(cloth, TableParams{}, camera);
  // Same colours under the same light: the images agree to a few grey levels on average.
  cv::Mat diff;
  cv::absdiff(view.rgb, mesh.rgb, diff);
  const cv::Scalar mean = cv::mean(diff);
  EXPECT_LT(mean[0] + mean[1] + mean[2], 3 * 4.0);
  // The cloth is blue (B > R), the table is not.
  EXPECT_GT(view.rgb(240, 320)[0], view.rgb(240, 320)[2]);
  EXPECT_LT(view.rgb(5, 5)[0], view.rgb(5, 5)[2]);
}

TEST(RenderPoints, RejectsBadInput) {
  ClothMesh bad = grid_mesh(3, 3, 0, 1, 0, 1, [](double, double) { return 0.0; });
  bad.faces.push_back({0, 1, 99});
  EXPECT_THROW(render_points(bad, TableParams{}, Camera::looking_down(1.0)), std::invalid_argument);
  Camera no_size = Camera::looking_down(1.0);
  no_size.width = 0;
  EXPECT_THROW(render_points(ClothMesh{}, TableParams{}, no_size), std::invalid_argument);
}

}  // namespace
}  // namespace clothloop
