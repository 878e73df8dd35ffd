// Synthetic depth images with known truth for the perception tests: a height field
// z = f(x, y) over the world table (z = 0) seen by a Camera, made by ray casting each pixel.
#pragma once

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <opencv2/core.hpp>

#include "clothloop/core/camera.h"

namespace clothloop::test {

/// Height (m) of the surface above the world point (x, y); 0 = table.
using HeightField = std::function<double(double x, double y)>;

/// Depth (m along the optical axis) of the surface z = f(x, y) seen through each pixel of
/// `camera`: solves camera.point_in_world(u, v, t).z = f(x, y) for t by fixed-point iteration
/// (exact for the flat parts in one step), falling back to bisection where that does not
/// converge (at steps such as the cloth's edge). `max_height` bounds f (m).
inline cv::Mat1f render_depth(const Camera& camera, const HeightField& f, double max_height = 0.1) {
  cv::Mat1f depth(camera.height, camera.width);
  const Eigen::Vector3d origin = camera.centre();
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3d ray = camera.point_in_world(u, v, 1.0) - origin;  // t = 1 step
      if (ray.z() >= 0) {
        depth(v, u) = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      const auto gap = [&](double t) {  // > 0 above the surface
        const Eigen::Vector3d p = origin + t * ray;
        return p.z() - f(p.x(), p.y());
      };
      const double t_table = -origin.z() / ray.z();
      double t = t_table;
      bool converged = false;
      for (int i = 0; i < 50 && !converged; ++i) {
        // o_z + t·r_z = f(p(t))  =>  t = (f(p(t)) − o_z) / r_z
        const Eigen::Vector3d p = origin + t * ray;
        const double next = (f(p.x(), p.y()) - origin.z()) / ray.z();
        converged = std::abs(next - t) < 1e-12;
        t = next;
      }
      if (!converged || std::abs(gap(t)) > 1e-9) {
        double lo = (origin.z() - max_height) / -ray.z(), hi = t_table;  // gap(lo) ≥ 0 ≥ gap(hi)
        for (int i = 0; i < 80; ++i) {
          const double mid = 0.5 * (lo + hi);
          (gap(mid) > 0 ? lo : hi) = mid;
        }
        t = 0.5 * (lo + hi);
      }
      depth(v, u) = float(t);
    }
  return depth;
}

/// A rectangular cloth of `thickness` (m) over [x0, x1] × [y0, y1] plus `extra(x, y)` on it.
inline HeightField cloth(double x0, double x1, double y0, double y1, double thickness,
                         HeightField extra = nullptr) {
  return [=](double x, double y) {
    if (x < x0 || x > x1 || y < y0 || y > y1) return 0.0;
    return thickness + (extra ? extra(x, y) : 0.0);
  };
}

/// A straight Gaussian ridge of `amplitude` (m) and width `sigma` (m) along the line through
/// (px, py) with direction angle `angle` (rad, from world +x towards +y).
inline HeightField ridge(double amplitude, double sigma, double px, double py, double angle) {
  return [=](double x, double y) {
    const double distance = -(x - px) * std::sin(angle) + (y - py) * std::cos(angle);
    return amplitude * std::exp(-distance * distance / (2 * sigma * sigma));
  };
}

inline HeightField sum(HeightField a, HeightField b) {
  return [=](double x, double y) { return a(x, y) + b(x, y); };
}

/// The default test camera: 1 m above the table centre looking down, 640×480, f = 525.
inline Camera test_camera() { return Camera::looking_down(1.0); }

}  // namespace clothloop::test
