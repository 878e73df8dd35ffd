// The distance constraints of a cloth (Provot 1995): structural, shear and bending links,
// shared by every backend so both simulate the same cloth.
#pragma once

#include <vector>

#include "clothloop/sim/cloth_state.h"

namespace clothloop::sim_detail {

// A link is the public SpringConstraint (clothloop/sim/cloth_state.h): a, b, rest length (m), kind.
using LinkKind = SpringKind;
using Link = SpringConstraint;

/// A state with explicit `constraints`: exactly those (loaded from a constraint file).
/// Grid cloth: structural links to the right and upper neighbours, both diagonals of each
/// cell (shear), and distance-2 links along rows and columns (bending); rest lengths from
/// `state.rest_spacing`, never from the current (possibly crumpled) positions.
/// Other meshes: every triangle edge (structural, rest = given length) and, across each
/// interior edge, the two opposite vertices (bending, rest = given distance).
std::vector<Link> cloth_links(const ClothState& state);

/// Node positions of the flat, unstretched cloth (grid: c·dx, r·dy, 0; other meshes: as given).
std::vector<Eigen::Vector3d> rest_positions(const ClothState& state);

}  // namespace clothloop::sim_detail
