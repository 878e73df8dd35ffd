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

namespace clothloop::sim_detail {

/// Spring constant (N/m) a link needs for the fabric's membrane stiffness, exact on a grid of
/// square cells (elsewhere an approximation): a uniaxial strain ε stretches the structural
/// links by ε and the cell diagonals by ε/2, so Y = k_structural + k_shear; a shear strain γ
/// stretches the diagonals by ±γ/2, so S = k_shear. Hence k_structural = Y − S, k_shear = S.
/// Bending links get 0: bending is the quadratic energy of bending.h.
double membrane_spring_constant(LinkKind kind, const FabricMaterial& fabric);

}  // namespace clothloop::sim_detail
