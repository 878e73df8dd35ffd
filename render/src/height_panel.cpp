#include "clothloop/render/height_panel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace clothloop {
namespace {

const cv::Vec3b kTableGrey(90, 90, 90);

void check(const HeightScale& scale) {
  if (!(scale.max_mm > scale.min_mm)) throw std::invalid_argument("height scale: max_mm must exceed min_mm");
}

/// Jet level 0 (blue) … 255 (red) of a height on the fixed scale.
uchar level(double height_mm, const HeightScale& scale) {
  if (!std::isfinite(height_mm)) return 0;
  const double t = (height_mm - scale.min_mm) / (scale.max_mm - scale.min_mm);
  return cv::saturate_cast<uchar>(255.0 * std::clamp(t, 0.0, 1.0));
}

/// OpenCV's jet colour of a level. The 256 colours are looked up once: applyColorMap builds its
/// table on every call, and the colour bar asks for a colour per row of every video frame.
cv::Vec3b jet(uchar value) {
  static const cv::Mat3b table = [] {
    cv::Mat1b ramp(1, 256);
    for (int k = 0; k < 256; ++k) ramp(0, k) = uchar(k);
    cv::Mat3b colours;
    cv::applyColorMap(ramp, colours, cv::COLORMAP_JET);
    return colours;
  }();
  return table(0, value);
}

void label(cv::Mat3b& image, const std::string& text, cv::Point right_baseline) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &baseline);
  const cv::Point origin(right_baseline.x - size.width, right_baseline.y);
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 3, cv::LINE_AA);
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255}, 1, cv::LINE_AA);
}

/// The bar: a vertical jet strip along the right edge, max at the top, labelled at both ends.
void draw_colour_bar(cv::Mat3b& image, const HeightScale& scale) {
  const int width = std::max(6, image.cols / 40), margin = std::max(4, image.rows / 24);
  const int x1 = image.cols - margin, x0 = x1 - width, y0 = margin + 8, y1 = image.rows - margin - 8;
  if (x0 < 0 || y1 - y0 < 10) return;  // too small an image for a bar
  for (int y = y0; y <= y1; ++y) {
    const double height = scale.max_mm - (scale.max_mm - scale.min_mm) * (y - y0) / double(y1 - y0);
    cv::line(image, {x0, y}, {x1, y}, cv::Scalar(jet(level(height, scale))), 1);
  }
  cv::rectangle(image, {x0 - 1, y0 - 1}, {x1 + 1, y1 + 1}, {255, 255, 255}, 1);
  char text[32];
  std::snprintf(text, sizeof text, "%.0f mm", scale.max_mm);
  label(image, text, {x0 - 3, y0 + 8});
  std::snprintf(text, sizeof text, "%.0f mm", scale.min_mm);
  label(image, text, {x0 - 3, y1});
}

}  // namespace

cv::Mat1f heights_above_table(const cv::Mat1f& depth_m, const Camera& camera,
                              const Eigen::Vector3d& table_normal_world, double table_offset_m) {
  cv::Mat1f height(depth_m.size(), std::numeric_limits<float>::quiet_NaN());
  const Eigen::Vector3d n = table_normal_world.normalized();
  for (int v = 0; v < depth_m.rows; ++v)
    for (int u = 0; u < depth_m.cols; ++u) {
      const float z = depth_m(v, u);
      if (std::isfinite(z)) height(v, u) = float(1e3 * (n.dot(camera.point_in_world(u, v, z)) - table_offset_m));
    }
  return height;
}

cv::Vec3b height_colour(double height_mm, const HeightScale& scale) {
  check(scale);
  if (!std::isfinite(height_mm)) return {0, 0, 0};
  if (height_mm <= scale.table_band_mm) return kTableGrey;
  return jet(level(height_mm, scale));
}

cv::Mat3b height_colour_map(const cv::Mat1f& height_mm, const HeightScale& scale) {
  check(scale);
  cv::Mat1b levels(height_mm.size(), uchar(0));
  for (int v = 0; v < height_mm.rows; ++v)
    for (int u = 0; u < height_mm.cols; ++u) levels(v, u) = level(height_mm(v, u), scale);
  cv::Mat3b colour;
  cv::applyColorMap(levels, colour, cv::COLORMAP_JET);
  for (int v = 0; v < height_mm.rows; ++v)
    for (int u = 0; u < height_mm.cols; ++u) {
      const float h = height_mm(v, u);
      if (!std::isfinite(h)) colour(v, u) = cv::Vec3b(0, 0, 0);
      else if (h <= scale.table_band_mm) colour(v, u) = kTableGrey;
    }
  draw_colour_bar(colour, scale);
  return colour;
}

}  // namespace clothloop
