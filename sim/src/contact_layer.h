// clothloop's contact layer: Coulomb table friction and cloth self-collision, applied after
// each solver step (Bridson, Fedkiw and Anderson 2002, "Robust treatment of collisions,
// contact and friction for cloth animation", §§6–7).
//
// Why it exists: Bullet's classic soft-body path removes a fraction of the slip per solver
// iteration instead of applying Coulomb's law, and it skips collisions of a body with itself
// (docs/simulation.md has the measurements). Both backends share this layer, so the table
// and the cloth layers behave identically whatever integrates the cloth.
//
// Self-collision (docs/contact.md), in each step after the solver:
//  1. proximity: node–face and edge–edge pairs closer than the layer distance h at the start
//     of the step (or predicted to come closer by its end) are pushed apart along the
//     start-of-step separation, with cloth–cloth Coulomb friction (Bridson §7.1–7.2), at most
//     `max_push` deeper than they started so pressed layers relax without popping; these
//     passes alternate with passes over the cloth's links (set_links), so contact and links
//     agree when the step ends;
//  2. continuous collision detection of the step's straight-line motion, vertex–face and
//     edge–edge, by the roots of the cubic coplanarity condition (Provot 1997, Bridson §6);
//     each crossing is undone by an inelastic position projection along the collision normal;
//  3. safety valve: a response that stretches a link beyond 1.5× its rest length is fighting
//     the cloth (a gripper pull, a tangle): it is undone and the pair released;
//  4. fail-safe: collisions left after `ccd_iterations` passes are merged into impact zones
//     that move as one (rigid translation, Provot 1997 / Bridson §7.4);
//  5. tangle release: a pair colliding in 5 consecutive steps is tangled already and is
//     ignored for 120 steps, so the links can pull it back.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

namespace clothloop::sim_detail {

struct ContactParams {
  bool table_contact = true;                 ///< false: the backend handles the table itself
  double node_radius = 0.001;                ///< m: node centres rest this far above the table
  double table_friction = 0.8;               ///< cloth–table μ
  Eigen::Matrix3d table_to_world = Eigen::Matrix3d::Identity();  ///< table tilt
  std::array<double, 2> table_half_size{0.6, 0.6};               ///< m, in the table frame
  bool self_collision = true;
  double layer_distance = 0.002;             ///< m: h, the rest distance of two cloth layers
  double cloth_friction = 0.5;               ///< cloth–cloth μ
  int self_iterations = 4;                   ///< proximity passes per step (each followed by a link pass)
  double max_push = 0.0005;                  ///< m: largest proximity separation per step (0.12 m/s at 240 Hz)
  int ccd_iterations = 6;                    ///< collision passes before impact zones take over
};

/// A distance constraint of the cloth (Provot 1995), as the backend's link solver sees it.
struct LinkConstraint {
  int a = 0, b = 0;
  double rest_length = 0.0;  ///< m
  double stiffness = 1.0;    ///< in (0, 1]: fraction of the violation one projection removes
};

/// Node positions at the start and end of a step, velocities, inverse masses (0 = held).
struct ParticleView {
  std::vector<Eigen::Vector3d>& x;
  const std::vector<Eigen::Vector3d>& x_start;
  std::vector<Eigen::Vector3d>& v;
  const std::vector<double>& inverse_mass;
};

/// Counters of the last apply(), for diagnostics and tests.
struct ContactStats {
  int proximity_corrections = 0;  ///< proximity projections applied (all passes)
  int collisions = 0;             ///< CCD collisions undone (all passes)
  int impact_zone_rounds = 0;     ///< fail-safe rounds (0: the CCD passes sufficed)
  int impact_zone_nodes = 0;      ///< nodes moved rigidly by the fail-safe
  int unresolved = 0;             ///< collisions still present after the fail-safe (should be 0)
  int released_pairs = 0;         ///< pairs currently released as tangled
};

class ContactLayer {
 public:
  /// `faces`: the cloth's triangles; `rest_positions`: the nodes in the flat (rest) cloth;
  /// `cell_size`: the typical edge length (m), the spatial hash's cell.
  ContactLayer(std::vector<std::array<int, 3>> faces, std::vector<Eigen::Vector3d> rest_positions,
               double cell_size, ContactParams params);

  /// Corrects end-of-step positions and velocities. `velocity_scale` relates the backend's
  /// velocity to the step displacement: v = scale · (x − x_start) / dt (Bullet: 1 − kDP).
  void apply(ParticleView particles, double dt, double velocity_scale);

  /// The cloth's links; with them, the self-collision passes alternate with link passes
  /// (Bullet backend: the same links its solver projects). Without, contact passes only.
  void set_links(std::vector<LinkConstraint> links);

  const ContactParams& params() const { return params_; }
  const ContactStats& last_stats() const { return stats_; }

 private:
  struct NodeFace {
    int node, face;
  };
  struct EdgeEdge {
    int edge_a, edge_b;
  };
  bool candidates_stale(const ParticleView& p) const;
  void find_candidate_pairs(const ParticleView& p);
  void build_proximity(const ParticleView& p);
  void resolve_proximity(ParticleView& p);
  void solve_links(ParticleView& p);
  /// One CCD pass over the candidates; `respond`: undo each collision found, else only
  /// collect the nodes of colliding pairs in `colliding_`. Returns the number found.
  int detect_collisions(ParticleView& p, bool respond);
  void impact_zones(ParticleView& p);
  bool is_released(std::uint64_t key) const;
  void mark_overstretched(const ParticleView& p);
  bool any_overstretched(const int* nodes) const;
  void release_overstretched(ParticleView& p);
  std::array<int, 4> pair_nodes(std::uint64_t key) const;
  void update_tangles();
  void resolve_table_contact(ParticleView& p, double dt);
  /// Mass-weighted projection making Σ coefficient_k · x_k · direction ≥ target.
  /// `friction`: also limit the pair's tangential slip (cloth–cloth Coulomb friction).
  /// Returns false if the correction was capped or impossible (nothing can move).
  bool project(ParticleView& p, const int* nodes, const double* coefficients, int count,
               const Eigen::Vector3d& direction, double target, bool friction);

  std::vector<std::array<int, 3>> faces_;
  std::vector<std::array<int, 2>> edges_;  // unique triangle edges, (low, high), sorted
  std::vector<Eigen::Vector3d> rest_;
  std::vector<LinkConstraint> links_;
  double cell_size_;
  ContactParams params_;
  ContactStats stats_;
  // scratch reused across steps
  std::vector<Eigen::AlignedBox3d> boxes_;
  std::vector<std::array<long, 6>> ranges_;  // hash cell range of each box
  std::vector<size_t> bucket_start_, bucket_fill_;
  std::vector<int> bucket_items_, seen_;
  std::vector<NodeFace> node_faces_;  // candidates, valid while nodes stay near list_positions_
  std::vector<Eigen::Vector3d> list_positions_;
  double list_slack_ = 0.0;
  std::vector<EdgeEdge> edge_edges_;
  /// A proximity constraint Σ coefficients_k · x_k · direction ≥ target (node–face: node,
  /// then the face's vertices with −barycentric weights; edge–edge: −(1−s), −s, 1−u, u).
  struct Constraint {
    std::array<int, 4> nodes;
    std::array<double, 4> coefficients;
    Eigen::Vector3d direction;
    double target;
  };
  std::vector<Constraint> proximity_;
  std::vector<Eigen::Vector3d> before_collisions_;
  std::vector<double> weight_, sweep_;  // inverse masses in the self-collision passes
  std::vector<char> touched_, on_table_, held_, dirty_, dirty_next_, in_zone_, active_, overstretched_;
  std::vector<int> colliding_, zone_parent_;
  // pair keys (node << 32 | face; 1 << 63 | edge << 32 | edge), sorted
  std::vector<std::uint64_t> collided_now_;
  std::vector<std::pair<std::uint64_t, int>> collision_streak_;  // key, consecutive steps
  std::vector<std::pair<std::uint64_t, int>> released_;          // key, steps left
};

}  // namespace clothloop::sim_detail
