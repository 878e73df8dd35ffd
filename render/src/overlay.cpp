#include "clothloop/render/overlay.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace clothloop {
namespace {

// Sub-pixel drawing: OpenCV takes integer points with `shift` fractional bits.
constexpr int shift_bits = 4;
constexpr double shift_scale = 1 << shift_bits;

cv::Point fixed_point(const cv::Point2d& p) {
  return {int(std::lround(p.x * shift_scale)), int(std::lround(p.y * shift_scale))};
}

// Rank 1 stands out in white and thicker; the others cycle through saturated colours. Every
// curve gets a black outline so it reads on the RGB frame and on the jet colour map alike
// (a red curve would vanish on the red, near parts of the map, which is where wrinkles are).
cv::Scalar rank_colour(int rank) {
  static const cv::Scalar others[] = {{0, 255, 255}, {255, 0, 255}, {0, 255, 0}, {255, 255, 0}, {0, 128, 255}};
  if (rank == 1) return {255, 255, 255};
  return others[size_t(std::max(rank, 0)) % 5];
}

void outlined_text(cv::Mat3b& image, const std::string& text, cv::Point origin, double scale,
                   const cv::Scalar& colour) {
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 3, cv::LINE_AA);
  cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat3b depth_colour_map(const cv::Mat1f& depth_m) {
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (int r = 0; r < depth_m.rows; ++r)
    for (int c = 0; c < depth_m.cols; ++c) {
      const float z = depth_m(r, c);
      if (std::isfinite(z)) {
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
    }
  cv::Mat1b level(depth_m.rows, depth_m.cols, uchar(0));
  cv::Mat1b invalid(depth_m.rows, depth_m.cols, uchar(0));
  const float range = hi - lo;
  for (int r = 0; r < depth_m.rows; ++r)
    for (int c = 0; c < depth_m.cols; ++c) {
      const float z = depth_m(r, c);
      if (!std::isfinite(z)) {
        invalid(r, c) = 255;
        continue;
      }
      // Near = warm: jet runs blue (0) -> red (255), so the nearest depth maps to 255.
      const float t = range > 0 ? (z - lo) / range : 0.5f;
      level(r, c) = cv::saturate_cast<uchar>(255.0f * (1.0f - t));
    }
  cv::Mat3b colour;
  cv::applyColorMap(level, colour, cv::COLORMAP_JET);
  colour.setTo(cv::Scalar(0, 0, 0), invalid);
  return colour;
}

void draw_overlay(cv::Mat3b& image, const Overlay& overlay) {
  const int thickness = std::max(1, image.cols / 320);  // 2 px at 640 wide
  for (const OverlayCurve& curve : overlay.curves) {
    if (curve.points_px.empty()) continue;
    const cv::Scalar colour = rank_colour(curve.rank);
    std::vector<cv::Point> points;
    points.reserve(curve.points_px.size());
    for (const auto& p : curve.points_px) points.push_back(fixed_point(p));
    const int width = curve.rank == 1 ? thickness + 1 : thickness;
    cv::polylines(image, points, false, {0, 0, 0}, width + 4, cv::LINE_AA, shift_bits);
    cv::polylines(image, points, false, colour, width, cv::LINE_AA, shift_bits);
    if (curve.rank > 0) {  // label beside the middle of the curve
      const cv::Point2d& mid = curve.points_px[curve.points_px.size() / 2];
      outlined_text(image, std::to_string(curve.rank), cv::Point(int(mid.x) + 4, int(mid.y) - 4),
                    0.5, colour);
    }
  }
  for (const auto& p : overlay.points_px)
    cv::circle(image, fixed_point(p), int(2 * shift_scale), {255, 255, 0}, 1, cv::LINE_AA, shift_bits);
  if (overlay.grasp_px) {
    const cv::Point grasp = fixed_point(*overlay.grasp_px);
    if (overlay.pull_end_px)
      cv::arrowedLine(image, grasp, fixed_point(*overlay.pull_end_px), {0, 255, 0}, thickness + 1,
                      cv::LINE_AA, shift_bits, 0.2);
    cv::circle(image, grasp, int(7 * shift_scale), {255, 0, 255}, thickness + 1, cv::LINE_AA, shift_bits);
    cv::circle(image, grasp, int(2 * shift_scale), {255, 0, 255}, cv::FILLED, cv::LINE_AA, shift_bits);
  }
  if (!overlay.caption.empty()) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(overlay.caption, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &baseline);
    cv::rectangle(image, cv::Rect(0, 0, std::min(image.cols, size.width + 10), size.height + baseline + 8),
                  {0, 0, 0}, cv::FILLED);
    cv::putText(image, overlay.caption, cv::Point(5, size.height + 4), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                {255, 255, 255}, 1, cv::LINE_AA);
  }
}

}  // namespace clothloop
