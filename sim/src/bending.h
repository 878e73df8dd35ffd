// Bending of a nearly inextensible cloth as a quadratic energy with a physical flexural rigidity
// G (N·m). For isometric deformations, which a cloth's stiff stretch enforces, the second
// derivatives of the positions x(u, v) over the flat cloth's coordinates are the second
// fundamental form times the normal, so
//
//   E(x) = (G/2) ∫ (|x_uu|² + 2|x_uv|² + |x_vv|²) du dv = (G/2) ∫ (κ₁² + κ₂²) dA
//        = (G/2) Σ_coordinates xᵀ Q x,
//
// the energy of a Kirchhoff plate with Poisson's ratio 0 (woven fabrics show almost no
// anticlastic coupling), quadratic in x with a constant Q: the force −G Q x is linear, and can be
// integrated implicitly with one factorisation (the isometric bending idea of Bergou et al. 2006).
// Grid cloth: central second differences at the nodes and the cross difference at the cell
// centres, each weighted by the area it stands for; nodes on a free edge carry no curvature
// across it (the free edge holds no moment). Rigid motions store no energy.
//
// Other meshes: the vertex-based quadratic energy of Wardetzky, Bergou, Harmon, Zorin and
// Grinspun (2007), (G/2) Σ_i A_i |(Δx)_i|², Δ the cotangent Laplacian of the rest mesh, i.e.
// (G/2)∫(κ₁ + κ₂)² dA; it does not resist a saddle (κ₂ = −κ₁), which only the stretch stiffness
// then prevents. Boundary nodes on a straight stretch of boundary use the second difference
// along it; corners carry none.
//
// The internal damping is Rayleigh's −β G Q v.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <array>
#include <vector>

#include "clothloop/sim/cloth_state.h"

namespace clothloop::sim_detail {

/// Q (1/m²), n × n, symmetric positive semi-definite, acting on each coordinate alike, of a grid
/// of `rows` × `cols` nodes (node r·cols + c) with rest spacing dx (along a row), dy.
Eigen::SparseMatrix<double> grid_bending_matrix(int rows, int cols, double dx, double dy);

/// Q of any other triangle mesh (the cotangent energy above). `rest` are the flat cloth's node
/// positions; degenerate faces are skipped.
Eigen::SparseMatrix<double> bending_matrix(const std::vector<Eigen::Vector3d>& rest,
                                           const std::vector<std::array<int, 3>>& faces);

/// The bending matrix of a state: the grid form when it is a grid with a rest spacing.
Eigen::SparseMatrix<double> bending_matrix_of(const ClothState& state);

/// y = Q x for every coordinate.
void multiply(const Eigen::SparseMatrix<double>& Q, const std::vector<Eigen::Vector3d>& x,
              std::vector<Eigen::Vector3d>& y);

/// One backward-Euler matrix A = M + weight·K for a constant stiffness K (n × n, 1/m² or N/m per
/// coordinate, the same for x, y and z) and lumped masses M (kg): rows of kinematic nodes
/// (inverse mass 0: held or pinned) are the identity, so they keep their given velocity, and
/// their columns go to the right-hand side through `coupling`. Factorised once (sparse LDLᵀ)
/// and reused for every step with the same kinematic set; bending (below) and the Bullet
/// backend's shear (shear.h) both integrate through it.
struct ImplicitSystem {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  Eigen::SparseMatrix<double> coupling;  // weight·K, free rows, kinematic columns
  std::vector<Eigen::Vector3d> coupled_;  // scratch of solve()
  std::vector<Eigen::Vector4d> permuted_;  // x, y, z and a zero lane: whole SSE2 pairs

  bool factorise(const Eigen::SparseMatrix<double>& K, const std::vector<double>& masses,
                 const std::vector<char>& kinematic, double weight);
  /// Solves the three coordinates: A v' = rhs on the free rows (rhs in kg·m/s per node,
  /// overwritten), v' = v on the kinematic ones; writes the free nodes' v' into `v`.
  ///
  /// The factor is walked once for x, y and z together, where Eigen's solve walks it once per
  /// coordinate (the twelve walks a step were a fifth of its time, docs/performance.md "Session
  /// 14"), with the same floating-point operations in the same order as Eigen's
  /// SimplicialLDLT::solve of each coordinate, so the velocities are the same to the bit
  /// (tests/sim/bending_test.cpp). The walk keeps a node's coordinates in four lanes, the
  /// fourth zero, so each multiply-subtract is two two-lane vector operations doing each
  /// lane's scalar IEEE operations.
  void solve(std::vector<Eigen::Vector3d>& rhs, std::vector<Eigen::Vector3d>& v, const std::vector<char>& kinematic);
};

/// Whether `kinematic` (1 = inverse mass 0) still describes `inverse_mass`.
bool same_kinematic_set(const std::vector<char>& kinematic, const std::vector<double>& inverse_mass);

/// Backward Euler for bending and its Rayleigh damping alone, for a solver that integrates the
/// rest of the cloth itself (the Bullet backend), in two solves per step:
///   (M + dt β G Q) v₁ = M v                 (the damping, on the velocity the step starts with)
///   (M + dt² G Q) v' = M v₁ − dt G Q x      (the elastic force)
/// kinematic nodes (inverse mass 0: held by the gripper or pinned) keep their given velocity.
/// Each matrix is factorised once per set of kinematic nodes (sparse LDLᵀ).
///
/// Why two solves and not one (M + (dt² + dt β) G Q) v' = M v − dt G Q x: the links and the
/// contact layer act after this solve, as position corrections, so a rest state is where their
/// forces F_c balance what this solve makes of the bending force, M (M + s G Q)⁻¹ G Q x, not
/// G Q x. A bending mode of eigenvalue λ = G q / m is therefore capped at the stiffness m / s:
/// the mesh's sharpest modes (λ ∝ h⁻⁴) go soft, and a cloth hanging over a table's rim, where
/// the contact force is concentrated, kinks there, more so on finer meshes and larger steps
/// (docs/simulation.md "Drape": the flap of a strip over a rim reached 15.9 mm at 80 nodes,
/// 23.1 mm at dt/4). The damping acts on the start velocity, which is zero at rest, so only
/// s = dt² is left in the cap, not dt² + dt β (6 × larger for β = 0.02 s at dt = 1/240 s).
class ImplicitBending {
 public:
  ImplicitBending(Eigen::SparseMatrix<double> Q, std::vector<double> masses, double rigidity,
                  double rayleigh_beta, double dt);

  bool active() const { return rigidity_ > 0; }
  /// Replaces the free velocities in `v` with v' (positions `x` at the start of the step).
  void apply(const std::vector<Eigen::Vector3d>& x, std::vector<Eigen::Vector3d>& v,
             const std::vector<double>& inverse_mass) {
    damp(v, inverse_mass);
    push(x, v, inverse_mass);
  }
  /// The two solves of apply() one by one: the damping, v → v₁ ...
  void damp(std::vector<Eigen::Vector3d>& v, const std::vector<double>& inverse_mass);
  /// ... and the elastic force, v₁ → v'. A force known at the start of the step but not part
  /// of the start velocity (an applied force) belongs in between: the damping of a rest state
  /// must see zero, or it takes part of that force away (tests/sim/shear_test.cpp).
  void push(const std::vector<Eigen::Vector3d>& x, std::vector<Eigen::Vector3d>& v,
            const std::vector<double>& inverse_mass);

 private:
  bool prepare(const std::vector<double>& inverse_mass);

  Eigen::SparseMatrix<double> Q_;
  std::vector<double> masses_;
  double rigidity_, beta_, dt_;
  std::vector<char> kinematic_;  // the set the factorisations belong to
  bool factorised_ = false;
  ImplicitSystem elastic_, damping_;  // weights dt² G and dt β G
  std::vector<Eigen::Vector3d> qx_, rhs_;
};

}  // namespace clothloop::sim_detail
