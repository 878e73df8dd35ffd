// A global stretch solve for the cloth's structural links: the fast projection of Goldenthal,
// Harmon, Fattal, Bercovier and Grinspun (2007), "Efficient simulation of inextensible cloth",
// ACM SIGGRAPH, §4.
//
// Why: Gauss–Seidel distance projections (Bullet's position iterations, the contact layer's edge
// link rounds) fix one link at a time, so a length error travels one link per pass and a chain
// of N links hanging under gravity needs of the order of N² passes. A cloth hanging from a
// table's corner keeps a residual strain that grows with the mesh (5 / 13 / 30 / 62 % at
// 30² / 40² / 60² / 80² nodes, docs/simulation.md "Drape"). The fast projection solves all
// links at once: with C(x) the links' length errors and J = ∂C/∂x, each iteration is a Newton
// step towards C = 0 along the mass-weighted constraint gradients,
//   (J W Jᵀ) λ = C,   x ← x − W Jᵀ λ,   (W: the inverse masses, 0 for held nodes),
// so the whole chain moves in one solve. J W Jᵀ has the fixed sparsity of "links sharing a
// node": its ordering and symbolic factorisation are computed once, each iteration only
// refactorises numerically (Eigen's SimplicialLDLT).
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <vector>

#include "cloth_links.h"

namespace clothloop::sim_detail {

/// What a projection did.
struct ProjectionResult {
  int iterations = 0;          ///< linear solves
  double max_strain = 0;       ///< largest |length / rest − 1| at the end
};

class FastProjection {
 public:
  /// `links`: the constraints (the caller passes the structural links); `nodes`: node count.
  FastProjection(std::vector<Link> links, size_t nodes);

  /// Levenberg–Marquardt damping: A's diagonal is scaled by 1 + `damping` (0: Goldenthal's plain
  /// Newton step). Shorter, safer steps where contacts make the system nearly singular.
  void set_damping(double damping) { damping_ = damping; }

  /// Largest |length / rest − 1| over the links.
  double max_strain(const std::vector<Eigen::Vector3d>& x) const;

  /// Newton iterations of the fast projection until every link's strain is within `tolerance`
  /// (or `max_iterations` solves). Links already within `band` of their rest length keep their
  /// length (C = 0); the others are brought to the band's edge, so a link the backend stretches
  /// a little on purpose (a soft fabric on the mass-spring backend) is not shortened.
  /// `inverse_mass` 0 keeps a node fixed. Sets `moved[i]` = 1 for every node it moved.
  ProjectionResult project(std::vector<Eigen::Vector3d>& x, const std::vector<double>& inverse_mass,
                           double tolerance, double band, int max_iterations, std::vector<char>& moved);

  /// Until clear_pulleys: link `link` (an index into the constructor's links) wraps a rim and
  /// its length is measured over `point`, |x_a − p| + |p − x_b|, so the solve slides its ends
  /// round the rim as over a pulley instead of cutting through it (the rim contact would push
  /// the link back out and restore the strain).
  void set_pulley(size_t link, const Eigen::Vector3d& point);
  void clear_pulleys();

  /// One Newton step (assemble, refactorise, solve, line search); false if it could not
  /// reduce the summed squared strain (positions unchanged then).
  /// `freedom` (optional, per node): the projector onto the directions the node may move in
  /// (identity: free; zero: fixed; I − n nᵀ: sliding on a contact of normal n). The solve then
  /// moves the cloth along its contacts instead of into them (W_k = w_k P_k in J W Jᵀ).
  bool iterate(std::vector<Eigen::Vector3d>& x, const std::vector<double>& inverse_mass, double band,
               std::vector<char>& moved, const std::vector<Eigen::Matrix3d>* freedom = nullptr);

 private:
  /// w_k ∇_k C_i · P_k ∇_k C_j goes into A's stored value `value` for every pair of links i, j
  /// (i ≥ j, the lower triangle) meeting at node k; gi, gj index gradient_.
  struct Term {
    int value, node, gi, gj;
  };
  /// gradient_[2 i] = ∇_a C_i, gradient_[2 i + 1] = ∇_b C_i.
  int gradient_index(int link, size_t node) const;
  double path_length(size_t link, const std::vector<Eigen::Vector3d>& x, bool gradients);
  void build_pattern(size_t nodes);
  void assemble(const std::vector<double>& inverse_mass, const std::vector<Eigen::Matrix3d>* freedom);
  double squared_strain(const std::vector<Eigen::Vector3d>& x);
  /// x += s Δx with s = 1, 1/2, 1/4, … (kHalvings tries) until the summed squared strain decreases;
  /// false (x unchanged) if none does.
  bool take_step(std::vector<Eigen::Vector3d>& x, std::vector<char>& moved);
  static constexpr int kHalvings = 4;
  /// A link whose ends' freedom leaves it less than this fraction of its free weight w_a + w_b
  /// along itself counts as locked.
  static constexpr double kLocked = 0.01;
  double damping_ = 0;

  std::vector<Link> links_;
  std::vector<int> node_start_, node_links_;  // links at each node (CSR)
  std::vector<Term> terms_;
  std::vector<int> diagonal_;                 // stored value of A(i, i)
  Eigen::SparseMatrix<double> A_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver_;
  // scratch
  std::vector<Eigen::Vector3d> gradient_;     // per link end
  std::vector<Eigen::Vector3d> pulley_;       // per link
  std::vector<char> has_pulley_;
  std::vector<Eigen::Vector3d> dx_;           // per node
  std::vector<Eigen::Vector3d> start_;        // positions before the step
  Eigen::VectorXd error_, lambda_;
};

}  // namespace clothloop::sim_detail
