// The last step of the contact layer: a cloth that starts a step free of self-intersection ends
// it free of self-intersection.
//
// Why: the layer's proximity passes keep nodes a layer distance away from faces, but a fast
// fold can still carry an edge through an edge, or a node through a face the passes did not
// reach in time; once through, the links hold the cloth in that tangle. This guard checks the
// step's final motion continuously (vertex–face and edge–edge, continuous_collision.h). A
// pair that passes through each other is first pushed apart along the normal at the time of
// impact (an inelastic impact, `kImpactRounds` rounds). Pairs still crossing join impact
// zones that each move by one translation (Provot 1997; Bridson, Fedkiw and Anderson 2002,
// §7.4, translation only), merging until nothing crosses. If zones cannot resolve it (held by
// the gripper and pinned elsewhere), the step's motion of the pair's movable nodes is taken
// back (they stay where they started, with no velocity): nodes that do not move cannot cross
// each other, so this always ends with a motion free of crossings.
//
// A state given with intersections (an old crumpled file) cannot be freed by such a guard;
// the triangles that intersect at the start of a step are found (every `kTangleCheckSteps`
// steps) and their nodes left to the other passes and the links, which may untangle them.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>
#include <vector>

#include "continuous_collision.h"
#include "kept_pairs.h"
#include "parallel.h"
#include "spatial_hash.h"

namespace clothloop::sim_detail {

/// Which nodes lie on the table, and the table's upward normal: a correction may lift such a node
/// off the table (a layer landing on it) but not push it into the table.
struct TableSupport {
  const std::vector<char>& on_table;  ///< 1 = lying on the table top this step
  Eigen::Vector3d normal;             ///< the table top's normal, world frame
  /// The inverse mass a correction moving node i along `direction` may use (0 = it stays).
  double weight(std::size_t i, const std::vector<double>& inverse_mass, const Eigen::Vector3d& direction) const {
    return on_table[i] && direction.dot(normal) < 0 ? 0.0 : inverse_mass[i];
  }
};

struct GuardStats {
  long steps = 0;
  long impacts = 0;           ///< crossing pairs pushed apart
  long zone_rounds = 0;       ///< rounds of impact zones (steps where pushing was not enough)
  long frozen_nodes = 0;      ///< node-steps whose motion was taken back
  long unresolved_pairs = 0;  ///< crossings left because every node of the pair was held
  long broad_phases = 0;        ///< times the broad phase ran (its pairs are kept across steps)
  long partial_updates = 0;     ///< times only the pairs of the nodes that left their margins were found again
  long vertex_face_pairs = 0;   ///< pairs found, summed over the broad phases
  long edge_edge_pairs = 0;  ///< edge–edge pairs found, summed over the broad phases
  long vertex_face_crossings = 0;  ///< crossing (or touching) pairs met, vertex–face
  long edge_edge_crossings = 0;    ///< and edge–edge
};

class CrossingGuard {
 public:
  /// `cell_size` (m): the typical edge length; `tolerance` (m): how close counts as touching;
  /// `separation` (m): how far apart an impact leaves a pair along its normal; `friction`: the
  /// Coulomb μ of an impact (0: frictionless), see push_apart.
  CrossingGuard(std::vector<std::array<int, 3>> faces, double cell_size, double tolerance, double separation,
                double friction = 0.0);
  void set_friction(double friction) { friction_ = friction; }
  /// The smallest growth of the broad phase's boxes beyond the tolerance (m; kMinimumMargin by
  /// default). It sets how often the broad phase runs, never what the guard does: the pairs
  /// are corrected in the order of their ids, and a pair whose boxes overlap but which does not
  /// touch is passed over.
  void set_minimum_margin(double margin) {
    minimum_margin_ = margin;
    references_.clear();
  }

  /// Whether the pairs of the nodes that left their margins may be found again alone (the
  /// default), instead of every pair. The same pairs either way, so the same corrections; off,
  /// for tests and measurements, every broad phase is a whole one.
  void set_partial_updates(bool on) {
    partial_updates_ = on;
    references_.clear();
  }

  /// Corrects the end-of-step positions x (x_start at the start) so no vertex–face or edge–edge
  /// pair passes through each other. Nodes of inverse mass 0 are held (the gripper moves them);
  /// nodes on the table are not moved into it. Marks the nodes it moves in `touched`. Returns
  /// how many nodes it froze.
  int apply(std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start,
            const std::vector<double>& inverse_mass, const TableSupport& table, std::vector<char>& touched);

  /// The positions were replaced (a restored state): find the intersecting triangles again.
  void positions_replaced() {
    steps_to_tangle_check_ = 0;
    references_.clear();
  }

  const GuardStats& stats() const { return stats_; }

  /// Steps between two searches for intersecting triangles at the start of a step.
  static constexpr int kTangleCheckSteps = 60;
  /// Rounds of pushing apart before impact zones take over, and rounds of merging zones before
  /// the guard freezes what still crosses.
  static constexpr int kImpactRounds = 4;
  static constexpr int kZoneRounds = 20;
  /// Smallest growth of the broad phase's boxes beyond the tolerance (m): a settling cloth then
  /// keeps its pairs for many steps.
  static constexpr double kMinimumMargin = 0.001;
  /// A whole broad phase instead of a partial update once more than 1/kWholePhaseShare of the
  /// nodes have left their margins since the last whole one (their hash entries are stale and
  /// their boxes are searched one by one).
  static constexpr int kWholePhaseShare = 8;
  /// Boxes spanning more cells than this are visited by every query instead of being bucketed
  /// (spatial_hash.h): with cells of the median box, only the few fastest nodes' boxes.
  static constexpr double kMaxBoxCells = 64;

 private:
  struct VertexFace {
    int node, face;
    bool operator<(const VertexFace& o) const { return node != o.node ? node < o.node : face < o.face; }
  };
  struct EdgeEdge {
    int edge, other;  // edge < other
    bool operator<(const EdgeEdge& o) const { return edge != o.edge ? edge < o.edge : other < o.other; }
  };
  void find_tangled_nodes(const std::vector<Eigen::Vector3d>& x_start);
  void find_candidates(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start);
  /// The box around the nodes' reference positions, grown by their largest margin and the tolerance.
  template <size_t N>
  Eigen::AlignedBox3d box_of(const std::array<int, N>& nodes) const;
  double median_extent(const std::vector<Eigen::AlignedBox3d>& boxes);
  static double median(std::vector<double>& values);  // reorders them (nth_element)
  void find_vertex_faces();
  void find_edge_edges();
  int find_zone(int node);
  bool move_impact_zones(std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start,
                         const std::vector<double>& inverse_mass, const TableSupport& table,
                         std::vector<char>& touched);
  std::optional<Impact> impact(const VertexFace& pair, const std::vector<Eigen::Vector3d>& x,
                               const std::vector<Eigen::Vector3d>& x_start) const;
  std::optional<Impact> impact(const EdgeEdge& pair, const std::vector<Eigen::Vector3d>& x,
                               const std::vector<Eigen::Vector3d>& x_start) const;
  std::array<int, 4> nodes(const VertexFace& pair) const;
  std::array<int, 4> nodes(const EdgeEdge& pair) const;
  void update_candidates(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start);
  void update_pairs_of(const std::vector<int>& escaped, const std::vector<Eigen::Vector3d>& x,
                       const std::vector<Eigen::Vector3d>& x_start);
  void find_edge_edges_of(const std::vector<int>& dirty_edges);
  void find_vertex_faces_of(const std::vector<int>& dirty_nodes, const std::vector<int>& dirty_faces);
  template <class Visit>
  void for_each_crossing(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start,
                         Visit&& visit);
  template <class Resolve>
  bool resolve_crossings(std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start,
                         int max_rounds, Resolve&& resolve);
  bool push_apart(const Impact& hit, const std::array<int, 4>& pair_nodes, std::vector<Eigen::Vector3d>& x,
                  const std::vector<Eigen::Vector3d>& x_start, const std::vector<double>& inverse_mass,
                  const TableSupport& table);
  void apply_friction(const Impact& hit, const std::array<int, 4>& pair_nodes, double normal_correction,
                      std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& x_start,
                      const std::vector<double>& inverse_mass, const TableSupport& table) const;

  std::vector<std::array<int, 3>> faces_;
  std::vector<std::array<int, 2>> edges_;       // unique, a < b
  double tolerance_, separation_, friction_;
  double cell_size_;  // m, the smallest cell of the broad phase (the typical edge length)
  double minimum_margin_ = kMinimumMargin;

  SpatialHash face_hash_, edge_hash_;
  int steps_to_tangle_check_ = 0;
  GuardStats stats_;
  // scratch reused across steps
  std::vector<char> tangled_, moved_, frozen_, changed_, next_, in_zone_, zone_held_, zone_on_table_;
  StepFrame frame_;               // this step's frame for the broad phase (spatial_hash.h)
  KeptReferences references_;  // the nodes' positions and margins at the last broad phase
  std::vector<Eigen::Vector3d> zone_motion_;
  std::vector<int> zone_;  // union–find parent of each node's impact zone
  std::vector<double> zone_mass_;
  std::vector<double> extents_;  // m, scratch of the medians (median_extent)
  std::vector<Eigen::AlignedBox3d> face_boxes_, edge_boxes_;
  // The pairs whose boxes overlap, in ascending order of (node, face) and of (edge, other): the
  // order the corrections are made in, which the boxes therefore do not change.
  std::vector<VertexFace> vertex_faces_;
  std::vector<EdgeEdge> edge_edges_;
  // The broad phase's queries run in chunks on the step threads (parallel.h).
  struct QueryScratch {
    std::vector<int> seen;  // per hashed box: the last query that met it
  };
  ThreadScratch<QueryScratch> query_scratch_;
  ChunkOutputs<VertexFace> vertex_face_chunks_;
  ChunkOutputs<EdgeEdge> edge_edge_chunks_;
  long broad_phase_loops_ = 0;

  // Partial updates (update_pairs_of): which faces and edges each node belongs to; the nodes'
  // boxes and a hash of them (for the faces' queries); the cells of the last whole broad phase.
  bool partial_updates_ = true;
  std::vector<std::vector<int>> node_faces_, node_edges_;
  std::vector<Eigen::AlignedBox3d> node_boxes_;
  SpatialHash node_hash_;
  double face_cell_ = 0, edge_cell_ = 0;  // m; the nodes' hash has the faces' cells
  // The boxes that changed since the last whole broad phase (kept_pairs.h).
  ChangedBoxes changed_nodes_, changed_faces_, changed_edges_;
  std::vector<char> dirty_node_, dirty_face_, dirty_edge_;  // this update's
  std::vector<int> escaped_, dirty_faces_, dirty_edges_;
  QueryMarks marks_;
  std::vector<VertexFace> new_vertex_faces_, merged_vertex_faces_;
  std::vector<EdgeEdge> new_edge_edges_, merged_edge_edges_;
};

}  // namespace clothloop::sim_detail
