// Synthetic meshes and an independent CPU ray caster for the render tests.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>

#include "clothloop/core/camera.h"
#include "clothloop/core/cloth_mesh.h"

namespace clothloop::test {

/// A rows × cols grid over [x0, x1] × [y0, y1] with node heights z = height(x, y).
inline ClothMesh grid_mesh(int rows, int cols, double x0, double x1, double y0, double y1,
                           const std::function<double(double, double)>& height) {
  ClothMesh mesh;
  mesh.rows = rows;
  mesh.cols = cols;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double x = x0 + (x1 - x0) * c / (cols - 1), y = y0 + (y1 - y0) * r / (rows - 1);
      mesh.positions.emplace_back(x, y, height(x, y));
    }
  mesh.faces = grid_faces(rows, cols);
  return mesh;
}

/// Appends `b` to `a` as a second, unconnected component (not a grid any more).
inline ClothMesh merged(ClothMesh a, const ClothMesh& b) {
  const int offset = int(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (auto f : b.faces) a.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  a.rows = a.cols = 0;
  return a;
}

/// Ray through the centre of pixel (u, v): origin and direction scaled so that its camera-frame
/// z component is 1 (then the ray parameter is the optical-axis depth).
struct Ray {
  Eigen::Vector3d origin, direction;
};
inline Ray pixel_ray(const Camera& camera, double u, double v) {
  return {camera.centre(), camera.camera_to_world.linear() * camera.point_in_camera(u, v, 1.0)};
}

/// Nearest hit of the ray with the mesh (Möller–Trumbore), as optical-axis depth.
inline std::optional<double> ray_cast(const ClothMesh& mesh, const Ray& ray) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d& a = mesh.positions[size_t(f[0])];
    const Eigen::Vector3d e1 = mesh.positions[size_t(f[1])] - a, e2 = mesh.positions[size_t(f[2])] - a;
    const Eigen::Vector3d p = ray.direction.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-15) continue;
    const Eigen::Vector3d s = ray.origin - a;
    const double b1 = s.dot(p) / det;
    if (b1 < 0 || b1 > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double b2 = ray.direction.dot(q) / det;
    if (b2 < 0 || b1 + b2 > 1) continue;
    const double t = e2.dot(q) / det;
    if (t > 0 && t < best) best = t;
  }
  if (!std::isfinite(best)) return std::nullopt;
  return best;
}

/// A camera `height` m above the origin, looking down and then tilted by `tilt_deg` about
/// the world axis `axis` through the point it looks at (a generic, non-axis-aligned pose).
inline Camera tilted_camera(double height, double tilt_deg, const Eigen::Vector3d& axis,
                            int width = 640, int height_px = 480) {
  Camera camera = Camera::looking_down(height, width, height_px);
  const Eigen::AngleAxisd rotation(tilt_deg * M_PI / 180.0, axis.normalized());
  camera.camera_to_world = Eigen::Isometry3d(rotation) * camera.camera_to_world;
  return camera;
}

}  // namespace clothloop::test
