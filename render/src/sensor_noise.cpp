#include "clothloop/render/sensor_noise.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "clothloop/core/errors.h"

namespace clothloop {

cv::Mat1f apply_sensor_noise(const cv::Mat1f& depth, SensorNoise noise, std::uint64_t seed,
                             const KinectNoise& kinect) {
  cv::Mat1f out = depth.clone();
  if (noise == SensorNoise::none || depth.empty()) return out;
  if (kinect.sigma_at_1m < 0 || kinect.quantisation < 0 || kinect.edge_band_px < 0 ||
      kinect.edge_dropout_probability < 0 || kinect.edge_dropout_probability > 1)
    throw std::invalid_argument("apply_sensor_noise: negative or out-of-range Kinect parameter");
  const int rows = depth.rows, cols = depth.cols;

  // 1. Discontinuities on the clean image: structured-light sensors lose the pattern where the
  // surface jumps (occlusion shadows, silhouettes), so those pixels read nothing.
  cv::Mat1b edge(rows, cols, uchar(0));
  const auto jump = [&](float z, float neighbour) {
    return !std::isfinite(neighbour) || std::abs(neighbour - z) > kinect.edge_jump;
  };
  for (int r = 0; r < rows; ++r) {
    const float* row = depth[r];
    const float* above = r > 0 ? depth[r - 1] : nullptr;
    const float* below = r + 1 < rows ? depth[r + 1] : nullptr;
    uchar* edge_row = edge[r];
    for (int c = 0; c < cols; ++c) {
      const float z = row[c];
      if (!std::isfinite(z)) continue;
      edge_row[c] = ((above && jump(z, above[c])) || (below && jump(z, below[c])) ||
                     (c > 0 && jump(z, row[c - 1])) || (c + 1 < cols && jump(z, row[c + 1])))
                        ? 255
                        : 0;
    }
  }
  // Widen the edge to a band of edge_band_px on each side (band 0 = no dropouts).
  cv::Mat1b band(rows, cols, uchar(0));
  if (kinect.edge_band_px > 0) {
    const int radius = kinect.edge_band_px - 1;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        if (!edge(r, c)) continue;
        for (int dr = -radius; dr <= radius; ++dr)
          for (int dc = -radius; dc <= radius; ++dc) {
            const int rr = r + dr, cc = c + dc;
            if (rr >= 0 && rr < rows && cc >= 0 && cc < cols) band(rr, cc) = 255;
          }
      }
  }

  // 2.–4. Noise, quantisation, dropouts. One generator, pixels in row-major order, a fixed
  // sequence of draws for a given input: the result depends only on the seed and the input.
  std::mt19937_64 generator(seed);
  std::normal_distribution<double> unit_normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double q = kinect.quantisation;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      if (!std::isfinite(depth(r, c))) continue;
      const double z = depth(r, c);
      const double sigma = kinect.sigma_at_1m * z * z;  // z in metres: σ(z) = σ₁ (z / 1 m)²
      double measured = z + sigma * unit_normal(generator);
      if (q > 0) measured = std::round(measured / q) * q;
      // The dropout draw is made only where it matters (in the band, probability < 1): still a
      // fixed sequence of draws for a given input, hence deterministic.
      const bool dropped = band(r, c) && (kinect.edge_dropout_probability >= 1.0 ||
                                          uniform(generator) < kinect.edge_dropout_probability);
      out(r, c) = (dropped || !(measured > 0)) ? NAN : float(measured);
    }
  return out;
}

}  // namespace clothloop
