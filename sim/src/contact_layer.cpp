#include "contact_layer.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "clothloop/core/errors.h"
#include "clothloop/core/table.h"
#include "continuous_collision.h"
#include "simulation_checks.h"

namespace clothloop::sim_detail {
namespace {

using Eigen::Vector3d;

/// Barycentric coordinates of the projection of p onto the plane of (a, b, c).
Vector3d plane_barycentric(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const Vector3d v0 = b - a, v1 = c - a, v2 = p - a;
  const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1);
  const double d20 = v2.dot(v0), d21 = v2.dot(v1);
  const double denom = d00 * d11 - d01 * d01;
  if (denom <= 0) return {-1, -1, -1};
  const double v = (d11 * d20 - d01 * d21) / denom, w = (d00 * d21 - d01 * d20) / denom;
  return {1 - v - w, v, w};
}

/// Which side of the box [lo, hi] a point lies on, per axis (-1 below, 0 within, +1 above),
/// packed as one small integer: points with the same code and at most one axis outside see
/// the same face of the box.
int box_region(const Vector3d& x, const Vector3d& lo, const Vector3d& hi) {
  int code = 0;
  for (int k = 0; k < 3; ++k) code = code * 3 + (x[k] < lo[k] ? 0 : x[k] > hi[k] ? 2 : 1);
  return code;
}

/// The part of a self-contact correction `c` that went beyond stopping the node's own motion
/// `u` of the step along c: what pushed it out of a layer it was already too close to (or
/// was left in by the guard, a quarter layer distance away). The correction's position stays,
/// but this part must not become velocity: v = Δx/dt would throw the node off at
/// (h − d)/dt (0.36 m/s for the 1.5 mm between the guard's separation and the layer distance)
/// and the links pull it back the next step, a see-saw. So a contact only removes the
/// approach along its direction, an inelastic contact (Bridson, Fedkiw and Anderson 2002,
/// §7.1–7.2, whose repulsions too add at most a small fraction of the overlap as velocity).
Vector3d separating_part(const Vector3d& c, const Vector3d& u) {
  const double length = c.norm();
  if (length < 1e-15) return Vector3d::Zero();
  const Vector3d direction = c / length;
  const double approach = std::max(0.0, -u.dot(direction));
  return std::max(0.0, length - approach) * direction;
}

/// box_region of the points above the top face (within x and y, above z).
constexpr int kTopRegion = (1 * 3 + 1) * 3 + 2;

bool sees_one_face(int code) {
  int outside = 0;
  for (int k = 0; k < 3; ++k, code /= 3) outside += code % 3 != 1;
  return outside <= 1;
}

Vector3d closest_box_point(const Vector3d& x, const Vector3d& lo, const Vector3d& hi) {
  return x.cwiseMax(lo).cwiseMin(hi);
}

/// The parameter t in [0, 1] of the point of segment a + t (b − a) closest to the box. The
/// distance to a convex set is convex along a line, so a golden-section search finds it.
double closest_segment_parameter(const Vector3d& a, const Vector3d& b, const Vector3d& lo, const Vector3d& hi) {
  const auto distance = [&](double t) {
    const Vector3d x = a + t * (b - a);
    return (x - closest_box_point(x, lo, hi)).squaredNorm();
  };
  constexpr double kGolden = 0.6180339887498949;
  double t0 = 0, t1 = 1;
  double u = t1 - kGolden * (t1 - t0), w = t0 + kGolden * (t1 - t0);
  double du = distance(u), dw = distance(w);
  for (int iteration = 0; iteration < 40; ++iteration) {  // 0.618^40: 4e-9 of the segment
    if (du <= dw) {
      t1 = w, w = u, dw = du;
      u = t1 - kGolden * (t1 - t0), du = distance(u);
    } else {
      t0 = u, u = w, du = dw;
      w = t0 + kGolden * (t1 - t0), dw = distance(w);
    }
  }
  return 0.5 * (t0 + t1);
}

/// The middle of the part of segment a + t (b − a) inside the box (slab clipping), as t.
double middle_inside(const Vector3d& a, const Vector3d& b, const Vector3d& lo, const Vector3d& hi) {
  double t0 = 0, t1 = 1;
  for (int k = 0; k < 3; ++k) {
    const double d = b[k] - a[k];
    if (std::abs(d) < 1e-15) continue;
    const double u = (lo[k] - a[k]) / d, w = (hi[k] - a[k]) / d;
    t0 = std::max(t0, std::min(u, w));
    t1 = std::min(t1, std::max(u, w));
  }
  return 0.5 * (t0 + t1);
}

/// Depth of a point inside the box below its nearest face, and that face's outward normal.
double nearest_face(const Vector3d& x, const Vector3d& lo, const Vector3d& hi, Vector3d& normal) {
  double shallowest = INFINITY;
  for (int k = 0; k < 3; ++k)
    for (double sign : {-1.0, 1.0}) {
      const double depth = sign > 0 ? hi[k] - x[k] : x[k] - lo[k];
      if (depth < shallowest) shallowest = depth, normal = sign * Vector3d::Unit(k);
    }
  return std::max(0.0, shallowest);
}

}  // namespace

std::unique_ptr<ContactLayer> make_contact_layer(const Scene& scene, const ClothState& initial,
                                                 const std::vector<Link>& links, bool table_contact) {
  ContactParams contact;
  contact.table_contact = table_contact;
  contact.node_radius = scene.cloth.thickness / 2;
  const Table table(scene.table);  // its frame's origin is the world's
  contact.table_friction = table.friction;
  contact.table_to_world = table.X_WT.linear();
  contact.table_half_size = table.half_size;
  contact.table_thickness = table.depth;
  contact.self_collision = scene.cloth.self_collision;
  contact.crossing_guard = scene.cloth.crossing_guard;
  contact.layer_distance = scene.cloth.thickness;
  contact.cloth_friction = scene.cloth.friction;
  auto layer = std::make_unique<ContactLayer>(initial.mesh.faces, rest_positions(initial),
                                              typical_edge_length(initial, links), contact);
  layer->set_table_link_rounds(links, kEdgeLinkRounds);
  layer->set_stretch_projection(kStretchTolerance, kStretchBand, kStretchIterations);
  return layer;
}

ContactLayer::ContactLayer(std::vector<std::array<int, 3>> faces, std::vector<Vector3d> rest_positions,
                           double cell_size, ContactParams params)
    : faces_(std::move(faces)),
      rest_(std::move(rest_positions)),
      cell_size_(cell_size),
      params_(params),
      face_hash_(cell_size),
      guard_(faces_, cell_size, params.guard_tolerance * params.layer_distance,
             params.guard_separation * params.layer_distance, params.guard_friction ? params.cloth_friction : 0.0) {
  guard_.set_minimum_margin(params_.broad_phase_margin);
}

bool ContactLayer::near_in_rest(int node, const std::array<int, 3>& face) const {
  const double limit = kNearRestCells * cell_size_;
  for (int k : face)
    if ((rest_[size_t(node)] - rest_[size_t(k)]).squaredNorm() < limit * limit) return true;
  return false;
}

// A node whose structural link is shorter than (1 − kSqueezedStrain) of its rest length at the
// start of the step: the link's push on it this step is mostly that old strain undone, not a load
// it carries (ContactParams::table_load_without_links).
void ContactLayer::find_squeezed_nodes(const ParticleView& p) {
  squeezed_.assign(p.x.size(), 0);
  if (!params_.table_load_without_links || !p.x_predicted) return;
  for (const Link& link : round_links_) {
    const size_t a = size_t(link.a), b = size_t(link.b);
    if ((p.x_start[a] - p.x_start[b]).norm() < (1 - kSqueezedStrain) * link.rest_length) squeezed_[a] = squeezed_[b] = 1;
  }
}

void ContactLayer::apply(ParticleView p, double dt, double velocity_scale) {
  const size_t n = p.x.size();
  touched_.assign(n, 0);
  on_table_.assign(n, 0);
  find_squeezed_nodes(p);
  if (observe_) observe_(ContactStage::solver, p.x);
  // The table first, so nodes lying on it can carry the layers above them: during the
  // self-collision passes they do not move into the table (the upper layer takes the normal
  // part of a correction) but slide along it, held by friction against the load
  // (resolve_load_friction). A last table pass catches nodes the passes pushed into the table.
  if (params_.table_contact) {
    // At the table's edge, link rounds alternate with the table (set_table_link_rounds).
    if (resolve_table_contact(p, dt) > 0) {
      resolve_rim_contact(p);
      for (int round = 0; round < link_rounds_; ++round) {
        project_links(p, p.inverse_mass);
        on_table_.assign(n, 0);
        resolve_table_contact(p, dt);
        resolve_rim_contact(p);
      }
      project_stretch(p, dt);
    }
  }
  if (observe_) observe_(ContactStage::table, p.x);
  const bool self_contact = params_.self_collision && !faces_.empty();
  if (self_contact) {
    before_self_ = p.x;
    self_normals_.assign(n, Eigen::Matrix3d::Zero());
    find_candidate_pairs(p);
    crossings_now_.clear();
    load_.assign(n, 0.0);
    for (int k = 0; k < params_.self_iterations; ++k) resolve_self_collisions(p);
    if (params_.table_contact) resolve_load_friction(p);
    update_tangles();
    if (params_.table_contact) resolve_table_contact(p, dt);
    if (params_.contact_stretch_iterations > 0)
      contact_stretch_stats_.steps += run_stretch_solve(p, dt, params_.contact_stretch_tolerance,
                                                        params_.contact_stretch_iterations, true);
    if (observe_) observe_(ContactStage::self_passes, p.x);
    // Last: whatever the passes left, the cloth must not pass through itself this step.
    if (params_.crossing_guard)
      guard_.apply(p.x, p.x_start, p.inverse_mass, {on_table_, params_.table_to_world.col(2)}, touched_);
  }
  if (observe_) observe_(ContactStage::guard, p.x);
  // Velocities follow the corrected displacement (v = scale · Δx / dt); a node resting on the
  // table keeps no velocity into it.
  const Vector3d table_normal = params_.table_to_world.col(2);
  const bool inelastic = self_contact && params_.inelastic_self_contact;
  for (size_t i = 0; i < n; ++i) {
    if (!touched_[i]) continue;
    Vector3d moved = p.x[i] - p.x_start[i];
    if (inelastic) moved -= separating_part(p.x[i] - before_self_[i], before_self_[i] - p.x_start[i]);
    p.v[i] = velocity_scale * moved / dt;
    if (on_table_[i]) {
      const double vn = p.v[i].dot(table_normal);
      if (vn < 0) p.v[i] -= vn * table_normal;
    }
  }
}

// Structural links only: projected exactly with the structural ones, the shear links kept every
// cell a rigid square (all six distances between its four nodes fixed), so a corner flap could
// only curve doubly by straining links, whatever the shear stiffness (docs/simulation.md "Shear
// as an implicit force"). The rim keeps both kinds out of the table.
void ContactLayer::set_table_link_rounds(const std::vector<Link>& links, int rounds) {
  round_links_.clear();
  rim_links_.clear();
  for (const Link& link : links) {
    if (link.kind == LinkKind::kStructural) round_links_.push_back(link);
    if (link.kind != LinkKind::kBending) rim_links_.push_back(link);
  }
  link_rounds_ = rounds;
  projection_.reset();
}

void ContactLayer::set_stretch_projection(double tolerance, double band, int iterations) {
  stretch_tolerance_ = tolerance;
  stretch_band_ = band;
  stretch_iterations_ = iterations;
}

// The global stretch solve alternated with the table: each fast-projection solve straightens
// every overstretched structural link at once (the corner flap hanging from the few links at a
// table corner), and the table and rim contact then take back what it pushed into the box.
// Built on first use: most cloths never reach the edge.
void ContactLayer::project_stretch(ParticleView& p, double dt) {
  if (stretch_iterations_ <= 0) return;
  stretch_stats_.steps += run_stretch_solve(p, dt, stretch_tolerance_, stretch_iterations_, false);
}

bool ContactLayer::run_stretch_solve(ParticleView& p, double dt, double tolerance, int iterations,
                                     bool self_contacts) {
  if (!projection_) {
    std::vector<Link> structural;
    projection_links_.clear();
    for (size_t i = 0; i < round_links_.size(); ++i) {
      structural.push_back(round_links_[i]);
      projection_links_.push_back(int(i));
    }
    projection_ = std::make_unique<FastProjection>(std::move(structural), p.x.size());
    projection_->set_damping(kStretchDamping);
  }
  if (projection_links_.empty()) return false;
  StretchStats& stats = self_contacts ? contact_stretch_stats_ : stretch_stats_;
  bool ran = false;
  for (int k = 0; k < iterations && projection_->max_strain(p.x) > tolerance; ++k) {
    contact_freedom(p, self_contacts ? &self_normals_ : nullptr);
    if (!projection_->iterate(p.x, p.inverse_mass, stretch_band_, touched_, &freedom_)) break;
    ran = true;
    ++stats.iterations;
    on_table_.assign(p.x.size(), 0);
    resolve_table_contact(p, dt);
    resolve_rim_contact(p);
  }
  return ran;
}

// One Gauss–Seidel pass of exact distance projections (stiffness 1) over the structural links,
// weighted by inverse mass (Müller et al. 2007, position-based dynamics, §3.3).
void ContactLayer::project_links(ParticleView& p, const std::vector<double>& weight) {
  for (const Link& link : round_links_) {
    const size_t a = size_t(link.a), b = size_t(link.b);
    const double wa = weight[a], wb = weight[b];
    if (wa + wb == 0) continue;
    const Vector3d d = p.x[b] - p.x[a];
    const double length = d.norm();
    if (length < 1e-12) continue;
    const Vector3d correction = ((length - link.rest_length) / (length * (wa + wb))) * d;
    p.x[a] += wa * correction;
    p.x[b] -= wb * correction;
    touched_[a] = touched_[b] = 1;
  }
}

std::uint64_t ContactLayer::pair_key(const Pair& pair) {
  return (std::uint64_t(std::uint32_t(pair.node)) << 32) | std::uint32_t(pair.face);
}

bool ContactLayer::is_tangled(const Pair& pair) const {
  const auto it = crossing_steps_.find(pair_key(pair));
  return it != crossing_steps_.end() && it->second >= kTangleSteps;
}

// A pair whose crossing had to be undone in many consecutive steps is pulled through the
// face by the cloth itself: it is tangled (an earlier crossing was missed, e.g. edge through
// edge). Forcing it back every step would fight the links forever, so from then on it only
// repels on its current side and the links may untangle it.
void ContactLayer::update_tangles() {
  std::sort(crossings_now_.begin(), crossings_now_.end());
  crossings_now_.erase(std::unique(crossings_now_.begin(), crossings_now_.end()), crossings_now_.end());
  // A tangled pair stays marked while it is still in contact; any other pair is forgotten
  // as soon as a step passes without an undone crossing.
  std::unordered_map<std::uint64_t, int> next;
  for (std::uint64_t key : crossings_now_) {
    const auto it = crossing_steps_.find(key);
    next[key] = it == crossing_steps_.end() ? 1 : std::min(it->second + 1, kTangleSteps);
  }
  crossing_steps_.swap(next);
}

// Positions far out (or not finite) would make the cell index floor(x / cell) overflow a long
// (undefined behaviour): refuse them first. The bound is far beyond any cloth that has not
// blown up, so normal steps see no difference.
void ContactLayer::check_cell_range(const ParticleView& p) const {
  const double limit = std::ldexp(1.0, 40) * cell_size_ - params_.layer_distance;  // 2^40 cells
  const auto check = [limit](const std::vector<Eigen::Vector3d>& positions) {
    for (size_t i = 0; i < positions.size(); ++i)
      if (!(positions[i].cwiseAbs().maxCoeff() < limit))  // false for NaN too
        throw SimulationError("the cloth blew up: node " + std::to_string(i) + " is at a position that is not "
                              "finite or too far out for the contact layer");
  };
  check(p.x);
  check(p.x_start);
}

// This step's pairs: those whose boxes overlap, a node's swept box (its start and end of the
// step) and a face's swept box grown by the layer distance, in the step's frame (spatial_hash.h,
// StepFrame), which finds the same pairs as the world's and keeps the boxes of a cloth falling
// as a whole small. They are taken from the pairs kept across steps (a superset while every
// node stays within its margin), found again when a node has left it: a cloth at rest keeps
// them for many steps. In the order of their ids, they are the same whenever that ran.
void ContactLayer::find_candidate_pairs(const ParticleView& p) {
  const double h = params_.layer_distance;
  check_cell_range(p);  // after this, every hash cell index fits a long with room to spare
  const StepFrame frame = step_frame(p.x_start, p.x, CrossingGuard::kMinimumMargin, frame_scratch_);
  if (!pair_references_.cover(p.x_start, p.x, frame)) find_kept_pairs(p, frame);
  const size_t n = p.x.size();
  node_boxes_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    node_boxes_[i] = Eigen::AlignedBox3d(p.x[i] - frame.end);
    node_boxes_[i].extend(p.x_start[i] - frame.start);
  }
  face_boxes_.resize(faces_.size());
  for (size_t f = 0; f < faces_.size(); ++f) {
    Eigen::AlignedBox3d box;
    for (int k : faces_[f]) box.extend(node_boxes_[size_t(k)]);
    box.min().array() -= h;
    box.max().array() += h;
    face_boxes_[f] = box;
  }
  pairs_.clear();
  for (const Pair& pair : kept_pairs_)
    if (face_boxes_[size_t(pair.face)].intersects(node_boxes_[size_t(pair.node)])) pairs_.push_back(pair);
  self_stats_.pairs += long(pairs_.size());
  self_stats_.kept_pairs += long(kept_pairs_.size());
}

// The kept pairs: a spatial hash of the faces' kept boxes, queried with the nodes'.
void ContactLayer::find_kept_pairs(const ParticleView& p, const StepFrame& frame) {
  const size_t n = p.x.size();
  pair_references_.take(p.x_start, p.x, frame, params_.broad_phase_margin);
  const std::vector<Vector3d>& reference = pair_references_.position;
  const std::vector<double>& margin = pair_references_.margin;
  kept_node_boxes_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    kept_node_boxes_[i] = Eigen::AlignedBox3d(reference[i]);
    kept_node_boxes_[i].min().array() -= margin[i];
    kept_node_boxes_[i].max().array() += margin[i];
  }
  const size_t face_count = faces_.size();
  kept_face_boxes_.resize(face_count);
  for (size_t f = 0; f < face_count; ++f) {
    Eigen::AlignedBox3d box;
    double grow = 0;
    for (int k : faces_[f]) {
      box.extend(reference[size_t(k)]);
      grow = std::max(grow, margin[size_t(k)]);
    }
    box.min().array() -= params_.layer_distance + grow;
    box.max().array() += params_.layer_distance + grow;
    kept_face_boxes_[f] = box;
  }
  face_hash_.build(kept_face_boxes_);
  ++self_stats_.broad_phases;

  // The nodes' queries in chunks on the step threads (parallel.h): joined in chunk order, the
  // pairs are those of one loop over the nodes.
  const int count = int(n);
  const long loop = ++query_loops_;
  pair_chunks_.start(count);
  const auto query = [&](int chunk, int thread) {
    std::vector<int>& seen_face =
        seen_face_.get(thread, loop, [&](std::vector<int>& seen) { seen.assign(face_count, -1); });
    std::vector<Pair>& out = pair_chunks_.chunks[size_t(chunk)];
    const auto [begin, end] = chunk_range(count, chunk);
    for (int i = begin; i < end; ++i) {
      const Eigen::AlignedBox3d& box = kept_node_boxes_[size_t(i)];
      const auto first = std::ptrdiff_t(out.size());
      face_hash_.for_each_candidate(box, [&](int f) {
        const auto& face = faces_[size_t(f)];
        if (seen_face[size_t(f)] == i || face[0] == i || face[1] == i || face[2] == i) return;
        seen_face[size_t(f)] = i;
        if (!kept_face_boxes_[size_t(f)].intersects(box)) return;
        out.push_back({i, f, near_in_rest(i, face)});
      });
      std::sort(out.begin() + first, out.end());
    }
  };
  for_each_chunk(count, query);
  pair_chunks_.join(kept_pairs_);
}

namespace {

/// Crossings up to this many layer distances deep are undone (see node_face_separation).
constexpr double kCrossingDepth = 2.0;

/// A node that must move `violation` metres apart from a face point (barycentric `bary`)
/// along `direction`.
struct Separation {
  Vector3d bary, direction;
  double violation;
  bool undoes_crossing = false;
};

/// The separation a node at x (x0 at the start of the step) needs from face (a, b, c)
/// (a0, b0, c0 at the start), or nothing when it is at least h away on the side it came from.
/// `use_history`: a crossing of the face during the step is undone. Off for pairs that are
/// neighbours in the flat cloth, whose relative side the links decide.
std::optional<Separation> node_face_separation(const Vector3d& x, const Vector3d& x0, const Vector3d& a,
                                               const Vector3d& b, const Vector3d& c, const Vector3d& a0,
                                               const Vector3d& b0, const Vector3d& c0, double h,
                                               bool use_history) {
  Vector3d normal = (b - a).cross(c - a), normal0 = (b0 - a0).cross(c0 - a0);
  if (normal.norm() < 1e-14 || normal0.norm() < 1e-14) return std::nullopt;
  normal.normalize();
  normal0.normalize();
  const double distance_now = (x - a).dot(normal), distance_start = (x0 - a0).dot(normal0);
  const bool sign_change = use_history && distance_start * distance_now < 0;
  if (!sign_change && std::abs(distance_now) >= h) return std::nullopt;  // far from the plane

  // Through the face (inside it at both ends of the step, not just beside it) and not deeper
  // than the crossing depth: back to the side it came from. Deeper nodes were not stopped in
  // time and are left to the links (pushing them back through would fight the links).
  if (sign_change && std::abs(distance_now) < kCrossingDepth * h) {
    Vector3d on_plane = plane_barycentric(x, a, b, c);
    if (on_plane.minCoeff() >= -0.05 && plane_barycentric(x0, a0, b0, c0).minCoeff() >= -0.05) {
      on_plane = on_plane.cwiseMax(0.0);
      on_plane /= on_plane.sum();
      const double side = distance_start > 0 ? 1.0 : -1.0;
      return Separation{on_plane, side * normal, h - side * distance_now, true};
    }
    if (std::abs(distance_now) >= h) return std::nullopt;  // passed beside the face
  }
  bool inside = false;
  const Vector3d bary = closest_barycentric(x, a, b, c, inside);
  const Vector3d gap = x - (bary[0] * a + bary[1] * b + bary[2] * c);
  const double distance = gap.norm();
  if (distance >= h) return std::nullopt;
  if (inside) {
    const double side = distance_now != 0 ? (distance_now > 0 ? 1.0 : -1.0) : (distance_start >= 0 ? 1.0 : -1.0);
    return Separation{bary, side * normal, h - side * distance_now};
  }
  if (distance < 1e-12) return std::nullopt;
  return Separation{bary, gap / distance, h - distance};  // near an edge or a corner
}

}  // namespace

// Narrow phase: keep every node at least `layer_distance` from every face it is not part of,
// on the side it came from (a sign change of its plane distance over the step, inside the
// face, is a crossing and is undone). Each violation is removed by a mass-weighted position
// projection; cloth–cloth Coulomb friction limits the tangential slip by μ times the normal
// correction (Bridson et al. 2002, §7.2).
void ContactLayer::resolve_self_collisions(ParticleView& p) {
  const double h = params_.layer_distance, mu = params_.cloth_friction;
  const Vector3d table_normal = params_.table_to_world.col(2);
  for (const Pair& pair : pairs_) {
    const size_t i = size_t(pair.node);
    const auto& face = faces_[size_t(pair.face)];
    const size_t ia = size_t(face[0]), ib = size_t(face[1]), ic = size_t(face[2]);
    const auto& w = p.inverse_mass;
    if (w[i] == 0 && w[ia] == 0 && w[ib] == 0 && w[ic] == 0) continue;
    if (p.exempt && ((*p.exempt)[i] || (*p.exempt)[ia] || (*p.exempt)[ib] || (*p.exempt)[ic])) continue;
    const bool sides_kept = params_.sides_from_guard && params_.crossing_guard;
    const bool tangled = !sides_kept && is_tangled(pair);
    const auto s = node_face_separation(p.x[i], p.x_start[i], p.x[ia], p.x[ib], p.x[ic], p.x_start[ia],
                                        p.x_start[ib], p.x_start[ic], h,
                                        sides_kept || (!pair.near_in_rest && !tangled));
    if (!s || s->violation <= 0) continue;
    if (s->undoes_crossing || tangled) crossings_now_.push_back(pair_key(pair));
    ++self_stats_.corrections;
    self_stats_.crossings_undone += s->undoes_crossing;
    self_stats_.tangled += tangled;
    const Vector3d& bary = s->bary;
    // relative tangential slip over the step, before the correction
    const Vector3d slip = (p.x[i] - p.x_start[i]) - bary[0] * (p.x[ia] - p.x_start[ia]) -
                          bary[1] * (p.x[ib] - p.x_start[ib]) - bary[2] * (p.x[ic] - p.x_start[ic]);
    const Vector3d tangential = slip - slip.dot(s->direction) * s->direction;
    const double slip_length = tangential.norm();
    Vector3d correction = s->violation * s->direction;
    if (slip_length > 0) correction -= tangential * (std::min(slip_length, mu * s->violation) / slip_length);
    // The node moves along the direction, the face against it: node k by c_k W_k λ, W_k its
    // inverse mass matrix and c_k its coefficient (1 for the node, −bary for the face's
    // vertices), with (Σ_k c_k² W_k) λ = correction. A node lying on the table may be
    // lifted off it (a layer landing on it), not pushed into it: W_k = w_k (I − n nᵀ) (it slides
    // along the table) or, by the rule before, 0.
    const std::array<size_t, 4> node{i, ia, ib, ic};
    const std::array<double, 4> share{1.0, bary[0], bary[1], bary[2]};  // |c_k|
    std::array<double, 4> weight{};
    std::array<bool, 4> slides{};
    double free_sum = 0, sliding_sum = 0;  // Σ c² w of the free nodes and of those sliding on the table
    for (int k = 0; k < 4; ++k) {
      const size_t q = node[size_t(k)];
      const double outward = (k == 0 ? 1.0 : -1.0) * s->direction.dot(table_normal);  // along c_k λ
      const bool into_table = on_table_[q] && outward < 0;
      weight[size_t(k)] = into_table && !params_.table_support_slides ? 0.0 : w[q];
      slides[size_t(k)] = into_table && params_.table_support_slides;
      (slides[size_t(k)] ? sliding_sum : free_sum) += share[size_t(k)] * share[size_t(k)] * weight[size_t(k)];
    }
    // λ = (Σ c² W)⁻¹ correction: Σ c² W = (free + sliding) I − sliding n nᵀ, so the part of the
    // correction along the table's normal is shared by the free nodes alone.
    if (free_sum + sliding_sum <= 0) continue;
    Vector3d lambda = correction / free_sum;
    if (sliding_sum > 0) {
      const double along_normal = correction.dot(table_normal);
      lambda = (correction - along_normal * table_normal) / (free_sum + sliding_sum);
      if (free_sum > 0) lambda += along_normal / free_sum * table_normal;
    }
    // A face vertex with a small barycentric weight would move by correction / weight when
    // the others cannot move (held, or lying on the table): cap every displacement at the
    // correction itself, leaving the rest to the next pass or step.
    const double largest_move =
        std::max({weight[0], share[1] * weight[1], share[2] * weight[2], share[3] * weight[3]}) * lambda.norm();
    const double allowed = correction.norm();
    if (largest_move > allowed) lambda *= allowed / largest_move;
    for (int k = 0; k < 4; ++k) {
      const size_t q = node[size_t(k)];
      Vector3d move = (k == 0 ? 1.0 : -1.0) * (share[size_t(k)] * weight[size_t(k)] * lambda);
      touched_[q] = 1;
      if (slides[size_t(k)]) {
        // What the table held back of a sliding node's share: the load its friction acts against.
        const double into = -move.dot(table_normal);
        load_[q] += std::max(0.0, into);
        move += into * table_normal;
      }
      p.x[q] += move;
      if (w[q] > 0) self_stats_.momentum_dt += move / w[q];
    }
    const Eigen::Matrix3d normal = s->direction * s->direction.transpose();
    for (size_t k : {i, ia, ib, ic}) self_normals_[k] += normal;
  }
}

// The layers on a node lying on the table press it on the table by what it held back of their
// corrections (load_, a displacement); Coulomb friction lets it slide over the step by no more
// than its tangential displacement shortened by μ × load, on top of the friction of its own
// weight (resolve_table_contact). Without it a sliding node would carry a heap's weight on a
// frictionless table.
void ContactLayer::resolve_load_friction(ParticleView& p) {
  const Vector3d normal = params_.table_to_world.col(2);
  const double mu = params_.table_friction;
  for (size_t i = 0; i < p.x.size(); ++i) {
    if (!on_table_[i] || load_[i] <= 0) continue;
    const Vector3d moved = p.x[i] - p.x_start[i];
    const Vector3d tangential = moved - moved.dot(normal) * normal;
    const double length = tangential.norm();
    if (length <= 0) continue;
    p.x[i] -= tangential * (std::min(length, mu * load_[i]) / length);
  }
}

namespace {

/// The face of the table box (inflated by the node radius, table frame) through which a node
/// moving from x0 to x got inside: the outward normal's axis (0, 1, 2) and sign.
/// A node that starts on or above the top face entered through the top; one that starts
/// beside the box (the part of the cloth hanging over an edge) through the side or bottom
/// face it crossed last (slab test); one already inside leaves through the nearest face.
std::pair<int, double> entry_face(const Vector3d& x0, const Vector3d& x, const Vector3d& lo,
                                  const Vector3d& hi, double top_tolerance) {
  if (x0.z() >= hi.z() - top_tolerance) return {2, 1.0};
  int axis = -1;
  double sign = 0, latest = -1;
  for (int k = 0; k < 3; ++k) {
    if (x0[k] < lo[k] && x[k] > x0[k]) {
      const double t = (lo[k] - x0[k]) / (x[k] - x0[k]);
      if (t > latest) latest = t, axis = k, sign = -1;
    } else if (x0[k] > hi[k] && x[k] < x0[k]) {
      const double t = (x0[k] - hi[k]) / (x0[k] - x[k]);
      if (t > latest) latest = t, axis = k, sign = 1;
    }
  }
  if (axis >= 0) return {axis, sign};
  Vector3d normal;
  nearest_face(x, lo, hi, normal);
  normal.cwiseAbs().maxCoeff(&axis);
  return {axis, normal[axis]};
}

}  // namespace

// The load (a normal impulse per unit mass, m/s) friction on the table's top acts against for a
// node with a squeezed link (find_squeezed_nodes): the part of the step's normal impulse that
// the motion before the backend's link solve asks for (gravity, the fabric's forces, the
// gripper), never more. `top`: the top face's height in the table frame.
double ContactLayer::squeezed_node_load(const ParticleView& p, size_t i, const Vector3d& x_start, double top,
                                        double normal_impulse, double dt) const {
  const Vector3d predicted = params_.table_to_world.transpose() * (*p.x_predicted)[i];
  const double predicted_impulse = std::max(x_start.z() - predicted.z(), top - predicted.z()) / dt;
  return std::clamp(predicted_impulse, 0.0, normal_impulse);
}

// The table is a box (top face z = 0 in the table frame) with exact Coulomb friction at the
// velocity level on whichever face a node touches: the normal impulse (per unit mass)
// j_n = max(−u_n, δ/dt) cancels the approach (u = Δx/dt, δ the penetration); the tangential
// velocity u_t is set to zero if |u_t| ≤ μ j_n (static friction) and otherwise shortened by
// μ j_n (sliding friction). The step's displacement is redone with the corrected velocity so
// no creep is left (Bridson et al. 2002, §7.2). The sides matter once part of the cloth hangs
// over an edge: a hanging node pulled back towards the table must meet the side face, not
// be lifted onto the top (and frozen there by a huge normal impulse, tearing the cloth).
int ContactLayer::resolve_table_contact(ParticleView& p, double dt) {
  int edge_contacts = 0;
  const Eigen::Matrix3d& R = params_.table_to_world;
  const double r = params_.node_radius, mu = params_.table_friction;
  const Vector3d hi(params_.table_half_size[0] + r, params_.table_half_size[1] + r, r);
  const Vector3d lo(-hi.x(), -hi.y(), -params_.table_thickness - r);
  for (size_t i = 0; i < p.x.size(); ++i) {
    if (p.inverse_mass[i] == 0 || on_table_[i]) continue;  // held by the gripper, or done
    Vector3d x = R.transpose() * p.x[i];
    if ((x.array() <= lo.array()).any() || (x.array() >= hi.array()).any()) {
      // Beside the box (hanging over an edge) within two edge lengths: its links may wrap the rim.
      const Vector3d top_lo(lo.x() + r, lo.y() + r, lo.z() + r), top_hi(hi.x() - r, hi.y() - r, 0.0);
      const bool above_top = box_region(x, top_lo, top_hi) == kTopRegion;
      edge_contacts += !above_top && (x - closest_box_point(x, top_lo, top_hi)).norm() < 2 * cell_size_;
      continue;
    }
    const Vector3d x_start = R.transpose() * p.x_start[i];
    const auto [axis, sign] = entry_face(x_start, x, lo, hi, 0.5 * r);
    const Vector3d normal = sign * Vector3d::Unit(axis);
    const double face = sign > 0 ? hi[axis] : lo[axis];
    const Vector3d u = (x - x_start) / dt;
    const double penetration = sign * (face - x[axis]);
    const double normal_impulse = std::max(-u.dot(normal), penetration / dt);
    const bool squeezed_on_top = squeezed_[i] && axis == 2 && sign > 0;
    const double load = squeezed_on_top ? squeezed_node_load(p, i, x_start, face, normal_impulse, dt) : normal_impulse;
    Vector3d tangential = u - u.dot(normal) * normal;
    const double speed = tangential.norm();
    if (speed <= mu * load) tangential.setZero();
    else tangential *= 1 - mu * load / speed;
    x = x_start + tangential * dt;
    x[axis] = face;
    p.x[i] = R * x;
    touched_[i] = 1;
    on_table_[i] = axis == 2 && sign > 0;
    // at the edge: on a side, or on the top within two edge lengths of a side
    const double to_side = std::min(hi.x() - std::abs(x.x()), hi.y() - std::abs(x.y()));
    edge_contacts += !on_table_[i] || to_side < 2 * cell_size_;
  }
  return edge_contacts;
}

namespace {

/// The projector onto the directions orthogonal to every contact normal n summed in N = Σ n nᵀ.
Eigen::Matrix3d free_directions(const Eigen::Matrix3d& normals) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(normals);
  Eigen::Matrix3d projector = Eigen::Matrix3d::Zero();
  for (int k = 0; k < 3; ++k)
    if (eigen.eigenvalues()[k] < 1e-3) projector += eigen.eigenvectors().col(k) * eigen.eigenvectors().col(k).transpose();
  return projector;
}

}  // namespace

// What the stretch solve may do at the table. Alternating a free solve with the contact does
// not converge: the solve cuts the corner (moves nodes into the box), the contact pushes them
// back out and restores the strain (measured at 40²: 2–4 % after each solve, 14–18 % after the
// contact). So the solve gets the contacts as constraints on the motion: a node within a
// quarter of the node radius of its contact distance slides along the box's surface there
// (top, side, rim or corner: the normal from the box's closest point), and a link wrapping the
// rim is measured over its contact point as over a pulley (FastProjection::set_pulley).
// Fixing the nodes on the top instead (as static friction would) locked the links at the
// table's corner and left the strain there.
void ContactLayer::contact_freedom(const ParticleView& p, const std::vector<Eigen::Matrix3d>* self_normals) {
  const size_t n = p.x.size();
  const Eigen::Matrix3d& R = params_.table_to_world;
  const double r = params_.node_radius, near = 0.25 * r;
  const Vector3d hi(params_.table_half_size[0], params_.table_half_size[1], 0.0);
  const Vector3d lo(-hi.x(), -hi.y(), -params_.table_thickness);
  contact_normals_.assign(n, Eigen::Matrix3d::Zero());
  freedom_.assign(n, Eigen::Matrix3d::Identity());
  for (size_t i = 0; i < n; ++i) {
    const Vector3d x = R.transpose() * p.x[i];
    const Vector3d offset = x - closest_box_point(x, lo, hi);
    const double distance = offset.norm();
    if (distance > r + near) continue;
    Vector3d normal;
    if (distance > 1e-12) normal = offset / distance;
    else nearest_face(x, lo, hi, normal);
    contact_normals_[i] += (R * normal) * (R * normal).transpose();
  }
  projection_->clear_pulleys();
  for (size_t k = 0; k < projection_links_.size(); ++k) {
    const Link& link = round_links_[size_t(projection_links_[k])];
    const Vector3d xa = R.transpose() * p.x[size_t(link.a)], xb = R.transpose() * p.x[size_t(link.b)];
    const int region_a = box_region(xa, lo, hi), region_b = box_region(xb, lo, hi);
    if (region_a == region_b && sees_one_face(region_a)) continue;
    const Eigen::AlignedBox3d segment_box(xa.cwiseMin(xb), xa.cwiseMax(xb));
    if (!segment_box.intersects(Eigen::AlignedBox3d(lo.array() - r - near, hi.array() + r + near))) continue;
    const Vector3d point = xa + closest_segment_parameter(xa, xb, lo, hi) * (xb - xa);
    const Vector3d on_box = closest_box_point(point, lo, hi), offset = point - on_box;
    if (offset.norm() > r + near || offset.norm() < 1e-12) continue;
    projection_->set_pulley(k, R * (on_box + r * offset.normalized()));
  }
  if (self_normals)
    for (size_t i = 0; i < n; ++i) contact_normals_[i] += (*self_normals)[i];
  for (size_t i = 0; i < n; ++i)
    if (!contact_normals_[i].isZero()) freedom_[i] = free_directions(contact_normals_[i]);
}

// Node contact alone lets a link cut the table's rim: a cloth draped over an edge then hangs
// from links stretched across the rim instead of lying on it, and the corners of a small
// table, where the whole hanging flap pulls on a few links, overstretched them by 35 % at
// 60 × 60 nodes (and more, the finer the mesh). Here the rim pushes back on the link itself:
// the closest point p(t) = (1 − t) a + t b of a segment to the box, if nearer than the node
// radius, moves out along the normal (from the box's closest point, the bisector at a rim) by
// the missing distance, split between the ends by their barycentric weight and inverse mass
// (the edge–edge response of Bridson et al. 2002, §7.1, against a fixed edge). Only segments
// whose ends see different faces of the box can pass closer than both ends; a link lying on
// the top or hanging beside one side is left to the node contact.
void ContactLayer::resolve_rim_contact(ParticleView& p) {
  const Eigen::Matrix3d& R = params_.table_to_world;
  const double r = params_.node_radius;
  const Vector3d hi(params_.table_half_size[0], params_.table_half_size[1], 0.0);
  const Vector3d lo(-hi.x(), -hi.y(), -params_.table_thickness);
  for (const Link& link : rim_links_) {
    const size_t a = size_t(link.a), b = size_t(link.b);
    const double wa = p.inverse_mass[a], wb = p.inverse_mass[b];
    if (wa + wb == 0) continue;
    const Vector3d xa = R.transpose() * p.x[a], xb = R.transpose() * p.x[b];
    const int region_a = box_region(xa, lo, hi), region_b = box_region(xb, lo, hi);
    if (region_a == region_b && sees_one_face(region_a)) continue;
    const Eigen::AlignedBox3d segment_box(xa.cwiseMin(xb), xa.cwiseMax(xb));
    if (!segment_box.intersects(Eigen::AlignedBox3d(lo.array() - r, hi.array() + r))) continue;
    double t = closest_segment_parameter(xa, xb, lo, hi);
    Vector3d point = xa + t * (xb - xa);
    const Vector3d offset = point - closest_box_point(point, lo, hi);
    const double distance = offset.norm();
    if (distance >= r) continue;
    Vector3d normal;
    double missing;
    if (distance > 1e-12) {
      normal = offset / distance;
      missing = r - distance;
    } else {  // through the box (across a corner): out of the face nearest the inside part's middle
      t = middle_inside(xa, xb, lo, hi);
      point = xa + t * (xb - xa);
      missing = r + nearest_face(point, lo, hi, normal);
    }
    const double share = (1 - t) * (1 - t) * wa + t * t * wb;
    if (share <= 0) continue;
    const Vector3d push = (missing / share) * normal;
    p.x[a] += R * ((1 - t) * wa * push);
    p.x[b] += R * (t * wb * push);
    touched_[a] = touched_[b] = 1;
  }
}

}  // namespace clothloop::sim_detail
