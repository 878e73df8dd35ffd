// In-plane shear of the cloth as an implicit force with the fabric's shear stiffness S (N/m), for
// the Bullet backend, whose own shear links are position-based distance constraints: with the
// structural links they kept every cell a rigid square, whatever S (docs/simulation.md "Shear
// as an implicit force").
//
// The springs are the shear links of cloth_links.h (both diagonals of every grid cell), each of
// spring constant k = S (cloth_links.h, membrane_spring_constant: a shear strain γ stretches the
// diagonals by ±γ/2, so two diagonals per cell store ½ S γ² per area), the same springs the
// mass-spring backend integrates. A spring s between nodes a and b, A_s x = x_a − x_b, stores
//   E_s(x) = ½ k (|A_s x| − L_s)² = min over |d| = L_s of ½ k |A_s x − d|²,
// so backward Euler, min over x' of |x' − y|²_M / (2 dt²) + Σ E_s(x'), with the prediction
// y = x + dt v, is solved by projective dynamics (Liu, Bargteil, O'Brien and Kavan 2013, "Fast
// simulation of mass-spring systems", §3–4; Bouaziz et al. 2014): a local step fixes each
// spring's d_s = L_s A_s y / |A_s y|, the global step solves the linear system with the constant
// matrix L = Σ_s A_sᵀ A_s (the graph Laplacian of the diagonals, the same for x, y and z):
//   (M + dt² k L) x' = M y + dt² k Σ_s A_sᵀ d_s,  i.e.  (M + dt² k L) v' = M v + dt f,
//   f = k Σ_s A_sᵀ (d_s − A_s x),
// factorised once per set of kinematic nodes, as the bending's M + dt² G Q (bending.h). One local
// and one global step per Bullet step. Two properties make one iteration enough here:
//  - a motion that keeps every diagonal's length (rigid motion; bending a flat cloth, which
//    changes the diagonals only to second order) passes unchanged: then d_s = A_s y, and v' = v;
//  - a rest state (v = 0) is where f = −∇E(x), the springs' exact force, balances the others,
//    whatever the number of iterations (no iteration count in the equilibrium, unlike
//    Bullet's kLST).
// What it does not remove: Bullet's structural links and the contact layer correct positions
// after this solve, so at rest they balance M (M + dt² k L)⁻¹ f, a smoothed f; next to held
// nodes and loaded edges the cloth shears more than S says at large steps (a patch under its
// own weight: 17–32 % at dt 1/240, within 5 % at 1/1920; docs/simulation.md "Shear as an
// implicit force").
//
// Damping: Rayleigh on the springs' stiffness along each link, −β k d̂ d̂ᵀ (v_a − v_b), which
// leaves rigid motion and bending alone. Implicit with the same constant matrix, one
// local–global step on the velocity the step starts with (zero at rest, as the bending's
// damping, bending.h): p_s = (I − d̂ d̂ᵀ) A_s v is the part of the relative velocity that does not
// change the link's length, and (M + dt β k L) v₁ = M v + dt β k Σ_s A_sᵀ p_s.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

#include "bending.h"
#include "cloth_links.h"

namespace clothloop::sim_detail {

/// The shear springs (LinkKind::kShear of `links`) with spring constant `stiffness` (N/m) each,
/// integrated as above. `masses` in kg, `rayleigh_beta` in s, `dt` in s.
class ImplicitShear {
 public:
  ImplicitShear(const std::vector<Link>& links, std::vector<double> masses, double stiffness,
                double rayleigh_beta, double dt);

  bool active() const { return stiffness_ > 0 && !springs_.empty(); }
  /// The damping solve: replaces the free velocities in `v` with v₁ (positions `x`).
  void damp(const std::vector<Eigen::Vector3d>& x, std::vector<Eigen::Vector3d>& v,
            const std::vector<double>& inverse_mass);
  /// The elastic solve: replaces the free velocities in `v` with v' (positions `x` at the start
  /// of the step; `v` what the step would move them with otherwise).
  void push(const std::vector<Eigen::Vector3d>& x, std::vector<Eigen::Vector3d>& v,
            const std::vector<double>& inverse_mass);

 private:
  struct Spring {
    int a, b;
    double rest;  // m
  };
  bool prepare(const std::vector<double>& inverse_mass);
  /// rhs_ = M v + scale · Σ_s A_sᵀ g_s.
  void fill_rhs(const std::vector<Eigen::Vector3d>& v, double scale);

  std::vector<Spring> springs_;
  Eigen::SparseMatrix<double> L_;  // Σ A_sᵀ A_s (dimensionless)
  std::vector<double> masses_;
  double stiffness_, beta_, dt_;
  std::vector<char> kinematic_;
  bool factorised_ = false;
  ImplicitSystem elastic_, damping_;  // weights dt² k and dt β k
  std::vector<Eigen::Vector3d> g_;    // Σ_s A_sᵀ g_s per node (m or m/s)
  std::vector<Eigen::Vector3d> rhs_;  // kg·m/s
};

}  // namespace clothloop::sim_detail
