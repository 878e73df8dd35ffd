// The geometry-based wrinkle analysis end to end (paper §3.3; docs/design.md "Geometry-based
// wrinkles"). Stage implementations live in geometry_bspline.cpp, geometry_curvature.cpp
// and geometry_wrinkles.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <string>

#include "clothloop/core/errors.h"
#include "geometry_internal.h"

namespace clothloop::geometry_detail {

void validate(const HeightMap& height, const GeometryParams& p) {
  const auto fail = [](const std::string& what) {
    throw InputError("geometry analysis: " + what);
  };
  if (height.height_mm.empty()) fail("height map: height_mm is empty");
  if (height.mask.size() != height.height_mm.size())
    fail("height map: mask size differs from height_mm size");
  if (!(height.mm_per_px > 0) || !std::isfinite(height.mm_per_px))
    fail("height map: mm_per_px must be positive, got " + std::to_string(height.mm_per_px));
  if (p.patch_size_px < 4) fail("patch_size_px must be at least 4");
  if (p.control_points < 4 || p.control_points > p.patch_size_px)
    fail("control_points must be in [4, patch_size_px]");
  if (p.tilings < 1) fail("tilings must be at least 1");
  if (!(p.fit_regularisation >= 0)) fail("fit_regularisation must be non-negative");
  if (!(p.derivative_sigma_px > 0)) fail("derivative_sigma_px must be positive");
  if (p.derivative_kernel_px < 3 || p.derivative_kernel_px % 2 == 0)
    fail("derivative_kernel_px must be odd and at least 3");
  if (!(p.flat_curvedness_per_mm >= 0)) fail("flat_curvedness_per_mm must be non-negative");
  if (p.pyramid_levels < 1) fail("pyramid_levels must be at least 1");
  if (!(p.pyramid_sigma0_px >= 0)) fail("pyramid_sigma0_px must be non-negative");
  if (!(p.pyramid_ratio >= 1)) fail("pyramid_ratio must be at least 1");
  if (int(p.ridge_threshold_per_mm.size()) != p.pyramid_levels)
    fail("ridge_threshold_per_mm needs one value per pyramid level (" +
         std::to_string(p.pyramid_levels) + "), got " +
         std::to_string(p.ridge_threshold_per_mm.size()));
  if (p.min_segment_px < 1) fail("min_segment_px must be at least 1");
  if (!(p.join_distance_px >= 0)) fail("join_distance_px must be non-negative");
  if (!(p.join_direction_weight >= 0)) fail("join_direction_weight must be non-negative");
  if (p.polynomial_degree < 0 || p.polynomial_degree > 9)
    fail("polynomial_degree must be in [0, 9]");
  if (p.triplet_max_walk_px < 1) fail("triplet_max_walk_px must be at least 1");
}

}  // namespace clothloop::geometry_detail

namespace clothloop {

GeometryParams kinect_geometry_params() {
  GeometryParams p;
  p.control_points = 5;
  p.ridge_threshold_per_mm = {0.08, 0.08 / 1.5, 0.08 / 2.25};
  p.flat_curvedness_per_mm = 0.02;
  p.min_wrinkle_height_mm = 3.0;
  return p;
}

GeometryResult analyse_geometry(const HeightMap& height, const GeometryParams& params) {
  using namespace geometry_detail;
  validate(height, params);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat1b& mask = height.mask;
  const cv::Mat1b valid = valid_pixels(height);
  GeometryResult r;

  // 1. B-spline surface (continued smoothly past the cloth border for the filters below).
  const cv::Mat1f surface = fit_surface_everywhere(height.height_mm, valid, params);
  r.surface_mm = surface.clone();
  r.surface_mm.setTo(nan, mask == 0);

  // 2. Curvatures, shape index, types, convex mask, contours.
  Curvatures c;
  principal_curvatures(surface, mask, params.derivative_sigma_px, params.derivative_kernel_px / 2,
                       height.mm_per_px, c);
  r.kappa_a = c.kappa_a;
  r.kappa_b = c.kappa_b;
  r.direction_a = c.direction_a;
  r.shape_index = cv::Mat1f(mask.size(), nan);
  r.shape_type = cv::Mat1b(mask.size(), uchar(ShapeType::none));
  r.convex_mask = cv::Mat1b(mask.size(), uchar(0));
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u) {
      if (!mask(v, u)) continue;
      const double ka = c.kappa_a(v, u), kb = c.kappa_b(v, u);
      const ShapeType type = classify_shape(ka, kb, params.flat_curvedness_per_mm);
      r.shape_index(v, u) = float(shape_index(ka, kb));
      r.shape_type(v, u) = uchar(type);
      if (is_convex(type)) r.convex_mask(v, u) = 255;
    }
  r.contour_mask = cv::Mat1b(mask.size(), uchar(0));
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u) {
      if (!r.convex_mask(v, u)) continue;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int x = u + du[k], y = v + dv[k];
        if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows) continue;
        if (mask(y, x) && !r.convex_mask(y, x)) {
          r.contour_mask(v, u) = 255;
          break;
        }
      }
    }

  // 3. Multi-scale ridges, kept in convex regions, thinned.
  r.ridge_mask = detect_ridges(surface, mask, height.mm_per_px, params);
  r.ridge_mask &= r.convex_mask;
  thin(r.ridge_mask);

  // 4. Segments -> wrinkles (joined within one convex region).
  cv::Mat1i regions;
  cv::connectedComponents(r.convex_mask, regions, 8, CV_32S);
  auto chains = link_ridge_segments(r.ridge_mask, params.min_segment_px);
  chains = join_segments(std::move(chains), regions, params);

  // 5. Quantification and the paper's filters.
  for (const auto& chain : chains) {
    Wrinkle w = describe_wrinkle(chain, r, surface, mask, height.mm_per_px, params);
    if (w.length_px < params.min_wrinkle_length_px) continue;
    if (!w.height_mm || *w.height_mm < params.min_wrinkle_height_mm) continue;
    r.wrinkles.push_back(std::move(w));
  }
  std::stable_sort(r.wrinkles.begin(), r.wrinkles.end(), [](const Wrinkle& a, const Wrinkle& b) {
    return a.score > b.score;
  });
  for (const Wrinkle& w : r.wrinkles) r.local_wrinkledness += w.score;
  return r;
}

}  // namespace clothloop
