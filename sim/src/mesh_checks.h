// Geometric checks of a cloth mesh, used by tests and diagnostics (not by the simulation).
#pragma once

#include <array>
#include <vector>

#include "clothloop/core/cloth_mesh.h"

namespace clothloop::sim_detail {

/// Every pair of triangles that share no vertex and intersect (touching counts), as face
/// indices {f, g} with f < g, sorted. A cloth that interpenetrates itself has such pairs; a
/// folded or crumpled cloth whose layers only lie on each other has none.
/// Broad phase: uniform grid over the triangles' bounding boxes (cell = median edge length);
/// narrow phase: Möller's (1997) plane-side rejection followed by exact edge–triangle tests
/// (two non-coplanar triangles intersect iff an edge of one meets the other); coplanar pairs
/// by 2-D edge crossings and containment. Deterministic; O(n) for a cloth of bounded density.
std::vector<std::array<int, 2>> self_intersections(const ClothMesh& mesh);

/// True if triangles (a0, a1, a2) and (b0, b1, b2) intersect (closed sets).
bool triangles_intersect(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                         const Eigen::Vector3d& b0, const Eigen::Vector3d& b1, const Eigen::Vector3d& b2);

}  // namespace clothloop::sim_detail
