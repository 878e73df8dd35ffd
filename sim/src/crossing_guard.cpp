#include "crossing_guard.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "clothloop/core/cloth_mesh.h"
#include "mesh_checks.h"
#include "parallel.h"

namespace clothloop::sim_detail {
namespace {

using Eigen::Vector3d;

/// Rounds before the guard gives up on a step. Each round only revisits pairs with a node that
/// changed in the round before, so rounds are cheap; freezing always ends in finitely many.
constexpr int kMaxRounds = 100;

Motion motion(const std::vector<Vector3d>& x, const std::vector<Vector3d>& x_start, int node) {
  return {x_start[size_t(node)], x[size_t(node)]};
}

}  // namespace

CrossingGuard::CrossingGuard(std::vector<std::array<int, 3>> faces, double cell_size, double tolerance,
                             double separation, double friction)
    : faces_(std::move(faces)),
      tolerance_(tolerance),
      separation_(separation),
      friction_(friction),
      cell_size_(cell_size),
      face_hash_(cell_size),
      edge_hash_(cell_size),
      node_hash_(cell_size) {
  std::map<std::array<int, 2>, int> edge_index;  // ordered: edge numbering is deterministic
  for (const auto& f : faces_) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[size_t(k)], b = f[size_t((k + 1) % 3)];
      const std::array<int, 2> key{std::min(a, b), std::max(a, b)};
      if (edge_index.emplace(key, int(edges_.size())).second) edges_.push_back(key);
    }
  }
  int nodes = 0;
  for (const auto& f : faces_) nodes = std::max({nodes, f[0] + 1, f[1] + 1, f[2] + 1});
  node_faces_.resize(size_t(nodes));
  node_edges_.resize(size_t(nodes));
  for (size_t f = 0; f < faces_.size(); ++f)
    for (int k : faces_[f]) node_faces_[size_t(k)].push_back(int(f));
  for (size_t e = 0; e < edges_.size(); ++e)
    for (int k : edges_[e]) node_edges_[size_t(k)].push_back(int(e));
}

// Nodes of triangles that intersect at the start of the step: crossings among them are old
// (the state came with them); the guard leaves them alone so the cloth can still untangle.
void CrossingGuard::find_tangled_nodes(const std::vector<Vector3d>& x_start) {
  ClothMesh mesh;
  mesh.positions = x_start;
  mesh.faces = faces_;
  tangled_.assign(x_start.size(), 0);
  for (const auto& pair : self_intersections(mesh))
    for (int f : pair)
      for (int k : faces_[size_t(f)]) tangled_[size_t(k)] = 1;
}

// Broad phase, kept across steps (the pairs of a cloth change slowly): boxes of every face and
// every edge around reference positions r (the nodes' positions when it ran), each grown by the
// largest margin m of its nodes and the tolerance, in spatial hashes, queried with the nodes'
// boxes (vertex–face pairs) and the edges' (edge–edge pairs). While every node's x_start and x
// stay within m of its r (KeptReferences::cover), every pair whose swept boxes come within the
// tolerance of each other is among them.
void CrossingGuard::find_candidates(const std::vector<Vector3d>& x, const std::vector<Vector3d>& x_start) {
  references_.take(x_start, x, frame_, minimum_margin_);
  face_boxes_.resize(faces_.size());
  for (size_t f = 0; f < faces_.size(); ++f) face_boxes_[f] = box_of(faces_[f]);
  edge_boxes_.resize(edges_.size());
  for (size_t e = 0; e < edges_.size(); ++e) edge_boxes_[e] = box_of(edges_[e]);
  // Vertex–face queries are small boxes (a node and its margin q) against face boxes (b): the
  // visits of a grid, (q/c + 1)³ buckets of (c + b)³ boxes each, are fewest at c = √(q b);
  // edge–edge queries are the hashed boxes themselves, c = b.
  extents_.assign(references_.margin.begin(), references_.margin.end());
  const double node_box = 2 * (median(extents_) + tolerance_);
  const double face_cell = std::max(cell_size_, std::sqrt(node_box * median_extent(face_boxes_)));
  face_cell_ = face_cell;
  edge_cell_ = std::max(cell_size_, median_extent(edge_boxes_));
  face_hash_.build(face_boxes_, face_cell_, kMaxBoxCells);
  edge_hash_.build(edge_boxes_, edge_cell_, kMaxBoxCells);
  if (partial_updates_) {
    // For the partial updates: the faces' queries meet the nodes' boxes in cells of the same √(q b).
    node_boxes_.resize(x.size());
    for (size_t i = 0; i < x.size(); ++i) node_boxes_[i] = box_of(std::array<int, 1>{int(i)});
    node_hash_.build(node_boxes_, face_cell_, kMaxBoxCells);
    changed_nodes_.reset(x.size());
    changed_faces_.reset(faces_.size());
    changed_edges_.reset(edges_.size());
  }
  ++stats_.broad_phases;
  find_vertex_faces();
  find_edge_edges();
  stats_.vertex_face_pairs += long(vertex_faces_.size());
  stats_.edge_edge_pairs += long(edge_edges_.size());
}

template <size_t N>
Eigen::AlignedBox3d CrossingGuard::box_of(const std::array<int, N>& nodes) const {
  Eigen::AlignedBox3d box;
  double grow = 0;
  for (int k : nodes) {
    box.extend(references_.position[size_t(k)]);
    grow = std::max(grow, tolerance_ + references_.margin[size_t(k)]);
  }
  box.min().array() -= grow;
  box.max().array() += grow;
  return box;
}

// The median of the boxes' largest sides. The cells follow it, so a box spans a few cells
// whatever the margins: cells of the edge length let the boxes of a falling cloth (margins of
// centimetres) span hundreds of cells each, and every query visit each neighbour in hundreds of
// buckets.
double CrossingGuard::median_extent(const std::vector<Eigen::AlignedBox3d>& boxes) {
  extents_.resize(boxes.size());
  for (size_t k = 0; k < boxes.size(); ++k) extents_[k] = boxes[k].sizes().maxCoeff();
  return median(extents_);
}

double CrossingGuard::median(std::vector<double>& values) {
  if (values.empty()) return 0;
  const auto middle = values.begin() + std::ptrdiff_t(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// Pairs by node, then by face. The nodes are queried in chunks on the step threads
// (parallel.h); joined in chunk order, the pairs are the same.
void CrossingGuard::find_vertex_faces() {
  const int count = int(references_.position.size());
  const long loop = ++broad_phase_loops_;
  vertex_face_chunks_.start(count);
  for_each_chunk(count, [&](int chunk, int thread) {
    QueryScratch& scratch =
        query_scratch_.get(thread, loop, [&](QueryScratch& s) { s.seen.assign(faces_.size(), -1); });
    std::vector<VertexFace>& out = vertex_face_chunks_.chunks[size_t(chunk)];
    const auto [begin, end] = chunk_range(count, chunk);
    for (int i = begin; i < end; ++i) {
      const Eigen::AlignedBox3d box = box_of(std::array<int, 1>{i});
      const auto first = std::ptrdiff_t(out.size());
      face_hash_.for_each_candidate(box, [&](int f) {
        if (scratch.seen[size_t(f)] == i) return;
        scratch.seen[size_t(f)] = i;
        const auto& face = faces_[size_t(f)];
        if (face[0] == i || face[1] == i || face[2] == i) return;
        if (face_boxes_[size_t(f)].intersects(box)) out.push_back({i, f});
      });
      std::sort(out.begin() + first, out.end());
    }
  });
  vertex_face_chunks_.join(vertex_faces_);
}

// Each pair once, as (lower, higher), by the lower, then by the higher; in chunks of edges as
// find_vertex_faces.
void CrossingGuard::find_edge_edges() {
  const int count = int(edges_.size());
  const long loop = ++broad_phase_loops_;
  edge_edge_chunks_.start(count);
  for_each_chunk(count, [&](int chunk, int thread) {
    QueryScratch& scratch =
        query_scratch_.get(thread, loop, [&](QueryScratch& s) { s.seen.assign(edges_.size(), -1); });
    std::vector<EdgeEdge>& out = edge_edge_chunks_.chunks[size_t(chunk)];
    const auto [begin, end] = chunk_range(count, chunk);
    for (int e = begin; e < end; ++e) {
      // Plain names, not a structured binding: C++17 lambdas cannot capture bindings (clang rejects it).
      const int a = edges_[size_t(e)][0];
      const int b = edges_[size_t(e)][1];
      const Eigen::AlignedBox3d& box = edge_boxes_[size_t(e)];
      const auto first = std::ptrdiff_t(out.size());
      edge_hash_.for_each_candidate_above(box, e, [&](int other) {
        if (scratch.seen[size_t(other)] == e) return;
        scratch.seen[size_t(other)] = e;
        const auto [c, d] = edges_[size_t(other)];
        if (c == a || c == b || d == a || d == b) return;
        if (edge_boxes_[size_t(other)].intersects(box)) out.push_back({e, other});
      });
      std::sort(out.begin() + first, out.end());
    }
  });
  edge_edge_chunks_.join(edge_edges_);
}

std::optional<Impact> CrossingGuard::impact(const VertexFace& pair, const std::vector<Vector3d>& x,
                                            const std::vector<Vector3d>& x_start) const {
  const auto& f = faces_[size_t(pair.face)];
  return vertex_face_impact(motion(x, x_start, pair.node), motion(x, x_start, f[0]), motion(x, x_start, f[1]),
                            motion(x, x_start, f[2]), tolerance_);
}

std::optional<Impact> CrossingGuard::impact(const EdgeEdge& pair, const std::vector<Vector3d>& x,
                                            const std::vector<Vector3d>& x_start) const {
  const auto& e = edges_[size_t(pair.edge)];
  const auto& g = edges_[size_t(pair.other)];
  return edge_edge_impact(motion(x, x_start, e[0]), motion(x, x_start, e[1]), motion(x, x_start, g[0]),
                          motion(x, x_start, g[1]), tolerance_);
}

std::array<int, 4> CrossingGuard::nodes(const VertexFace& pair) const {
  const auto& f = faces_[size_t(pair.face)];
  return {pair.node, f[0], f[1], f[2]};
}

std::array<int, 4> CrossingGuard::nodes(const EdgeEdge& pair) const {
  const auto& e = edges_[size_t(pair.edge)];
  const auto& g = edges_[size_t(pair.other)];
  return {e[0], e[1], g[0], g[1]};
}

namespace {

/// How a move of a pair along `direction` is shared: each node's weight (its inverse mass, 0 if
/// the table forbids the move) and the sums that turn a relative move into node moves.
struct PairShare {
  std::array<double, 4> weight{};
  double denominator = 0, largest = 0;
};

PairShare share_along(const Impact& hit, const std::array<int, 4>& pair_nodes, const Vector3d& direction,
                      const std::vector<double>& inverse_mass, const TableSupport& table) {
  PairShare share;
  for (size_t k = 0; k < 4; ++k) {
    const size_t i = size_t(pair_nodes[k]);
    share.weight[k] = table.weight(i, inverse_mass, hit.weights[k] >= 0 ? direction : Vector3d(-direction));
    share.denominator += hit.weights[k] * hit.weights[k] * share.weight[k];
    share.largest = std::max(share.largest, std::abs(hit.weights[k]) * share.weight[k]);
  }
  return share;
}

/// Changes the pair's relative position Σ w_k x_k by `distance` along `direction`, each node's
/// move capped at that distance (a face vertex of small weight would otherwise be flung).
void move_pair(const Impact& hit, const std::array<int, 4>& pair_nodes, const PairShare& share,
               const Vector3d& direction, double distance, std::vector<Vector3d>& x) {
  const double scale = distance / share.denominator * std::min(1.0, share.denominator / share.largest);
  for (size_t k = 0; k < 4; ++k) x[size_t(pair_nodes[k])] += (hit.weights[k] * share.weight[k] * scale) * direction;
}

}  // namespace

// An inelastic impact as a position correction (Bridson et al. 2002, §7.1): the end-of-step
// relative position along the impact normal is raised to the separation, shared by the nodes
// in proportion to their weights and inverse masses (move_pair). False if no node of the pair
// may move.
bool CrossingGuard::push_apart(const Impact& hit, const std::array<int, 4>& pair_nodes, std::vector<Vector3d>& x,
                               const std::vector<Vector3d>& x_start, const std::vector<double>& inverse_mass,
                               const TableSupport& table) {
  const PairShare share = share_along(hit, pair_nodes, hit.normal, inverse_mass, table);
  if (share.denominator <= 0) return false;
  double separation = 0;
  for (size_t k = 0; k < 4; ++k) separation += hit.weights[k] * x[size_t(pair_nodes[k])].dot(hit.normal);
  const double correction = separation_ - separation;
  if (correction <= 0) return true;
  move_pair(hit, pair_nodes, share, hit.normal, correction, x);
  if (friction_ > 0) apply_friction(hit, pair_nodes, correction, x, x_start, inverse_mass, table);
  return true;
}

// Coulomb friction of the impact (Bridson et al. 2002, §7.2, in displacements): the pair's
// relative sliding over the step, u_t (the part of Σ w_k (x_k − x_start_k) across the normal),
// is shortened by up to μ × the normal correction, shared as the correction is. Without it a
// node that the links drag along a face keeps that slide as velocity each time the guard stops
// it, and a tight contact can cycle (docs/contact.md "Not every crumple is quiet").
void CrossingGuard::apply_friction(const Impact& hit, const std::array<int, 4>& pair_nodes, double normal_correction,
                                   std::vector<Vector3d>& x, const std::vector<Vector3d>& x_start,
                                   const std::vector<double>& inverse_mass, const TableSupport& table) const {
  Vector3d slide = Vector3d::Zero();
  for (size_t k = 0; k < 4; ++k) {
    const size_t i = size_t(pair_nodes[k]);
    slide += hit.weights[k] * (x[i] - x_start[i]);
  }
  slide -= slide.dot(hit.normal) * hit.normal;
  const double length = slide.norm();
  if (length < 1e-12) return;
  const Vector3d against = -slide / length;  // moving the first primitive along it shortens the slide
  const PairShare share = share_along(hit, pair_nodes, against, inverse_mass, table);
  if (share.denominator <= 0) return;
  move_pair(hit, pair_nodes, share, against, std::min(length, friction_ * normal_correction), x);
}

// The broad phase again if a node left its margin. The rounds still look only at pairs with a
// changed node: a pair none of whose nodes changed since it was last looked at (while it was
// among the candidates, if it touched) cannot have started to cross. So when the broad phase
// runs changes nothing.
//
// Or only for the nodes that left their margins: the boxes of their faces and edges change, so
// their pairs are found again and the others kept. The pairs are then exactly those a whole
// broad phase around these references finds (the sets are defined by the boxes alone), in the
// same order. Once many nodes have changed since the last whole phase, a whole one is cheaper.
void CrossingGuard::update_candidates(const std::vector<Vector3d>& x, const std::vector<Vector3d>& x_start) {
  if (!partial_updates_) {
    if (!references_.cover(x_start, x, frame_)) find_candidates(x, x_start);
    return;
  }
  if (!references_.uncovered(x_start, x, frame_, escaped_) ||
      (!escaped_.empty() && (changed_nodes_.ids.size() + escaped_.size()) * kWholePhaseShare > x.size())) {
    find_candidates(x, x_start);
    return;
  }
  if (!escaped_.empty()) update_pairs_of(escaped_, x, x_start);
}

void CrossingGuard::update_pairs_of(const std::vector<int>& escaped, const std::vector<Vector3d>& x,
                                    const std::vector<Vector3d>& x_start) {
  ++stats_.partial_updates;
  dirty_node_.assign(x.size(), 0);
  dirty_face_.assign(faces_.size(), 0);
  dirty_edge_.assign(edges_.size(), 0);
  dirty_faces_.clear();
  dirty_edges_.clear();
  for (int i : escaped) {
    references_.retake(i, x_start, x, frame_, minimum_margin_);
    dirty_node_[size_t(i)] = 1;
    if (size_t(i) >= node_faces_.size()) continue;  // a node of no face
    for (int f : node_faces_[size_t(i)])
      if (!dirty_face_[size_t(f)]) dirty_face_[size_t(f)] = 1, dirty_faces_.push_back(f);
    for (int e : node_edges_[size_t(i)])
      if (!dirty_edge_[size_t(e)]) dirty_edge_[size_t(e)] = 1, dirty_edges_.push_back(e);
  }
  std::sort(dirty_faces_.begin(), dirty_faces_.end());
  std::sort(dirty_edges_.begin(), dirty_edges_.end());
  for (int i : escaped) changed_nodes_.set(i, node_boxes_[size_t(i)] = box_of(std::array<int, 1>{i}));
  for (int f : dirty_faces_) changed_faces_.set(f, face_boxes_[size_t(f)] = box_of(faces_[size_t(f)]));
  for (int e : dirty_edges_) changed_edges_.set(e, edge_boxes_[size_t(e)] = box_of(edges_[size_t(e)]));
  changed_nodes_.hash.build(changed_nodes_.boxes, face_cell_, kMaxBoxCells);
  changed_faces_.hash.build(changed_faces_.boxes, face_cell_, kMaxBoxCells);
  changed_edges_.hash.build(changed_edges_.boxes, edge_cell_, kMaxBoxCells);
  find_vertex_faces_of(escaped, dirty_faces_);
  find_edge_edges_of(dirty_edges_);
}

// The kept pairs without a dirty node or face, merged with those of the dirty ones: (dirty
// node, any face), then (clean node, dirty face). A box that changed since the last whole phase
// is met through the changed boxes' hash, the others through the whole phase's.
void CrossingGuard::find_vertex_faces_of(const std::vector<int>& dirty_nodes, const std::vector<int>& dirty_faces) {
  new_vertex_faces_.clear();
  const auto is_vertex = [](int i, const std::array<int, 3>& face) { return face[0] == i || face[1] == i || face[2] == i; };
  for (int i : dirty_nodes) {
    const Eigen::AlignedBox3d& box = node_boxes_[size_t(i)];
    marks_.start(faces_.size());
    changed_faces_.for_each_candidate(face_hash_, box, [&](int f) {
      if (!marks_.first_meeting(f) || is_vertex(i, faces_[size_t(f)])) return;
      if (face_boxes_[size_t(f)].intersects(box)) new_vertex_faces_.push_back({i, f});
    });
  }
  for (int f : dirty_faces) {
    const Eigen::AlignedBox3d& box = face_boxes_[size_t(f)];
    marks_.start(node_boxes_.size());
    changed_nodes_.for_each_candidate(node_hash_, box, [&](int i) {
      // a dirty node found its faces above
      if (dirty_node_[size_t(i)] || !marks_.first_meeting(i) || is_vertex(i, faces_[size_t(f)])) return;
      if (box.intersects(node_boxes_[size_t(i)])) new_vertex_faces_.push_back({i, f});
    });
  }
  replace_pairs(vertex_faces_, new_vertex_faces_, merged_vertex_faces_,
                [&](const VertexFace& p) { return dirty_node_[size_t(p.node)] || dirty_face_[size_t(p.face)]; });
}

// The same for the edges: the kept pairs without a dirty edge, merged with the dirty edges'
// pairs (a pair of two dirty edges found from the lower one).
void CrossingGuard::find_edge_edges_of(const std::vector<int>& dirty_edges) {
  new_edge_edges_.clear();
  for (int e : dirty_edges) {
    const int a = edges_[size_t(e)][0];
    const int b = edges_[size_t(e)][1];
    const Eigen::AlignedBox3d& box = edge_boxes_[size_t(e)];
    marks_.start(edges_.size());
    const auto consider = [&](int other) {
      if (other == e || !marks_.first_meeting(other)) return;
      if (dirty_edge_[size_t(other)] && other < e) return;  // found from the lower one
      const auto [c, d] = edges_[size_t(other)];
      if (c == a || c == b || d == a || d == b) return;
      if (edge_boxes_[size_t(other)].intersects(box)) new_edge_edges_.push_back({std::min(e, other), std::max(e, other)});
    };
    changed_edges_.for_each_candidate(edge_hash_, box, consider);
  }
  replace_pairs(edge_edges_, new_edge_edges_, merged_edge_edges_,
                [&](const EdgeEdge& p) { return dirty_edge_[size_t(p.edge)] || dirty_edge_[size_t(p.other)]; });
}

// Rounds over the candidate pairs, each pair looked at only if one of its nodes changed in the
// round before; `resolve(impact, nodes)` returns whether it changed a node (and marks it in
// next_). Ends after a round without change (returns true), or after `max_rounds` (false).
template <class Resolve>
bool CrossingGuard::resolve_crossings(std::vector<Vector3d>& x, const std::vector<Vector3d>& x_start, int max_rounds,
                                      Resolve&& resolve) {
  for (int round = 0; round < max_rounds; ++round) {
    update_candidates(x, x_start);
    std::fill(next_.begin(), next_.end(), 0);
    bool any_change = false;
    for_each_crossing(x, x_start, [&](const Impact& hit, const std::array<int, 4>& pair_nodes) {
      any_change |= resolve(hit, pair_nodes);
    });
    if (!any_change) return true;
    changed_.swap(next_);
  }
  return false;
}

// Calls visit(impact, nodes) for every candidate pair with a changed node that crosses.
template <class Visit>
void CrossingGuard::for_each_crossing(const std::vector<Vector3d>& x, const std::vector<Vector3d>& x_start,
                                      Visit&& visit) {
  auto changed = [&](const std::array<int, 4>& pair_nodes) {
    return changed_[size_t(pair_nodes[0])] || changed_[size_t(pair_nodes[1])] || changed_[size_t(pair_nodes[2])] ||
           changed_[size_t(pair_nodes[3])];
  };
  // Pairs with a tangled node are left alone; pairs of which no node moved cannot cross.
  auto skip = [&](const std::array<int, 4>& k) {
    const auto i = [&](int m) { return size_t(k[size_t(m)]); };
    return tangled_[i(0)] || tangled_[i(1)] || tangled_[i(2)] || tangled_[i(3)] ||
           !(moved_[i(0)] || moved_[i(1)] || moved_[i(2)] || moved_[i(3)]);
  };
  auto visit_all = [&](const auto& pairs, long& met) {
    for (const auto& pair : pairs) {
      const std::array<int, 4> pair_nodes = nodes(pair);
      if (!changed(pair_nodes) || skip(pair_nodes)) continue;
      if (const auto hit = impact(pair, x, x_start)) {
        ++met;
        visit(*hit, pair_nodes);
      }
    }
  };
  visit_all(vertex_faces_, stats_.vertex_face_crossings);
  visit_all(edge_edges_, stats_.edge_edge_crossings);
}

int CrossingGuard::find_zone(int node) {
  while (zone_[size_t(node)] != node) {
    zone_[size_t(node)] = zone_[size_t(zone_[size_t(node)])];  // path halving
    node = zone_[size_t(node)];
  }
  return node;
}

// Impact zones (Provot 1997; Bridson et al. 2002, §7.4), moving by translation only: the nodes
// of every pair still crossing join one zone, and every zone moves by the mass-weighted mean of
// its nodes' displacements over the step (or with its held nodes, which the gripper moves).
// A translation keeps the zone's own nodes from crossing each other (the step started free of
// crossings), and the zones' momentum is kept. Zones merge until nothing crosses. Returns
// false if crossings are left after `kZoneRounds` rounds.
bool CrossingGuard::move_impact_zones(std::vector<Vector3d>& x, const std::vector<Vector3d>& x_start,
                                      const std::vector<double>& inverse_mass, const TableSupport& table,
                                      std::vector<char>& touched) {
  const size_t n = x.size();
  zone_.resize(n);
  for (size_t i = 0; i < n; ++i) zone_[i] = int(i);
  in_zone_.assign(n, 0);
  changed_.assign(n, 1);
  for (int round = 0; round < kZoneRounds; ++round) {
    update_candidates(x, x_start);
    bool crossing = false;
    for_each_crossing(x, x_start, [&](const Impact&, const std::array<int, 4>& pair_nodes) {
      crossing = true;
      for (int k : pair_nodes) {
        in_zone_[size_t(k)] = 1;
        const int a = find_zone(pair_nodes[0]), b = find_zone(k);
        if (a != b) zone_[size_t(b)] = a;
      }
    });
    if (!crossing) return true;
    ++stats_.zone_rounds;
    // Each zone's displacement: its held nodes', else the mass-weighted mean.
    zone_mass_.assign(n, 0.0);
    zone_motion_.assign(n, Vector3d::Zero());
    zone_held_.assign(n, 0);
    zone_on_table_.assign(n, 0);
    for (size_t i = 0; i < n; ++i) {
      if (!in_zone_[i]) continue;
      const size_t z = size_t(find_zone(int(i)));
      zone_on_table_[z] |= table.on_table[i];
      const Vector3d u = x[i] - x_start[i];
      if (inverse_mass[i] == 0) {
        if (!zone_held_[z]) zone_motion_[z] = u;
        zone_held_[z] = 1;
      } else if (!zone_held_[z]) {
        zone_mass_[z] += 1 / inverse_mass[i];
        zone_motion_[z] += u / inverse_mass[i];
      }
    }
    // A free zone lying partly on the table keeps no motion into it (still one translation).
    for (size_t z = 0; z < n; ++z) {
      if (zone_held_[z] || zone_mass_[z] == 0) continue;
      zone_motion_[z] /= zone_mass_[z];
      const double into_table = zone_motion_[z].dot(table.normal);
      if (zone_on_table_[z] && into_table < 0) zone_motion_[z] -= into_table * table.normal;
    }
    std::fill(changed_.begin(), changed_.end(), 0);
    for (size_t i = 0; i < n; ++i) {
      if (!in_zone_[i] || inverse_mass[i] == 0) continue;
      x[i] = x_start[i] + zone_motion_[size_t(find_zone(int(i)))];
      changed_[i] = moved_[i] = touched[i] = 1;
    }
  }
  return false;
}

int CrossingGuard::apply(std::vector<Vector3d>& x, const std::vector<Vector3d>& x_start,
                         const std::vector<double>& inverse_mass, const TableSupport& table,
                         std::vector<char>& touched) {
  ++stats_.steps;
  if (steps_to_tangle_check_-- <= 0) {
    find_tangled_nodes(x_start);
    steps_to_tangle_check_ = kTangleCheckSteps;
  }
  // The frame is fixed for the step; the corrections below move nodes within it.
  frame_ = step_frame(x_start, x, kMinimumMargin, extents_);
  const size_t n = x.size();
  frozen_.assign(n, 0);
  next_.assign(n, 0);
  int frozen_count = 0;
  // Phase 1 pushes crossing pairs apart (inelastic impacts). What still crosses after that is
  // gathered into impact zones that move as one (phase 2); if zones cannot resolve it either
  // (a zone held by the gripper and pinned elsewhere), phase 3 takes back the step's motion of
  // the movable nodes of every pair still crossing, which always ends: nodes that do not move
  // cannot pass through each other.
  bool stuck = false;  // a crossing pair none of whose nodes may be pushed (e.g. all on the table)
  auto push = [&](const Impact& hit, const std::array<int, 4>& pair_nodes) {
    if (!push_apart(hit, pair_nodes, x, x_start, inverse_mass, table)) {
      stuck = true;
      return false;
    }
    ++stats_.impacts;
    for (int k : pair_nodes) next_[size_t(k)] = moved_[size_t(k)] = touched[size_t(k)] = 1;
    return true;
  };
  auto freeze = [&](const Impact&, const std::array<int, 4>& pair_nodes) {
    bool any = false;
    for (int k : pair_nodes) {
      const size_t i = size_t(k);
      if (inverse_mass[i] == 0 || frozen_[i]) continue;
      x[i] = x_start[i];
      frozen_[i] = next_[i] = touched[i] = 1;
      ++frozen_count;
      any = true;
    }
    if (!any) ++stats_.unresolved_pairs;
    return any;
  };
  moved_.assign(n, 0);
  for (size_t i = 0; i < n; ++i) moved_[i] = x[i] != x_start[i];
  changed_.assign(n, 1);  // a new step: every pair is looked at
  const bool pushed_clean = resolve_crossings(x, x_start, kImpactRounds, push);
  if (stuck || !pushed_clean) {
    if (!move_impact_zones(x, x_start, inverse_mass, table, touched)) {
      changed_.assign(n, 1);
      resolve_crossings(x, x_start, kMaxRounds, freeze);
    }
  }
  stats_.frozen_nodes += frozen_count;
  return frozen_count;
}

}  // namespace clothloop::sim_detail
