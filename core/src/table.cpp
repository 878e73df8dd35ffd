#include "clothloop/core/table.h"

#include <algorithm>
#include <cmath>

namespace clothloop {

Table::Table(const TableParams& params)
    : half_size{params.size[0] / 2, params.size[1] / 2}, friction(params.friction) {
  X_WT.linear() = Eigen::AngleAxisd(params.tilt_deg * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

std::array<Eigen::Vector3d, 8> Table::corners_W() const {
  const double hx = half_size[0], hy = half_size[1];
  const double xs[4] = {-hx, hx, hx, -hx}, ys[4] = {-hy, -hy, hy, hy};
  std::array<Eigen::Vector3d, 8> corners;
  for (int i = 0; i < 4; ++i) {
    corners[size_t(i)] = X_WT * Eigen::Vector3d(xs[i], ys[i], 0.0);
    corners[size_t(i + 4)] = X_WT * Eigen::Vector3d(xs[i], ys[i], -depth);
  }
  return corners;
}

double Table::distance_inside(const Eigen::Vector3d& p_W, const Eigen::Vector3d& direction_W, double distance,
                              double margin) const {
  const Eigen::Vector3d p_T = X_WT.inverse() * p_W;
  const Eigen::Vector3d d_T = X_WT.linear().transpose() * direction_W;
  double allowed = distance;
  for (int axis = 0; axis < 2; ++axis) {
    const double half = half_size[size_t(axis)] - margin;
    if (d_T[axis] > 1e-12) allowed = std::min(allowed, (half - p_T[axis]) / d_T[axis]);
    if (d_T[axis] < -1e-12) allowed = std::min(allowed, (-half - p_T[axis]) / d_T[axis]);
  }
  return std::max(0.0, allowed);
}

}  // namespace clothloop
