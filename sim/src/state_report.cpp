#include "clothloop/sim/state_report.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "cloth_links.h"
#include "mesh_checks.h"

namespace clothloop {

StateReport inspect_state(const ClothState& state) {
  StateReport r;
  r.nodes = int(state.size());
  r.faces = int(state.mesh.faces.size());
  r.intersecting_triangle_pairs = int(sim_detail::self_intersections(state.mesh).size());
  const auto& x = state.mesh.positions;
  for (const sim_detail::Link& link : sim_detail::cloth_links(state)) {
    if (link.kind != SpringKind::kStructural || !(link.rest_length > 0)) continue;
    const double strain = ((x[size_t(link.a)] - x[size_t(link.b)]).norm() - link.rest_length) / link.rest_length;
    if (std::abs(strain) > r.max_strain) {
      r.max_strain = std::abs(strain);
      r.max_strain_signed = strain;
    }
    r.max_stretch = std::max(r.max_stretch, strain);
    r.max_compression = std::max(r.max_compression, -strain);
    r.stretched_links += strain > kReportedStrain;
    r.compressed_links += -strain > kReportedStrain;
  }
  double sum = 0;
  for (const auto& v : state.velocities) {
    const double speed = v.norm();
    r.max_speed = std::max(r.max_speed, speed);
    sum += speed;
  }
  r.mean_speed = state.velocities.empty() ? 0.0 : sum / double(state.velocities.size());
  return r;
}

double projected_area(const ClothState& s, double cell) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Eigen::Vector3d& p : s.mesh.positions) {
    x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y());
    x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
  }
  const int nx = int(std::ceil((x1 - x0) / cell)) + 1, ny = int(std::ceil((y1 - y0) / cell)) + 1;
  std::vector<char> covered(size_t(nx) * size_t(ny), 0);
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };
  for (const auto& f : s.mesh.faces) {
    Eigen::Vector2d a = s.mesh.positions[size_t(f[0])].head<2>(), b = s.mesh.positions[size_t(f[1])].head<2>(),
                    c = s.mesh.positions[size_t(f[2])].head<2>();
    if (cross(b - a, c - a) < 0) std::swap(b, c);  // counter-clockwise seen from above
    if (cross(b - a, c - a) <= 0) continue;        // edge-on: covers nothing
    const int i0 = std::max(0, int(std::floor((std::min({a.x(), b.x(), c.x()}) - x0) / cell - 0.5)));
    const int i1 = std::min(nx - 1, int(std::ceil((std::max({a.x(), b.x(), c.x()}) - x0) / cell - 0.5)));
    const int j0 = std::max(0, int(std::floor((std::min({a.y(), b.y(), c.y()}) - y0) / cell - 0.5)));
    const int j1 = std::min(ny - 1, int(std::ceil((std::max({a.y(), b.y(), c.y()}) - y0) / cell - 0.5)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d q(x0 + (i + 0.5) * cell, y0 + (j + 0.5) * cell);
        if (cross(b - a, q - a) >= 0 && cross(c - b, q - b) >= 0 && cross(a - c, q - c) >= 0)
          covered[size_t(j) * size_t(nx) + size_t(i)] = 1;
      }
  }
  return double(std::count(covered.begin(), covered.end(), 1)) * cell * cell;
}

}  // namespace clothloop
