#include "simulation_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "clothloop/core/errors.h"

namespace clothloop::sim_detail {

void check_finite(const std::vector<Eigen::Vector3d>& x, double time) {
  for (size_t i = 0; i < x.size(); ++i)
    if (!x[i].allFinite())
      throw SimulationError("the simulation blew up at t = " + std::to_string(time) +
                            " s: node " + std::to_string(i) + " has a non-finite position");
}

void check_strain(const std::vector<Eigen::Vector3d>& x, const std::vector<Link>& links, double time) {
  for (const Link& link : links) {
    if (link.kind != LinkKind::kStructural || link.rest_length <= 0) continue;
    const double length = (x[size_t(link.a)] - x[size_t(link.b)]).norm();
    if (length > kBlownUpStretch * link.rest_length)
      throw SimulationError("the simulation blew up at t = " + std::to_string(time) + " s: link " +
                            std::to_string(link.a) + "-" + std::to_string(link.b) + " is stretched " +
                            std::to_string(int(std::lround(100 * (length / link.rest_length - 1)))) + " %");
  }
}

void check_on_table(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& inverse_mass,
                    const Eigen::Vector3d& up, double depth, double time) {
  double highest = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < x.size(); ++i) {
    if (inverse_mass[i] == 0) return;  // held by the gripper: not falling
    highest = std::max(highest, up.dot(x[i]));
  }
  if (x.empty() || highest >= -depth) return;
  throw SimulationError("the cloth fell off the table at t = " + std::to_string(time) + " s: its highest node is " +
                        std::to_string(int(std::lround(-1000 * highest))) + " mm below the table top");
}

void check_speed(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start, double dt,
                 double time) {
  const double limit = kBlownUpSpeed * dt;
  for (size_t i = 0; i < x.size(); ++i) {
    const double moved = (x[i] - x_start[i]).norm();
    if (moved > limit)
      throw SimulationError("the simulation blew up at t = " + std::to_string(time) + " s: node " + std::to_string(i) +
                            " moves at " + std::to_string(int(std::lround(moved / dt))) + " m/s (limit " +
                            std::to_string(int(kBlownUpSpeed)) + " m/s)");
  }
}

void check_before_contact(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start,
                          const StepCheck& check, double time) {
  check_finite(x, time);
  check_strain(x, check.links, time);
  check_speed(x, x_start, check.dt, time);
  check_on_table(x, check.inverse_mass, check.up, check.table_depth, time);
}

void mark_overstretched(const std::vector<Eigen::Vector3d>& x, const std::vector<Link>& links, double stretch,
                        std::vector<char>& marked) {
  marked.assign(x.size(), 0);
  for (const Link& link : links) {
    if (link.kind != LinkKind::kStructural) continue;
    const double limit = stretch * link.rest_length;
    if ((x[size_t(link.a)] - x[size_t(link.b)]).squaredNorm() > limit * limit) marked[size_t(link.a)] = marked[size_t(link.b)] = 1;
  }
}

double typical_edge_length(const ClothState& state, const std::vector<Link>& links) {
  std::vector<double> lengths;
  for (const Link& link : links)
    if (link.kind == LinkKind::kStructural) lengths.push_back(link.rest_length);
  if (lengths.empty()) return std::max(0.01, 2 * state.rest_spacing[0]);
  std::nth_element(lengths.begin(), lengths.begin() + long(lengths.size() / 2), lengths.end());
  return std::max(lengths[lengths.size() / 2], 1e-4);
}

}  // namespace clothloop::sim_detail
