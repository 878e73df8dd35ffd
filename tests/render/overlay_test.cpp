// Overlays draw where asked and the depth colour map encodes near as warm.
#include "clothloop/render/overlay.h"

#include <gtest/gtest.h>

#include <cmath>

namespace clothloop {
namespace {

int changed_pixels(const cv::Mat3b& a, const cv::Mat3b& b, const cv::Rect& region) {
  int n = 0;
  for (int r = region.y; r < region.y + region.height; ++r)
    for (int c = region.x; c < region.x + region.width; ++c) n += a(r, c) != b(r, c);
  return n;
}

TEST(DepthColourMap, NearIsWarmFarIsCoolAndMissingIsBlack) {
  cv::Mat1f depth(10, 30, 1.0f);
  for (int c = 0; c < 30; ++c) depth.col(c).setTo(0.9f + 0.1f * c / 29.0f);
  depth(5, 15) = NAN;
  const cv::Mat3b colour = depth_colour_map(depth);
  const cv::Vec3b near = colour(2, 0), far = colour(2, 29);
  EXPECT_GT(near[2], near[0] + 100);  // red
  EXPECT_GT(far[0], far[2] + 100);    // blue
  EXPECT_EQ(colour(5, 15), cv::Vec3b(0, 0, 0));
}

TEST(DrawOverlay, DrawsCurvesGraspArrowAndCaptionWhereAsked) {
  const cv::Mat3b blank(240, 320, cv::Vec3b(90, 90, 90));
  cv::Mat3b image = blank.clone();
  Overlay overlay;
  overlay.curves.push_back({{{40, 200}, {80, 190}, {120, 200}}, 1});
  overlay.grasp_px = cv::Point2d(250, 60);
  overlay.pull_end_px = cv::Point2d(300, 60);
  overlay.caption = "iteration 3";
  draw_overlay(image, overlay);
  // The rank-1 curve is white along its path (and outlined in black beside it).
  const cv::Vec3b on_curve = image(195, 60);
  EXPECT_GT(on_curve[0] + on_curve[1] + on_curve[2], 3 * 200);
  int dark = 0;
  for (int r = 185; r < 205; ++r) dark += image(r, 60)[1] < 60;  // darker than the grey 90
  EXPECT_GT(dark, 0);
  EXPECT_GT(changed_pixels(image, blank, {245, 55, 60, 10}), 30);  // grasp circle + arrow
  EXPECT_GT(changed_pixels(image, blank, {0, 0, 100, 20}), 50);    // caption
  EXPECT_EQ(changed_pixels(image, blank, {0, 100, 200, 60}), 0);   // nothing elsewhere
}

}  // namespace
}  // namespace clothloop
