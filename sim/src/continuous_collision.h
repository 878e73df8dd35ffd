// Continuous collision tests for cloth primitives moving linearly over one step (Provot 1997,
// "Collision and self-collision handling in cloth model dedicated to design garments";
// Bridson, Fedkiw and Anderson 2002, §6.1). A triangle mesh that is free of self-intersection
// at the start of a step can only become self-intersecting through a vertex passing through a
// face or an edge passing through an edge; both happen at a time when the four points are
// coplanar, a root of a cubic in t. Each root is checked for actual contact.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>

namespace clothloop::sim_detail {

/// A point moving linearly over the step: x(t) = x0 + t (x1 − x0), t in [0, 1].
struct Motion {
  Eigen::Vector3d x0, x1;
  Eigen::Vector3d at(double t) const { return x0 + t * (x1 - x0); }
};

/// Where two primitives first pass through each other during the step.
struct Impact {
  double time = 0;  ///< t in (0, 1] of the step
  /// Weights of the four points (vertex–face: p, a, b, c; edge–edge: p, q, r, s) that give the
  /// relative position of the first primitive's touching point from the second's, Σ w_k x_k.
  std::array<double, 4> weights{};
  /// Unit normal at the time of impact, oriented so that the relative position lay along +normal
  /// before the impact: moving the first primitive along it undoes the crossing.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

/// Point p passing through triangle (a, b, c) during the step: at a time where the four points
/// are coplanar, the signed distance of p to the triangle's plane changes sign and p is within
/// `tolerance` (m) of the triangle. Grazing touches without a change of side, and pairs that stay
/// coplanar (a flat cloth), are not crossings.
std::optional<Impact> vertex_face_impact(const Motion& p, const Motion& a, const Motion& b, const Motion& c,
                                         double tolerance);

/// Edge (p, q) passing through edge (r, s) during the step: at a time where the four points are
/// coplanar, with a change of side, the segments are within `tolerance` (m).
std::optional<Impact> edge_edge_impact(const Motion& p, const Motion& q, const Motion& r, const Motion& s,
                                       double tolerance);

/// Closest points of segments (p, q) and (r, s) (Ericson, Real-Time Collision Detection,
/// §5.1.9): their parameters u on (p, q) and v on (r, s), each in [0, 1].
std::array<double, 2> closest_segment_parameters(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                                                 const Eigen::Vector3d& r, const Eigen::Vector3d& s);

/// Closest point of triangle (a, b, c) to p, as barycentric weights (Ericson, §5.1.5).
/// `inside` tells whether it is interior (not on an edge or a corner).
Eigen::Vector3d closest_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c, bool& inside);

}  // namespace clothloop::sim_detail
