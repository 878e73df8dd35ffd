// Internals of the flatness indexes (see clothloop/perception/flatness.h), exposed for tests.
#pragma once

#include <opencv2/core.hpp>

#include "clothloop/perception/height_map.h"

namespace clothloop::flatness_detail {

/// Rows of the moment images plane_fit_gradients() holds at a time (plus its context rows):
/// about 1.4 MB for a 640-pixel-wide cloth instead of 13 MB for the whole box.
constexpr int kGradientBandRows = 64;

/// The height gradient (dimensionless: mm per mm) at every cloth pixel with a reading, and
/// that set of pixels (`on_cloth`, 255 on the cloth).
///
/// With smoothing (σ > 0): the slope of the plane fitted by Gaussian-weighted least squares to
/// the cloth pixels around each pixel (normalised differential convolution). In the cloth's
/// interior this is exactly the Gaussian-derivative filter; near the cloth's border it stays
/// exact for planes, where a smoothed-then-differenced map would bend (the table never enters
/// the fit). The window moments are computed `band_rows` rows at a time; the result is the
/// same, bit for bit, for every band height. Without smoothing: central differences where both
/// neighbours are on the cloth, one-sided where one is, 0 where none is.
void plane_fit_gradients(const HeightMap& map, double sigma, int band_rows, cv::Mat1f& grad_u,
                         cv::Mat1f& grad_v, cv::Mat1b& on_cloth);

}  // namespace clothloop::flatness_detail
