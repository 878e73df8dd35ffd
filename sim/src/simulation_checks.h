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

/// Throws SimulationError if the cloth has fallen off the table: no node is held and every node
/// lies deeper below the table's top plane (normal `up`, through the world origin) than the
/// table's box (`depth`, m). There is no floor, so such a cloth would fall for ever; the check
/// ends an action that threw the cloth away (e.g. a strong force-mode push) at once instead of
/// simulating the fall until the settle time runs out.
void check_on_table(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& inverse_mass,
                    const Eigen::Vector3d& up, double depth, double time);

/// Nodes faster than this (m/s) mean the simulation has blown up: three times the gripper's
/// fastest motion (gripper.speed ≤ 10 m/s); a crumple's highest drop (2 m) lands at 6.3 m/s.
/// A 100 N force-mode push of the default cloth moves the pushed nodes at 31 m/s in its first
/// step (and tears the cloth in its third); before this check the crossing guard spent 45 s
/// of CPU on those two steps.
inline constexpr double kBlownUpSpeed = 30.0;

/// Throws SimulationError if a node moved faster than kBlownUpSpeed over the step of `dt` (s)
/// from `x_start` to `x`.
void check_speed(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start, double dt,
                 double time);

/// The checks a backend runs on its solver's result before the contact layer sees it
/// (check_finite, check_strain, check_speed, check_on_table): a blown-up or falling cloth stops
/// there, not after the contact layer's broad phases have covered positions metres apart.
struct StepCheck {
  const std::vector<Link>& links;
  const std::vector<double>& inverse_mass;  ///< 0 = held
  Eigen::Vector3d up;                       ///< the table top's normal (world)
  double table_depth;                       ///< m: the table box below its top
  double dt;                                ///< s: the step
};
void check_before_contact(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start,
                          const StepCheck& check, double time);

/// Median structural rest length (m): the cell size of the self-collision hash.
double typical_edge_length(const ClothState& state, const std::vector<Link>& links);

}  // namespace clothloop::sim_detail
