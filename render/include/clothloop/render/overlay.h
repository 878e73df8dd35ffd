// Drawing on images: wrinkle curves with their ranks, points, the grasp point and the pull
// arrow, over RGB frames or a colour map of the depth. Plain geometry in, pixels out, so
// perception and planner results can be shown without this module knowing either.
#pragma once

#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace clothloop {

/// A polyline in pixel coordinates (u, v) with an optional rank label (1 = largest).
struct OverlayCurve {
  std::vector<cv::Point2d> points_px;
  int rank = 0;  ///< 0 = no label
};

/// What to draw. Colours are chosen by the drawing code (rank 1 stands out).
struct Overlay {
  std::vector<OverlayCurve> curves;
  std::vector<cv::Point2d> points_px;       ///< small markers (e.g. triplet contour points)
  std::optional<cv::Point2d> grasp_px;      ///< grasp point
  std::optional<cv::Point2d> pull_end_px;   ///< end of the pull arrow starting at grasp_px
  std::string caption;                      ///< one line of text at the top left
};

/// Colour map of a depth image (m, NaN = none shown black), near = warm, far = cool,
/// stretched over the valid range.
cv::Mat3b depth_colour_map(const cv::Mat1f& depth_m);

/// Draws `overlay` onto `image` in place.
void draw_overlay(cv::Mat3b& image, const Overlay& overlay);

}  // namespace clothloop
