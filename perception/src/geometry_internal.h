// Internals of the geometry-based wrinkle analysis (see clothloop/perception/geometry.h).
// The stages are separate functions so each can be reasoned about (and timed) on its own.
#pragma once

#include <opencv2/core.hpp>
#include <cstddef>
#include <vector>

#include "clothloop/perception/geometry.h"

namespace clothloop::geometry_detail {

/// Throws InputError when the map or the parameters cannot be analysed.
void validate(const HeightMap& height, const GeometryParams& params);

/// Pixels that are on the cloth and have a finite height.
cv::Mat1b valid_pixels(const HeightMap& height);

/// Rows of the fit's accumulators and of the derivative images held at a time: about 0.6 and
/// 1 MB for a 768-pixel-wide image instead of 4.4 and 7.4 MB for the whole image. Every stage
/// that works in bands gives the same values, bit for bit, for any band height.
constexpr int kImageBandRows = 64;

/// Gaussian-derivative images of a band of rows of a surface (mm): first derivatives
/// (dimensionless) and second derivatives (1/mm). x = u (right), y = v (down).
struct Derivatives {
  cv::Mat1f hx, hy, hxx, hxy, hyy;
};
/// This thread's scratch images, in one buffer kept between calls (fresh allocations each call
/// cost more in page faults than the filtering itself) and shared by the stages of an
/// analysis, which use them one after the other: the B-spline fit's accumulators, then the
/// derivative images of each curvature stage, a band of rows at a time. Asking for one view
/// invalidates the others.
class ScratchImages {
 public:
  /// Derivative images of `size` over the buffer.
  Derivatives& derivatives(cv::Size size);
  /// The fit's per-pixel sum of patch values and count of patches, of `size`, over the buffer.
  void accumulators(cv::Size size, cv::Mat1d& sum, cv::Mat1i& count);

 private:
  /// Storage for `bytes` (suitably aligned for doubles), grown as needed.
  std::byte* reserve(size_t bytes);
  std::vector<std::byte> buffer_;  // bytes provide storage for the images of either view
  Derivatives derivatives_;
};
ScratchImages& scratch_images();

/// Step 1: B-spline surface fitted on `valid` pixels, defined on the whole image: off the
/// valid pixels it is the fitted patches' smooth continuation where a fitted patch covers the
/// pixel, else the nearest fitted value. This continuation only feeds the derivative filters
/// near the cloth border (so the table never pulls the border down); callers mask it. The
/// patches' values are summed `band_rows` rows at a time.
cv::Mat1f fit_surface_everywhere(const cv::Mat1f& height_mm, const cv::Mat1b& valid,
                                 const GeometryParams& params, int band_rows = kImageBandRows);

/// Principal curvatures of the Monge patch z = h(x, y) of a surface (mm) with pixel spacing
/// mm_per_px, from its Gaussian derivatives at scale σ (px, kernel radius in px), crest
/// positive (κa ≥ κb, 1/mm), with the unit image-plane direction (x = u right, y = v down) of
/// κa. Computed where `mask` is set, NaN / (0, 0) elsewhere; the derivatives are filtered
/// `band_rows` rows at a time. Writes into `out`, reusing its buffers when they already have
/// the right size.
struct Curvatures {
  cv::Mat1f kappa_a, kappa_b;
  cv::Mat2f direction_a;
};
void principal_curvatures(const cv::Mat1f& surface_mm, const cv::Mat1b& mask, double sigma_px, int radius_px,
                          double mm_per_px, Curvatures& out, int band_rows = kImageBandRows);

/// Step 3: united multi-scale ridge pixels (before the convex test and thinning).
cv::Mat1b detect_ridges(const cv::Mat1f& surface_everywhere_mm, const cv::Mat1b& mask,
                        double mm_per_px, const GeometryParams& params, int band_rows = kImageBandRows);

/// Zhang–Suen thinning of a 0/255 mask, in place: one-pixel-wide 8-connected curves.
void thin(cv::Mat1b& mask);

/// Step 4a: ordered 8-connected chains of ridge pixels, each grown from its end points until
/// it stops growing; chains shorter than `min_length` pixels are dropped.
std::vector<std::vector<cv::Point>> link_ridge_segments(const cv::Mat1b& ridges, int min_length);

/// Step 4b: repeatedly joins the two closest chains (penalised end-point distance) that lie
/// in the same convex region (`region_labels`, 0 = none) while that distance is below
/// params.join_distance_px.
std::vector<std::vector<cv::Point>> join_segments(std::vector<std::vector<cv::Point>> segments,
                                                  const cv::Mat1i& region_labels,
                                                  const GeometryParams& params);

/// Steps 4c and 5: PCA frame, polynomial, endpoints, triplets, height, width and score of one
/// chain of ridge pixels.
Wrinkle describe_wrinkle(const std::vector<cv::Point>& chain, const GeometryResult& maps,
                         const cv::Mat1f& surface_everywhere_mm, const cv::Mat1b& mask,
                         double mm_per_px, const GeometryParams& params);

}  // namespace clothloop::geometry_detail
