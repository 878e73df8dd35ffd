// The table the cloth lies on, and gravity: the one place where the scene's table becomes a
// pose (docs/design.md "Frames"). Frame names follow Drake's monogram notation: X_WT is the
// pose of frame T in frame W, p_W a point in W.
//   W  world: z up, gravity along −z, the camera above the origin.
//   T  table: origin at the centre of the top face, z_T its outward (up) normal, x_T and y_T
//      along its sides. The top face is the plane z_T = 0; the box is
//      [−hx, hx] × [−hy, hy] × [−depth, 0] in T.
#pragma once

#include <Eigen/Geometry>
#include <array>

#include "clothloop/core/scene.h"

namespace clothloop {

/// Standard gravity (m/s²); the world's gravity is (0, 0, −kGravity), on both backends.
inline constexpr double kGravity = 9.81;

/// Gravity in the world frame (m/s²).
inline Eigen::Vector3d gravity_W() { return {0.0, 0.0, -kGravity}; }

/// Space a drag keeps between its end and the edge of the workspace (m): the planner's, on the
/// table as the camera sees it, and the executor's, on the table top itself.
inline constexpr double kWorkspaceMargin = 0.03;

/// A static box: its pose, top face and extents (metres).
struct Table {
  static constexpr double kDepth = 0.05;  ///< box depth below the top face (m), every backend and renderer

  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  ///< pose of the table frame in the world
  std::array<double, 2> half_size{0.6, 0.6};               ///< top face half extents along x_T, y_T (m)
  double depth = kDepth;                                   ///< box depth below the top face (m)
  double friction = 0.8;                                   ///< cloth–table Coulomb μ

  Table() = default;
  /// The scene's table: centred at the world origin, tilted by tilt_deg about world x.
  /// Implicit, so a TableParams serves wherever a Table is asked for.
  Table(const TableParams& params);  // NOLINT(google-explicit-constructor)

  /// The top face's unit normal in the world (pointing up, away from the box).
  Eigen::Vector3d normal_W() const { return X_WT.linear().col(2); }
  /// Offset of the top plane: it is {p_W : normal_W · p_W = top_offset_W()} (m).
  double top_offset_W() const { return normal_W().dot(X_WT.translation()); }

  /// The box's corners in the world: the top face's four (counter-clockwise seen from above),
  /// then the bottom face's four below them.
  std::array<Eigen::Vector3d, 8> corners_W() const;

  /// How far (m, at most `distance`) a point of the top face at p_W can move along the unit
  /// world direction `direction_W` (projected on the top face) and stay `margin` inside its
  /// edges; 0 if it is there already.
  double distance_inside(const Eigen::Vector3d& p_W, const Eigen::Vector3d& direction_W, double distance,
                         double margin = kWorkspaceMargin) const;
};

}  // namespace clothloop
