// Depth sensor model applied to a clean rendered depth image (metres, NaN = no reading).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "clothloop/core/scene.h"  // SensorNoise and its names

namespace clothloop {

/// Parameters of the Kinect-like model. Defaults follow the axial noise of Kinect v1
/// (Khoshelham & Elberink 2012, Nguyen et al. 2012: σ grows with the square of depth).
struct KinectNoise {
  double sigma_at_1m = 0.0015;   ///< m: Gaussian σ at 1 m; σ(z) = sigma_at_1m · (z / 1 m)²
  double quantisation = 0.001;   ///< m: readings are rounded to multiples of this (0 = off)
  double edge_jump = 0.01;       ///< m: a 4-neighbour depth difference above this is an edge
  int edge_band_px = 1;          ///< pixels on each side of an edge that drop out (≥ 0)
  double edge_dropout_probability = 1.0;  ///< chance that a pixel in the band reads NaN
};

/// Returns a noisy copy of `depth` (m, NaN = none). Steps, in order: find depth
/// discontinuities on the clean image (jumps above edge_jump, or a reading next to no
/// reading), add N(0, σ(z)²) per pixel, quantise, drop the pixels near discontinuities.
/// Deterministic: the same input, model and seed give the same output (std::mt19937_64).
cv::Mat1f apply_sensor_noise(const cv::Mat1f& depth, SensorNoise noise, std::uint64_t seed,
                             const KinectNoise& kinect = {});

}  // namespace clothloop
