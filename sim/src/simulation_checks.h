// Checks every backend runs while stepping, so a blown-up simulation stops with a clear error.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "cloth_links.h"

namespace clothloop::sim_detail {

/// Links longer than this many times their rest length mean the simulation has blown up.
inline constexpr double kBlownUpStretch = 3.0;

/// Throws SimulationError naming the node and the time if a position is not finite.
void check_finite(const std::vector<Eigen::Vector3d>& x, double time);

/// Structural links stretched beyond this many rest lengths release their nodes from
/// self-collision for the step (see ParticleView::exempt).
inline constexpr double kSelfCollisionReleaseStretch = 1.5;

/// Sets `marked[i]` = 1 for the nodes of structural links longer than `stretch` rest lengths.
void mark_overstretched(const std::vector<Eigen::Vector3d>& x, const std::vector<Link>& links, double stretch,
                        std::vector<char>& marked);

/// Throws SimulationError if a structural link is stretched beyond kBlownUpStretch.
void check_strain(const std::vector<Eigen::Vector3d>& x, const std::vector<Link>& links, double time);

/// Median structural rest length (m): the cell size of the self-collision hash.
double typical_edge_length(const ClothState& state, const std::vector<Link>& links);

}  // namespace clothloop::sim_detail
