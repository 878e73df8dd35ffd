// clothloop's contact layer: Coulomb table friction and cloth self-collision, applied after
// each solver step at the velocity level (Bridson, Fedkiw and Anderson 2002, "Robust
// treatment of collisions, contact and friction for cloth animation", §§6–7).
//
// Why it exists: Bullet's classic soft-body path removes a fraction of the slip per solver
// iteration instead of applying Coulomb's law, and it skips collisions of a body with itself
// (docs/simulation.md has the measurements). Both backends share this layer, so the table
// and the cloth layers behave identically whatever integrates the cloth.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <unordered_map>
#include <vector>

#include "cloth_links.h"
#include "crossing_guard.h"
#include "fast_projection.h"
#include "parallel.h"
#include "spatial_hash.h"

namespace clothloop::sim_detail {

struct ContactParams {
  bool table_contact = true;                 ///< false: the backend handles the table itself
  double node_radius = 0.001;                ///< m: node centres rest this far above the table
  double table_friction = 0.8;               ///< cloth–table μ
  Eigen::Matrix3d table_to_world = Eigen::Matrix3d::Identity();  ///< table tilt
  std::array<double, 2> table_half_size{0.6, 0.6};               ///< m, in the table frame
  double table_thickness = 0.05;             ///< m: the table is a box this deep below its top
  bool self_collision = true;
  double layer_distance = 0.002;             ///< m: closest allowed node–triangle distance
  double cloth_friction = 0.5;               ///< cloth–cloth μ
  int self_iterations = 2;                   ///< passes over the candidate pairs per step
  /// Closest approach (as a fraction of the layer distance) that the crossing guard counts as
  /// touching when it looks for pairs passing through each other (crossing_guard.h).
  bool crossing_guard = true;                ///< the continuous check after the passes
  double guard_tolerance = 0.05;
  /// How far apart (fraction of the layer distance) the guard leaves a pair it pushes apart; the
  /// passes of the next step restore the full layer distance. Small keeps its broad phase tight.
  double guard_separation = 0.25;
  /// Self-contact corrections only take velocity away, never add it (inelastic contact, see
  /// ContactLayer::apply); false: the velocity follows the whole corrected displacement.
  bool inelastic_self_contact = false;
  /// With the crossing guard on, the passes keep every pair on its side of the start of the step,
  /// neighbours in the flat cloth and tangled pairs too: the guard forbids the crossing anyway,
  /// and a pass that pushes a node on through a face only makes the guard push it back
  /// (docs/contact.md "Nodes that keep moving at rest"). false: the rule before session contact8.
  bool sides_from_guard = true;
  /// The guard's impacts carry Coulomb friction at `cloth_friction` (CrossingGuard::push_apart):
  /// the pair's sliding over the step is shortened by up to μ × the normal correction.
  bool guard_friction = false;
  /// A node lying on the table keeps its share of a self-contact correction that pushes it into
  /// the table along the table's plane (it slides, against the table's friction with the load
  /// of the layers on it), so the passes exert no net horizontal force on the cloth
  /// (ContactLayer::resolve_self_collisions). false: the rule before, the node does not move at
  /// all and the table takes the correction's horizontal reaction with no friction limit.
  bool table_support_slides = true;
  /// Friction on the table's top limits the slide of a node with a squeezed structural link
  /// (shorter than 1 − kSqueezedStrain of its rest length at the start of the step) by μ × the
  /// normal impulse of the motion the step predicted before the backend's link solve
  /// (ParticleView::x_predicted), not of the motion after it. Away from the edges a link pushes
  /// a node lying on the top into the table only in compression (its other end is above). The
  /// push of a link near its length is the load it carries (a tent's flank carries its weight to
  /// the foot), but that of a squeezed one is mostly its old strain undone in one step, whatever
  /// force that takes: with it as load, friction pinned squeezed links (15-25 % at rest) and fed
  /// a standing fold that rose and collapsed for seconds (docs/contact.md "Compressed links on
  /// the table"). false: the load of the whole step for every node (the rule before session 19).
  bool table_load_without_links = true;
  /// The stretch solve after the self-collision passes (ContactLayer::apply): while a structural
  /// link is strained by more than `contact_stretch_tolerance`, up to this many fast-projection
  /// solves with every node in contact sliding along its contacts; 0: off.
  int contact_stretch_iterations = 0;
  double contact_stretch_tolerance = 0.05;
  /// m: the smallest growth of the boxes of the broad phases kept across steps (the passes'
  /// node–face pairs and the crossing guard's). It sets how often they run, never what the
  /// step does: each step takes exactly its pairs from them, in the order of their ids.
  double broad_phase_margin = 0.001;
};

/// Node positions at the start and end of a step, velocities, inverse masses (0 = held).
struct ParticleView {
  std::vector<Eigen::Vector3d>& x;
  const std::vector<Eigen::Vector3d>& x_start;
  std::vector<Eigen::Vector3d>& v;
  const std::vector<double>& inverse_mass;
  /// Nodes exempt from self-collision this step (1 = exempt), or null: a node whose links are
  /// torn far beyond their rest length is being pulled through a tangle, and letting it pass
  /// is the lesser evil than tearing the cloth apart.
  const std::vector<char>* exempt = nullptr;
  /// Positions before the backend's position solve of its links (x_start + dt v + dt² g, the
  /// forces of the step included), or null. With them, the table's friction on a node lying on
  /// the top takes its normal load from this motion, not from the links' correction
  /// (ContactParams::table_load_without_links).
  const std::vector<Eigen::Vector3d>* x_predicted = nullptr;
};

/// Link passes alternated with the table contact while the cloth is at the table's edge
/// (ContactLayer::set_table_link_rounds). 10 keeps a cloth draped over an edge below 10 %
/// strain and lets a drag pull it back up without tearing (tests/sim/table_edge_test.cpp);
/// with 4, 15 % strain was left and part of the cloth stayed hanging.
constexpr int kEdgeLinkRounds = 10;

/// The stretch solve after the edge link rounds (ContactLayer::set_stretch_projection): while
/// a structural link at the edge is strained by more than kStretchTolerance, up to
/// kStretchIterations fast-projection solves (fast_projection.h), each followed by the table
/// and rim contact, bring the overstretched links back to within kStretchBand.
constexpr double kStretchTolerance = 0.01;
constexpr double kStretchBand = 0.002;
constexpr int kStretchIterations = 4;
/// Levenberg–Marquardt damping of the solves (FastProjection::set_damping). The plain Newton
/// step stalled at the table's corners, where the contacts leave the system nearly singular and
/// the line search rejected the whole step (40² cotton drape: 15–17 % strain left); damping
/// 0.01 left 10.5 %, 0.1 8.7 %, 1 8.4 %.
constexpr double kStretchDamping = 1.0;

/// What the contact layer's stretch solve did so far (for tests and measurements).
struct StretchStats {
  long steps = 0;       ///< steps in which it ran
  long iterations = 0;  ///< linear solves, summed
};

/// The stages of a step as the contact layer sees them, for measurements
/// (ContactLayer::set_stage_observer): the backend's solver result, after the table contact
/// (with the edge link rounds and the stretch solve), after the self-collision passes (and the
/// last table pass), after the crossing guard.
enum class ContactStage { solver, table, self_passes, guard };
using StageObserver = std::function<void(ContactStage, const std::vector<Eigen::Vector3d>& x)>;

/// What the self-collision passes did so far (for measurements).
struct SelfContactStats {
  long pairs = 0;            ///< candidate node–face pairs, summed over steps
  long broad_phases = 0;     ///< times the pairs kept across steps were found again
  long kept_pairs = 0;       ///< pairs kept across steps, summed over steps
  long corrections = 0;      ///< violations corrected, summed over passes
  long crossings_undone = 0;  ///< of them, crossings of a face undone
  long tangled = 0;          ///< of them, pairs counted as tangled
  /// Σ m Δx of the corrections (kg·m), summed over passes: the momentum they gave the cloth
  /// times dt. Internal forces: zero but for what the table took (along its normal).
  Eigen::Vector3d momentum_dt = Eigen::Vector3d::Zero();
};

class ContactLayer;

/// The contact layer of a scene's cloth, as both backends use it: table box with the scene's
/// friction and tilt, self-collision at the cloth's thickness, edge link rounds over `links`.
/// `table_contact` false leaves the table to the backend.
std::unique_ptr<ContactLayer> make_contact_layer(const Scene& scene, const ClothState& initial,
                                                 const std::vector<Link>& links, bool table_contact);

class ContactLayer {
 public:
  /// `rest_positions`: the nodes in the flat (rest) cloth, to tell neighbours apart;
  /// `cell_size`: the typical edge length (m).
  ContactLayer(std::vector<std::array<int, 3>> faces, std::vector<Eigen::Vector3d> rest_positions,
               double cell_size, ContactParams params);

  /// Corrects end-of-step positions and velocities. `velocity_scale` relates the backend's
  /// velocity to the step displacement: v = scale · (x − x_start) / dt (Bullet: 1 − kDP).
  void apply(ParticleView particles, double dt, double velocity_scale);

  const ContactParams& params() const { return params_; }
  /// Measurements (bench/contact_study.cpp): switches ContactParams::inelastic_self_contact.
  void set_inelastic_self_contact(bool on) { params_.inelastic_self_contact = on; }
  void set_sides_from_guard(bool on) { params_.sides_from_guard = on; }
  /// Measurements: switches ContactParams::table_support_slides.
  void set_table_support_slides(bool on) { params_.table_support_slides = on; }
  /// Measurements: switches ContactParams::table_load_without_links.
  void set_table_load_without_links(bool on) { params_.table_load_without_links = on; }
  /// Measurements: switches ContactParams::guard_friction.
  void set_guard_friction(bool on) {
    params_.guard_friction = on;
    guard_.set_friction(on ? params_.cloth_friction : 0.0);
  }
  void set_contact_stretch(int iterations, double tolerance) {
    params_.contact_stretch_iterations = iterations;
    params_.contact_stretch_tolerance = tolerance;
  }
  const StretchStats& contact_stretch_stats() const { return contact_stretch_stats_; }

  /// The backend replaced the positions (a restored state): the crossing guard looks for
  /// intersecting triangles again on the next step, and the broad phases start anew.
  void positions_replaced() {
    guard_.positions_replaced();
    pair_references_.clear();
  }
  /// ContactParams::broad_phase_margin (m), for the passes' pairs and the guard's.
  void set_broad_phase_margin(double margin) {
    params_.broad_phase_margin = margin;
    guard_.set_minimum_margin(margin);
    pair_references_.clear();
  }

  /// While the cloth touches the table at its edge (part of it may hang over), alternates
  /// `rounds` passes over the structural `links` (distance projections) with the
  /// table contact after the backend's own solve. The links then pull the nodes at the edge
  /// several times per step, as a stiff cloth would; with one contact pass after the solver,
  /// friction at the edge holds the hanging part against a drag and the links tear (the
  /// softness of position-based links). Off (0 rounds) by default.
  void set_table_link_rounds(const std::vector<Link>& links, int rounds);

  /// After the edge link rounds: while a structural link is strained by more than `tolerance`,
  /// one fast-projection solve (Goldenthal et al. 2007, fast_projection.h) over all structural
  /// links, then the table and rim contact again; at most `iterations` times. Gauss–Seidel
  /// rounds cannot straighten a long hanging chain (a corner flap); one global solve does.
  /// Uses the links of set_table_link_rounds; 0 iterations turns it off.
  void set_stretch_projection(double tolerance, double band, int iterations);
  const StretchStats& stretch_stats() const { return stretch_stats_; }
  const GuardStats& guard_stats() const { return guard_.stats(); }
  const SelfContactStats& self_contact_stats() const { return self_stats_; }

  /// Called with the positions after each stage of every step (measurements only; empty: none).
  void set_stage_observer(StageObserver observer) { observe_ = std::move(observer); }

 private:
  struct Pair {
    int node, face;
    bool near_in_rest;  // within kNearRestCells edge lengths in the flat cloth
    bool operator<(const Pair& o) const { return node != o.node ? node < o.node : face < o.face; }
  };
  /// Node–face pairs this close in the flat cloth only repel on their current side: after a
  /// tight fold their history is unreliable, and forcing it fights the links (blow-ups).
  static constexpr double kNearRestCells = 3.5;
  bool near_in_rest(int node, const std::array<int, 3>& face) const;
  /// Consecutive steps of undone crossings after which a pair counts as tangled.
  static constexpr int kTangleSteps = 10;
  static std::uint64_t pair_key(const Pair& pair);
  bool is_tangled(const Pair& pair) const;
  void update_tangles();
  void find_candidate_pairs(const ParticleView& p);
  void find_kept_pairs(const ParticleView& p, const StepFrame& frame);
  /// SimulationError if a position is not finite or so far out its hash cell overflows.
  void check_cell_range(const ParticleView& p) const;
  void resolve_self_collisions(ParticleView& p);
  /// Table friction against the load the passes pressed on each node lying on the table
  /// (load_, m): its slide over the step is shortened by up to μ × load.
  void resolve_load_friction(ParticleView& p);
  /// Returns how many nodes touched the table at its edge: a side (or the bottom) of the
  /// box, or the top within two edge lengths of a side.
  int resolve_table_contact(ParticleView& p, double dt);
  /// Marks squeezed_ (ContactParams::table_load_without_links).
  void find_squeezed_nodes(const ParticleView& p);
  /// A structural link this much shorter than its rest length at the start of a step is squeezed.
  static constexpr double kSqueezedStrain = 0.02;
  double squeezed_node_load(const ParticleView& p, size_t node, const Eigen::Vector3d& x_start, double top,
                            double normal_impulse, double dt) const;
  /// Keeps the structural and shear links (segments) at least the node radius outside the
  /// table box where they wrap its rim or a corner.
  void resolve_rim_contact(ParticleView& p);
  void project_links(ParticleView& p, const std::vector<double>& weight);
  void project_stretch(ParticleView& p, double dt);
  /// Up to `iterations` fast-projection solves while a structural link is strained by more than
  /// `tolerance`, each followed by the table and rim contact; with `self_contacts`, the nodes of
  /// this step's self-contact corrections slide along them too. Returns whether a solve ran.
  bool run_stretch_solve(ParticleView& p, double dt, double tolerance, int iterations, bool self_contacts);
  /// Per node, the directions the stretch solve may move it in (fast_projection.h): sliding
  /// along the table box's surface where it touches it (and along its self-contacts, if
  /// `self_normals`, per node Σ n nᵀ); and the links wrapping the rim as pulleys.
  void contact_freedom(const ParticleView& p, const std::vector<Eigen::Matrix3d>* self_normals = nullptr);

  std::vector<std::array<int, 3>> faces_;
  std::vector<Eigen::Vector3d> rest_;
  double cell_size_;
  ContactParams params_;
  // scratch reused across steps
  std::vector<Eigen::AlignedBox3d> node_boxes_, face_boxes_;  // this step's swept boxes
  std::vector<double> frame_scratch_;  // step_frame's
  std::vector<Eigen::Vector3d> before_self_;  // positions before the self-collision passes
  SpatialHash face_hash_;
  CrossingGuard guard_;
  // The node–face pairs kept across steps (find_kept_pairs), sorted by node, then face: those
  // whose boxes around the nodes' reference positions (pair_references_) overlap, each node's
  // grown by its margin, each face's by the layer distance and its nodes' largest margin.
  // pairs_: this step's, taken from them.
  std::vector<Pair> kept_pairs_, pairs_;
  KeptReferences pair_references_;
  std::vector<Eigen::AlignedBox3d> kept_node_boxes_, kept_face_boxes_;
  ChunkOutputs<Pair> pair_chunks_;  // find_kept_pairs' queries run in chunks (parallel.h)
  ThreadScratch<std::vector<int>> seen_face_;  // per face: the last node whose query met it
  long query_loops_ = 0;
  std::vector<char> touched_, on_table_;
  // per node: a structural link squeezed at the start of the step (all 0 when the rule is off or
  // the backend gives no prediction)
  std::vector<char> squeezed_;
  std::vector<double> load_;  // per node on the table: the passes' correction into the table (m)
  std::vector<Link> round_links_;  // structural: the edge rounds and the stretch solve
  std::vector<Link> rim_links_;    // structural and shear: kept out of the table at its rim
  int link_rounds_ = 0;
  std::unique_ptr<FastProjection> projection_;
  std::vector<int> projection_links_;  // the projection's links, as indices into round_links_
  double stretch_tolerance_ = kStretchTolerance, stretch_band_ = kStretchBand;
  int stretch_iterations_ = 0;
  StretchStats stretch_stats_, contact_stretch_stats_;
  std::vector<Eigen::Matrix3d> self_normals_;  // per node, Σ n nᵀ of this step's self-contact corrections
  std::vector<Eigen::Matrix3d> freedom_, contact_normals_;  // per node; normals as Σ n nᵀ
  std::vector<std::uint64_t> crossings_now_;               // pairs whose crossing was undone this step
  std::unordered_map<std::uint64_t, int> crossing_steps_;  // pair -> consecutive steps (lookups only)
  StageObserver observe_;
  SelfContactStats self_stats_;
};

}  // namespace clothloop::sim_detail
