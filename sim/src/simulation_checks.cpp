#include "simulation_checks.h"

#include <algorithm>
#include <cmath>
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
