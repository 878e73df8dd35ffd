// Visualisation of the geometry-based analysis for overlays (pure OpenCV drawing).
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "geometry_internal.h"

namespace clothloop {

cv::Mat3b draw_geometry(const GeometryResult& r) {
  cv::Mat3b image(r.shape_index.size(), cv::Vec3b(0, 0, 0));
  // Shape index −1 … 1 through a blue–white–red ramp (concave cool, convex warm).
  cv::Mat1b index8(r.shape_index.size(), uchar(0));
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u) {
      const float s = r.shape_index(v, u);
      if (std::isfinite(s)) index8(v, u) = cv::saturate_cast<uchar>((s + 1.0f) * 127.5f);
    }
  cv::Mat3b coloured;
  cv::applyColorMap(index8, coloured, cv::COLORMAP_JET);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u) {
      const auto type = ShapeType(r.shape_type(v, u));
      if (type == ShapeType::none) continue;
      image(v, u) = type == ShapeType::flat ? cv::Vec3b(128, 128, 128) : coloured(v, u);
    }
  image.setTo(cv::Vec3b(255, 255, 255), r.contour_mask);
  for (const Wrinkle& w : r.wrinkles)
    for (const Triplet& t : w.triplets) {
      const cv::Point p(int(std::lround(t.ridge_px.x())), int(std::lround(t.ridge_px.y())));
      for (const auto& c : {t.contour_a_px, t.contour_b_px}) {
        const cv::Point q(int(std::lround(c.x())), int(std::lround(c.y())));
        cv::line(image, p, q, cv::Scalar(0, 160, 0), 1, cv::LINE_8);
        cv::circle(image, q, 1, cv::Scalar(0, 255, 0), cv::FILLED);
      }
    }
  image.setTo(cv::Vec3b(0, 0, 255), r.ridge_mask);
  for (const Wrinkle& w : r.wrinkles) {
    // The fitted polynomial curve over the wrinkle's extent along its direction.
    const Eigen::Vector2d normal(-w.direction_px.y(), w.direction_px.x());
    // The PCA mean: the centre is the curve point at u' = 0, offset by a_0 along the normal.
    const Eigen::Vector2d origin =
        w.centre_px - (w.polynomial.empty() ? 0.0 : w.polynomial[0]) * normal;
    const double s0 = (w.endpoints_px[0] - origin).dot(w.direction_px);
    const double s1 = (w.endpoints_px[1] - origin).dot(w.direction_px);
    std::vector<cv::Point> curve;
    const int steps = std::max(2, int(std::abs(s1 - s0)));
    for (int i = 0; i <= steps; ++i) {
      const double s = s0 + (s1 - s0) * i / steps;
      double value = 0, power = 1;
      for (double a : w.polynomial) value += a * power, power *= s;
      const Eigen::Vector2d p = origin + s * w.direction_px + value * normal;
      curve.emplace_back(int(std::lround(p.x())), int(std::lround(p.y())));
    }
    cv::polylines(image, curve, false, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  }
  return image;
}

}  // namespace clothloop
