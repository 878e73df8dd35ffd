#include "contact_layer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <climits>
#include <numeric>

namespace clothloop::sim_detail {
namespace {

using Eigen::Vector3d;

/// Closest point of triangle (a, b, c) to p, as barycentric weights (Ericson, Real-Time
/// Collision Detection, §5.1.5).
Vector3d closest_barycentric(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double t = d1 / (d1 - d3);
    return {1 - t, t, 0};
  }
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double t = d2 / (d2 - d6);
    return {1 - t, 0, t};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - t, t};
  }
  const double denom = 1 / (va + vb + vc);
  return {1 - (vb + vc) * denom, vb * denom, vc * denom};
}

/// Closest points of segments p0p1 and q0q1: parameters (s, u) in [0, 1] (Ericson §5.1.9).
Eigen::Vector2d closest_segment_parameters(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0,
                                           const Vector3d& q1) {
  const Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  if (a <= 1e-30 && e <= 1e-30) return {0, 0};
  double s, u;
  if (a <= 1e-30) {
    s = 0;
    u = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-30) {
      u = 0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      u = (b * s + f) / e;
      if (u < 0) {
        u = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (u > 1) {
        u = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return {s, u};
}

/// Separation the CCD response restores, as a fraction of the layer distance: enough that
/// the pair is not coplanar again at the start of the next step; proximity does the rest.
constexpr double kCollisionTarget = 0.1;
/// Distance (m) at the instant of coplanarity below which a pair counts as colliding.
constexpr double kCollisionThickness = 1e-5;
/// Candidate list slack (m) for a slow cloth, and what counts as slow: largest node move
/// per step (m).
constexpr double kListSlack = 0.004;
constexpr double kSlowStep = 0.001;
/// Consecutive steps of collisions after which a pair counts as tangled, and how many steps
/// it is then released for.
constexpr int kTangleSteps = 5;
constexpr int kReleaseSteps = 120;
/// Relative stretch of a link beyond which its nodes leave self-collision for the step.
constexpr double kReleaseStretch = 0.5;
/// Fail-safe rounds (impact zones only grow, so this bounds the work).
constexpr int kMaxZoneRounds = 64;

/// The cubic f(t) = (B(t) × C(t)) · P(t) with B, C, P linear in t (B = B0 + t·dB ...):
/// zero when the four points of a vertex–face or edge–edge pair are coplanar (Provot 1997).
struct Cubic {
  double c[4];
  double operator()(double t) const { return ((c[3] * t + c[2]) * t + c[1]) * t + c[0]; }
};
Cubic coplanarity_cubic(const Vector3d& B0, const Vector3d& dB, const Vector3d& C0, const Vector3d& dC,
                        const Vector3d& P0, const Vector3d& dP) {
  const Vector3d N0 = B0.cross(C0), N1 = B0.cross(dC) + dB.cross(C0), N2 = dB.cross(dC);
  return {{N0.dot(P0), N0.dot(dP) + N1.dot(P0), N1.dot(dP) + N2.dot(P0), N2.dot(dP)}};
}

/// Times in [0, 1] where f changes sign (or reaches zero from a non-zero value), ascending;
/// each with the sign of f just before it. Monotone pieces between the critical points are
/// bracketed and refined by bisection, so no root is lost to a poor Newton start.
int roots_in_unit_interval(const Cubic& f, double* roots, double* sign_before) {
  double knots[4] = {0, 0, 0, 1};
  int k = 1;
  // critical points: f'(t) = 3 c3 t² + 2 c2 t + c1
  const double a = 3 * f.c[3], b = 2 * f.c[2], c = f.c[1];
  if (std::abs(a) > 1e-300) {
    const double disc = b * b - 4 * a * c;
    if (disc > 0) {
      const double sq = std::sqrt(disc), q = -0.5 * (b + (b >= 0 ? sq : -sq));
      double t1 = q / a, t2 = q != 0 ? c / q : t1;
      if (t1 > t2) std::swap(t1, t2);
      if (t1 > 0 && t1 < 1) knots[k++] = t1;
      if (t2 > 0 && t2 < 1 && t2 != t1) knots[k++] = t2;
    }
  } else if (std::abs(b) > 1e-300) {
    const double t1 = -c / b;
    if (t1 > 0 && t1 < 1) knots[k++] = t1;
  }
  knots[k++] = 1;
  int count = 0;
  double fa = f(knots[0]);
  for (int i = 0; i + 1 < k; ++i) {
    double lo = knots[i], hi = knots[i + 1];
    const double flo = fa, fhi = f(hi);
    fa = fhi;
    // A zero at the start of a piece is either the start of the step (coplanar already: no
    // crossing during this step) or was reported as the end of the previous piece.
    if (flo == 0) continue;
    const double side = flo > 0 ? 1.0 : -1.0;
    if (fhi != 0) {
      if ((fhi > 0) == (side > 0)) continue;  // no sign change on this monotone piece
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi), fm = f(mid);
        if (fm != 0 && (fm > 0) == (side > 0)) lo = mid;
        else hi = mid;
      }
    }
    roots[count] = hi;
    sign_before[count] = side;
    ++count;
  }
  return count;
}

}  // namespace

ContactLayer::ContactLayer(std::vector<std::array<int, 3>> faces, std::vector<Vector3d> rest_positions,
                           double cell_size, ContactParams params)
    : faces_(std::move(faces)), rest_(std::move(rest_positions)), cell_size_(cell_size), params_(params) {
  for (const auto& f : faces_)
    for (int k = 0; k < 3; ++k) {
      const int a = f[size_t(k)], b = f[size_t((k + 1) % 3)];
      edges_.push_back({std::min(a, b), std::max(a, b)});
    }
  std::sort(edges_.begin(), edges_.end());
  edges_.erase(std::unique(edges_.begin(), edges_.end()), edges_.end());
}

void ContactLayer::apply(ParticleView p, double dt, double velocity_scale) {
  const size_t n = p.x.size();
  stats_ = {};
  touched_.assign(n, 0);
  on_table_.assign(n, 0);
  // The table first, so nodes lying on it can carry the layers above them: the
  // self-collision passes never push them into the table (project), the upper layer moves
  // instead. A last table pass catches other nodes the passes pushed into the table.
  if (params_.table_contact) resolve_table_contact(p, dt);
  if (params_.self_collision && !faces_.empty()) {
    weight_ = p.inverse_mass;
    held_.assign(n, 0);
    for (size_t i = 0; i < n; ++i) held_[i] = p.inverse_mass[i] == 0;
    if (candidates_stale(p)) find_candidate_pairs(p);
    collided_now_.clear();
    mark_overstretched(p);
    // CCD passes: the first tests every candidate, later ones only pairs with a node moved
    // (or a collision found) by the previous pass: the others' verdict cannot have changed.
    auto collision_passes = [&]() {
      int found = 0;
      for (int k = 0; k < params_.ccd_iterations; ++k) {
        found = detect_collisions(p, true);
        stats_.collisions += found;
        if (found == 0) break;
      }
      return found;
    };
    // Proximity first, on start-of-step geometry (crossing-free, so its normals are
    // reliable), interleaved with passes over the cloth's links so the two agree when the
    // step ends (a hard contact projection after the link solve would leave stretched or
    // crushed links, which the next step's link solve turns into velocity: pops).
    // Without any contact there is nothing to reconcile: no extra link passes (they would
    // hold nodes lying on the table, which do not move in them, and change a free cloth).
    build_proximity(p);
    if (!proximity_.empty())
      for (int k = 0; k < params_.self_iterations; ++k) {
        resolve_proximity(p);
        if (!links_.empty()) solve_links(p);
      }
    // Then CCD over the whole step, the valve, and the fail-safe.
    dirty_.assign(n, 1);
    before_collisions_ = p.x;
    if (collision_passes() > 0 || !collided_now_.empty()) release_overstretched(p);
    if (collision_passes() > 0) impact_zones(p);
    update_tangles();
    if (params_.table_contact) resolve_table_contact(p, dt);
  }
  // Velocities follow the corrected displacement (v = scale · Δx / dt); a node resting on the
  // table keeps no velocity into it.
  const Vector3d table_normal = params_.table_to_world.col(2);
  for (size_t i = 0; i < n; ++i) {
    if (!touched_[i]) continue;
    p.v[i] = velocity_scale * (p.x[i] - p.x_start[i]) / dt;
    if (on_table_[i]) {
      const double vn = p.v[i].dot(table_normal);
      if (vn < 0) p.v[i] -= vn * table_normal;
    }
  }
}

// Broad phase: spatial hashes (cell = typical edge length, buckets by counting sort) of the
// faces' and the edges' swept boxes (start and end of the step, grown by the layer distance
// plus the proximity push and the list's slack), queried with the nodes' and the edges'
// swept boxes.
bool ContactLayer::candidates_stale(const ParticleView& p) const {
  if (list_positions_.size() != p.x.size()) return true;
  const double limit = 0.5 * list_slack_;
  for (size_t i = 0; i < p.x.size(); ++i)
    if ((p.x[i] - list_positions_[i]).cwiseAbs().maxCoeff() > limit ||
        (p.x_start[i] - list_positions_[i]).cwiseAbs().maxCoeff() > limit)
      return true;
  return false;
}

void ContactLayer::find_candidate_pairs(const ParticleView& p) {
  // The list stays valid while no node is farther than half the slack from where it was
  // built (the other half is left for the corrections of a step). A slow cloth (settling)
  // gets a generous slack and keeps its list for many steps; a fast one is rebuilt every
  // step, with no slack, since a slack would not save a rebuild anyway.
  double fastest = 0;
  for (size_t i = 0; i < p.x.size(); ++i) fastest = std::max(fastest, (p.x[i] - p.x_start[i]).cwiseAbs().maxCoeff());
  list_slack_ = fastest < kSlowStep ? kListSlack : 0.0;
  list_positions_ = p.x;
  const double margin = params_.layer_distance + params_.max_push + 2 * list_slack_, inv = 1.0 / cell_size_;
  auto cell = [&](double v) { return long(std::floor(v * inv)); };
  auto swept = [&](int node) {
    Eigen::AlignedBox3d box(p.x_start[size_t(node)]);
    box.extend(p.x[size_t(node)]);
    return box;
  };
  size_t buckets = 1;
  auto bucket_of = [&](long ix, long iy, long iz) {
    return size_t((std::uint64_t(ix) * 73856093u) ^ (std::uint64_t(iy) * 19349663u) ^ (std::uint64_t(iz) * 83492791u)) &
           (buckets - 1);
  };
  auto for_each_cell = [&](const Eigen::AlignedBox3d& box, auto&& visit) {
    for (long ix = cell(box.min().x()); ix <= cell(box.max().x()); ++ix)
      for (long iy = cell(box.min().y()); iy <= cell(box.max().y()); ++iy)
        for (long iz = cell(box.min().z()); iz <= cell(box.max().z()); ++iz) visit(bucket_of(ix, iy, iz));
  };
  // Hashes boxes_ (bucket contents in item order: deterministic). Each box's cell range is
  // computed once and reused by the counting and the filling pass.
  auto build_hash = [&]() {
    ranges_.resize(boxes_.size());
    size_t entries = 0;
    for (size_t k = 0; k < boxes_.size(); ++k) {
      auto& r = ranges_[k];
      for (int d = 0; d < 3; ++d) {
        r[size_t(d)] = cell(boxes_[k].min()[d]);
        r[size_t(d + 3)] = cell(boxes_[k].max()[d]);
      }
      entries += size_t((r[3] - r[0] + 1) * (r[4] - r[1] + 1) * (r[5] - r[2] + 1));
    }
    buckets = 1;
    while (buckets < entries) buckets *= 2;
    auto for_each_range_cell = [&](const std::array<long, 6>& r, auto&& visit) {
      for (long ix = r[0]; ix <= r[3]; ++ix)
        for (long iy = r[1]; iy <= r[4]; ++iy)
          for (long iz = r[2]; iz <= r[5]; ++iz) visit(bucket_of(ix, iy, iz));
    };
    bucket_start_.assign(buckets + 1, 0);
    for (const auto& r : ranges_) for_each_range_cell(r, [&](size_t b) { ++bucket_start_[b + 1]; });
    for (size_t b = 0; b < buckets; ++b) bucket_start_[b + 1] += bucket_start_[b];
    bucket_items_.resize(entries);
    bucket_fill_.assign(bucket_start_.begin(), bucket_start_.end() - 1);
    for (size_t k = 0; k < ranges_.size(); ++k)
      for_each_range_cell(ranges_[k], [&](size_t b) { bucket_items_[bucket_fill_[b]++] = int(k); });
  };
  // node–face
  const size_t face_count = faces_.size();
  boxes_.resize(face_count);
  for (size_t f = 0; f < face_count; ++f) {
    Eigen::AlignedBox3d box = swept(faces_[f][0]);
    box.extend(swept(faces_[f][1]));
    box.extend(swept(faces_[f][2]));
    box.min().array() -= margin;
    box.max().array() += margin;
    boxes_[f] = box;
  }
  build_hash();
  node_faces_.clear();
  seen_.assign(std::max(face_count, edges_.size()), -1);
  active_.assign(p.x.size(), 0);
  std::vector<double>& sweep = sweep_;
  sweep.resize(p.x.size());
  for (size_t i = 0; i < p.x.size(); ++i) sweep[i] = (p.x[i] - p.x_start[i]).norm();
  for (int i = 0; i < int(p.x.size()); ++i) {
    const Eigen::AlignedBox3d box = swept(i);
    for_each_cell(box, [&](size_t b) {
      for (size_t e = bucket_start_[b]; e < bucket_start_[b + 1]; ++e) {
        const int f = bucket_items_[e];
        const auto& face = faces_[size_t(f)];
        if (seen_[size_t(f)] == i || face[0] == i || face[1] == i || face[2] == i) continue;
        seen_[size_t(f)] = i;
        if (!boxes_[size_t(f)].intersects(box)) continue;
        node_faces_.push_back({i, f});
        // Nodes near another part of the cloth (or moving fast relative to it) are "active":
        // only edges with an active end take part in the edge–edge search.
        if (active_[size_t(i)] && active_[size_t(face[0])] && active_[size_t(face[1])] && active_[size_t(face[2])]) continue;
        const double reach = margin + sweep[size_t(i)] + std::max({sweep[size_t(face[0])], sweep[size_t(face[1])], sweep[size_t(face[2])]});
        const auto& xs = p.x_start;
        const Vector3d b0 = closest_barycentric(xs[size_t(i)], xs[size_t(face[0])], xs[size_t(face[1])], xs[size_t(face[2])]);
        const double d0 = (xs[size_t(i)] - (b0[0] * xs[size_t(face[0])] + b0[1] * xs[size_t(face[1])] + b0[2] * xs[size_t(face[2])])).norm();
        if (d0 < reach) active_[size_t(i)] = active_[size_t(face[0])] = active_[size_t(face[1])] = active_[size_t(face[2])] = 1;
      }
    });
  }

  // edge–edge, among the edges with an active end
  const size_t edge_count = edges_.size();
  boxes_.resize(edge_count);
  for (size_t e = 0; e < edge_count; ++e) {
    Eigen::AlignedBox3d box = swept(edges_[e][0]);
    box.extend(swept(edges_[e][1]));
    box.min().array() -= margin / 2;
    box.max().array() += margin / 2;
    boxes_[e] = box;
  }
  build_hash();
  edge_edges_.clear();
  seen_.assign(edge_count, -1);
  for (int a = 0; a < int(edge_count); ++a) {
    const auto& ea = edges_[size_t(a)];
    if (!active_[size_t(ea[0])] && !active_[size_t(ea[1])]) continue;
    for_each_cell(boxes_[size_t(a)], [&](size_t b) {
      for (size_t e = bucket_start_[b]; e < bucket_start_[b + 1]; ++e) {
        const int c = bucket_items_[e];
        if (c == a || seen_[size_t(c)] == a) continue;
        seen_[size_t(c)] = a;
        const auto& ec = edges_[size_t(c)];
        // each pair once: the lower index asks, unless only the higher one is active
        if (c < a && (active_[size_t(ec[0])] || active_[size_t(ec[1])])) continue;
        if (ea[0] == ec[0] || ea[0] == ec[1] || ea[1] == ec[0] || ea[1] == ec[1]) continue;
        if (!boxes_[size_t(a)].intersects(boxes_[size_t(c)])) continue;
        edge_edges_.push_back({a, c});
      }
    });
  }
}

// Mass-weighted projection of one unilateral constraint C = Σ α_k x_k · n ≥ target (a
// position-based inelastic impulse). With `friction`, the pair's relative tangential slip
// over the step is reduced by up to μ times the normal correction (Coulomb, Bridson §7.2).
bool ContactLayer::project(ParticleView& p, const int* nodes, const double* coefficients, int count,
                           const Vector3d& direction, double target, bool friction) {
  double constraint = 0;
  for (int k = 0; k < count; ++k) constraint += coefficients[k] * p.x[size_t(nodes[k])].dot(direction);
  const double violation = target - constraint;
  if (violation <= 0) return true;
  Vector3d correction = violation * direction;
  if (friction) {
    Vector3d slip = Vector3d::Zero();
    for (int k = 0; k < count; ++k)
      slip += coefficients[k] * (p.x[size_t(nodes[k])] - p.x_start[size_t(nodes[k])]);
    const Vector3d tangential = slip - slip.dot(direction) * direction;
    const double slip_length = tangential.norm();
    if (slip_length > 0)
      correction -= tangential * (std::min(slip_length, params_.cloth_friction * violation) / slip_length);
  }
  // Effective inverse masses: a node lying on the table cannot be pushed into it (it carries
  // the layers above), but it can be lifted off it or pushed sideways by another layer.
  const Vector3d table_normal = params_.table_to_world.col(2);
  const double correction_up = correction.dot(table_normal);
  double w[4], denominator = 0;
  for (int k = 0; k < count; ++k) {
    const size_t node = size_t(nodes[k]);
    w[k] = weight_[node];
    if (on_table_[node] && coefficients[k] * correction_up < 0) w[k] = 0;
    denominator += coefficients[k] * coefficients[k] * w[k];
  }
  if (denominator <= 0) return false;
  Vector3d step = correction / denominator;
  // A node with a small coefficient would move by correction / coefficient when the others
  // cannot move (held, or lying on the table): cap every displacement at the correction
  // itself, leaving the rest to the next pass or step.
  double largest = 0;
  for (int k = 0; k < count; ++k) largest = std::max(largest, std::abs(coefficients[k]) * w[k]);
  const double largest_move = largest * step.norm(), allowed = correction.norm();
  bool complete = true;
  if (largest_move > allowed) {
    step *= allowed / largest_move;
    complete = false;
  }
  for (int k = 0; k < count; ++k) {
    const size_t node = size_t(nodes[k]);
    if (w[k] == 0 || coefficients[k] == 0) continue;
    p.x[node] += coefficients[k] * w[k] * step;
    touched_[node] = 1;
  }
  return complete;
}

// Proximity (Bridson §7.1), after the CCD passes made the step free of crossings: every
// candidate pair closer than h (at the start or now) is pushed apart along its current
// separation — the current side is the true side, since nothing crossed — to h, or to
// d_start + max_push when it began deeper, so a layer pressed closer than h relaxes over
// several steps instead of popping. The closest points are recomputed in every pass, so a
// node sliding past a vertex or around a fold follows the true distance instead of a
// half-space frozen at the start of the step.
namespace {

double node_face_distance(const std::vector<Vector3d>& at, int node, const std::array<int, 3>& f, Vector3d* bary,
                          Vector3d* gap) {
  const Vector3d &q = at[size_t(node)], &a = at[size_t(f[0])], &b = at[size_t(f[1])], &c = at[size_t(f[2])];
  *bary = closest_barycentric(q, a, b, c);
  *gap = q - ((*bary)[0] * a + (*bary)[1] * b + (*bary)[2] * c);
  return gap->norm();
}

double edge_edge_distance(const std::vector<Vector3d>& at, const std::array<int, 2>& ea, const std::array<int, 2>& eb,
                          Eigen::Vector2d* su, Vector3d* gap) {
  const Vector3d &p0 = at[size_t(ea[0])], &p1 = at[size_t(ea[1])], &q0 = at[size_t(eb[0])], &q1 = at[size_t(eb[1])];
  *su = closest_segment_parameters(p0, p1, q0, q1);
  *gap = (q0 + (*su)[1] * (q1 - q0)) - (p0 + (*su)[0] * (p1 - p0));
  return gap->norm();
}

}  // namespace

// Proximity (Bridson §7.1): every candidate pair closer than h at the start of the step, or
// predicted (linearly, along the start direction) to come closer by its end, gets a
// constraint along its start-of-step separation — reliable, because the start is free of
// crossings — asking for h at the end of the step, or d_start + max_push when it began
// deeper, so a layer pressed closer than h relaxes over several steps instead of popping.
// A pair predicted to end more than h past its start plane has slid past (around a vertex,
// a fold) rather than approached: the frozen half-space would yank it back, so CCD judges it.
void ContactLayer::build_proximity(const ParticleView& p) {
  const double h = params_.layer_distance;
  proximity_.clear();
  auto add = [&](std::uint64_t key, const std::array<int, 4>& nodes, const std::array<double, 4>& coefficients,
                 const Vector3d& gap) {
    const double d0 = gap.norm();
    if (d0 < 1e-9 || d0 >= h + params_.max_push + 4 * h) return;
    if (is_released(key) || any_overstretched(nodes.data())) return;
    const Vector3d direction = gap / d0;
    double end = 0;
    for (int k = 0; k < 4; ++k) end += coefficients[size_t(k)] * p.x[size_t(nodes[size_t(k)])].dot(direction);
    if (end >= h || end < -h) return;
    proximity_.push_back({nodes, coefficients, direction, std::min(h, d0 + params_.max_push)});
  };
  Vector3d bary, gap;
  Eigen::Vector2d su;
  for (const NodeFace& pair : node_faces_) {
    const auto& f = faces_[size_t(pair.face)];
    node_face_distance(p.x_start, pair.node, f, &bary, &gap);
    add((std::uint64_t(pair.node) << 32) | std::uint32_t(pair.face), {pair.node, f[0], f[1], f[2]},
        {1, -bary[0], -bary[1], -bary[2]}, gap);
  }
  for (const EdgeEdge& pair : edge_edges_) {
    const auto& ea = edges_[size_t(pair.edge_a)];
    const auto& eb = edges_[size_t(pair.edge_b)];
    edge_edge_distance(p.x_start, ea, eb, &su, &gap);
    // End-point cases are vertex–edge proximities, which the node–face pairs already cover.
    if (su[0] <= 0 || su[0] >= 1 || su[1] <= 0 || su[1] >= 1) continue;
    add((std::uint64_t(1) << 63) | (std::uint64_t(pair.edge_a) << 32) | std::uint32_t(pair.edge_b),
        {ea[0], ea[1], eb[0], eb[1]}, {-(1 - su[0]), -su[0], 1 - su[1], su[1]}, gap);
  }
}

// One Gauss–Seidel pass over the proximity constraints, with cloth–cloth friction.
void ContactLayer::resolve_proximity(ParticleView& p) {
  for (const Constraint& c : proximity_) {
    project(p, c.nodes.data(), c.coefficients.data(), 4, c.direction, c.target, true);
    ++stats_.proximity_corrections;
  }
}

bool ContactLayer::is_released(std::uint64_t key) const {
  if (released_.empty()) return false;
  const auto it = std::lower_bound(released_.begin(), released_.end(), std::pair<std::uint64_t, int>{key, INT_MIN});
  return it != released_.end() && it->first == key;
}

// Tangle release. A pair that needs a collision response in many consecutive steps is not
// approaching: it is already tangled (an earlier crossing was missed, or the cloth was
// loaded tangled), and the cloth pulls it through every step. Holding it would fight the
// links forever (stretch, pops, blow-ups), so it is released — ignored by CCD — for a while,
// and the links may pull it back to its right side. Sorted vectors keep this deterministic.
void ContactLayer::update_tangles() {
  std::sort(collided_now_.begin(), collided_now_.end());
  collided_now_.erase(std::unique(collided_now_.begin(), collided_now_.end()), collided_now_.end());
  std::vector<std::pair<std::uint64_t, int>> streak, released;
  for (const auto& [key, left] : released_)
    if (left > 1) released.push_back({key, left - 1});
  size_t j = 0;
  for (std::uint64_t key : collided_now_) {
    while (j < collision_streak_.size() && collision_streak_[j].first < key) ++j;
    const int steps = (j < collision_streak_.size() && collision_streak_[j].first == key ? collision_streak_[j].second : 0) + 1;
    if (steps >= kTangleSteps) released.push_back({key, kReleaseSteps});
    else streak.push_back({key, steps});
  }
  std::sort(released.begin(), released.end());
  collision_streak_.swap(streak);
  released_.swap(released);
  stats_.released_pairs = int(released_.size());
}

// Safety valve: a node whose link is stretched far beyond its rest length is being pulled
// hard by the cloth (by the gripper, or through a tangle); holding it in contact would let
// the link tear (Bullet's links do not stop at any length). Its pairs are left out this step.
void ContactLayer::mark_overstretched(const ParticleView& p) {
  overstretched_.assign(p.x.size(), 0);
  const double limit2 = (1 + kReleaseStretch) * (1 + kReleaseStretch);
  for (const LinkConstraint& link : links_) {
    const double length2 = (p.x[size_t(link.a)] - p.x[size_t(link.b)]).squaredNorm();
    if (length2 > limit2 * link.rest_length * link.rest_length) overstretched_[size_t(link.a)] = overstretched_[size_t(link.b)] = 1;
  }
}

std::array<int, 4> ContactLayer::pair_nodes(std::uint64_t key) const {
  const int first = int((key >> 32) & 0x7fffffffu), second = int(key & 0xffffffffu);
  if (key >> 63) {
    const auto& a = edges_[size_t(first)];
    const auto& b = edges_[size_t(second)];
    return {a[0], a[1], b[0], b[1]};
  }
  const auto& f = faces_[size_t(second)];
  return {first, f[0], f[1], f[2]};
}

// The other half of the valve: a collision response that had to stretch a link far beyond
// its rest length is fighting the cloth (a tangle pulled through, or a gripper pulling), not
// stopping an approach. Its nodes go back to where the solver put them, and the pairs
// they collided in are released (see update_tangles), so the links win and may untangle it.
void ContactLayer::release_overstretched(ParticleView& p) {
  mark_overstretched(p);
  if (std::find(overstretched_.begin(), overstretched_.end(), 1) == overstretched_.end()) return;
  for (size_t i = 0; i < p.x.size(); ++i)
    if (overstretched_[i] && p.x[i] != before_collisions_[i]) {
      p.x[i] = before_collisions_[i];
      dirty_[i] = 1;
    }
  std::sort(collided_now_.begin(), collided_now_.end());
  collided_now_.erase(std::unique(collided_now_.begin(), collided_now_.end()), collided_now_.end());
  std::vector<std::uint64_t> kept;
  for (std::uint64_t key : collided_now_) {
    const auto q = pair_nodes(key);
    if (any_overstretched(q.data())) {
      if (!is_released(key)) released_.push_back({key, kReleaseSteps});
    } else {
      kept.push_back(key);
    }
  }
  std::sort(released_.begin(), released_.end());
  collided_now_.swap(kept);
}

bool ContactLayer::any_overstretched(const int* nodes) const {
  return overstretched_[size_t(nodes[0])] || overstretched_[size_t(nodes[1])] || overstretched_[size_t(nodes[2])] ||
         overstretched_[size_t(nodes[3])];
}

void ContactLayer::set_links(std::vector<LinkConstraint> links) { links_ = std::move(links); }

// One Gauss–Seidel pass over the links, the same projection as Bullet's PSolve_Links
// (btSoftBody.cpp: k = (l0² − l²) / (c0 (l0² + l²)), c0 = (w_a + w_b) / stiffness), with the
// self-collision weights: held nodes and nodes resting on the table do not move (the table
// friction decided their step).
void ContactLayer::solve_links(ParticleView& p) {
  for (const LinkConstraint& link : links_) {
    const size_t a = size_t(link.a), b = size_t(link.b);
    const double wa = on_table_[a] ? 0.0 : weight_[a], wb = on_table_[b] ? 0.0 : weight_[b];
    if (wa + wb == 0) continue;
    const Vector3d delta = p.x[b] - p.x[a];
    const double length2 = delta.squaredNorm(), rest2 = link.rest_length * link.rest_length;
    if (rest2 + length2 <= 1e-300) continue;
    const double k = (rest2 - length2) / ((wa + wb) / link.stiffness * (rest2 + length2));
    if (wa > 0) {
      p.x[a] -= delta * (k * wa);
      touched_[a] = 1;
    }
    if (wb > 0) {
      p.x[b] += delta * (k * wb);
      touched_[b] = 1;
    }
  }
}

// Continuous collision detection over the step's straight-line motion x_start → x (Provot
// 1997; Bridson §6.4): the coplanarity cubic of each vertex–face and edge–edge candidate is
// solved on [0, 1]; at the first root where the pair actually touches (closer than
// kCollisionThickness) the collision normal is the face normal (or the edges' cross
// product), oriented to the side the pair came from. A pair that ends the step on the wrong
// side (or closer than half the target) is a collision; the response projects it back to
// kCollisionTarget·h on its original side.
int ContactLayer::detect_collisions(ParticleView& p, bool respond) {
  const double target = kCollisionTarget * params_.layer_distance;
  const auto& xs = p.x_start;
  const auto& x = p.x;
  dirty_next_.assign(x.size(), 0);
  colliding_.clear();
  int found = 0;
  auto any_dirty = [&](const std::array<int, 4>& q) {
    return dirty_[size_t(q[0])] || dirty_[size_t(q[1])] || dirty_[size_t(q[2])] || dirty_[size_t(q[3])];
  };
  auto boxes_apart = [&](const std::array<int, 4>& q, int split) {
    // swept boxes of the two elements (nodes [0, split) and [split, 4))
    Eigen::AlignedBox3d first, second;
    for (int k = 0; k < 4; ++k) {
      Eigen::AlignedBox3d& box = k < split ? first : second;
      box.extend(xs[size_t(q[size_t(k)])]);
      box.extend(x[size_t(q[size_t(k)])]);
    }
    first.min().array() -= kCollisionThickness;
    first.max().array() += kCollisionThickness;
    return !first.intersects(second);
  };
  auto handle = [&](std::uint64_t key, const std::array<int, 4>& q, const std::array<double, 4>& coefficients,
                    const Vector3d& normal) {
    double constraint = 0;
    for (int k = 0; k < 4; ++k) constraint += coefficients[size_t(k)] * x[size_t(q[size_t(k)])].dot(normal);
    if (constraint >= 0.5 * target) return;  // crossed and came back, or already resolved
    if (is_released(key) || overstretched_[size_t(q[0])] || overstretched_[size_t(q[1])] ||
        overstretched_[size_t(q[2])] || overstretched_[size_t(q[3])])
      return;
    collided_now_.push_back(key);
    ++found;
    if (!respond) {
      colliding_.insert(colliding_.end(), q.begin(), q.end());
      return;
    }
    project(p, q.data(), coefficients.data(), 4, normal, target, false);
    // re-test in the next pass, also when nothing could move (the fail-safe must see it)
    for (int k = 0; k < 4; ++k) dirty_next_[size_t(q[size_t(k)])] = 1;
  };
  double roots[3], sides[3];
  for (const NodeFace& pair : node_faces_) {
    const auto& f = faces_[size_t(pair.face)];
    const std::array<int, 4> q{pair.node, f[0], f[1], f[2]};
    if (!any_dirty(q) || boxes_apart(q, 1)) continue;
    const Vector3d &a0 = xs[size_t(f[0])], &b0 = xs[size_t(f[1])], &c0 = xs[size_t(f[2])], &p0 = xs[size_t(pair.node)];
    const Vector3d da = x[size_t(f[0])] - a0, db = x[size_t(f[1])] - b0, dc = x[size_t(f[2])] - c0,
                   dp = x[size_t(pair.node)] - p0;
    const Cubic cubic = coplanarity_cubic(b0 - a0, db - da, c0 - a0, dc - da, p0 - a0, dp - da);
    const int count = roots_in_unit_interval(cubic, roots, sides);
    for (int r = 0; r < count; ++r) {
      const double t = roots[r];
      const Vector3d a = a0 + t * da, b = b0 + t * db, c = c0 + t * dc, pt = p0 + t * dp;
      const Vector3d bary = closest_barycentric(pt, a, b, c);
      if ((pt - (bary[0] * a + bary[1] * b + bary[2] * c)).norm() >= kCollisionThickness) continue;
      const Vector3d normal = (b - a).cross(c - a);
      const double length = normal.norm();
      if (length < 1e-16) continue;
      handle((std::uint64_t(pair.node) << 32) | std::uint32_t(pair.face), q, {1, -bary[0], -bary[1], -bary[2]},
             sides[r] * normal / length);
      break;
    }
  }
  for (const EdgeEdge& pair : edge_edges_) {
    const auto& ea = edges_[size_t(pair.edge_a)];
    const auto& eb = edges_[size_t(pair.edge_b)];
    const std::array<int, 4> q{ea[0], ea[1], eb[0], eb[1]};
    if (!any_dirty(q) || boxes_apart(q, 2)) continue;
    const Vector3d &p0 = xs[size_t(ea[0])], &p1 = xs[size_t(ea[1])], &q0 = xs[size_t(eb[0])], &q1 = xs[size_t(eb[1])];
    const Vector3d dp0 = x[size_t(ea[0])] - p0, dp1 = x[size_t(ea[1])] - p1, dq0 = x[size_t(eb[0])] - q0,
                   dq1 = x[size_t(eb[1])] - q1;
    const Cubic cubic = coplanarity_cubic(p1 - p0, dp1 - dp0, q1 - q0, dq1 - dq0, q0 - p0, dq0 - dp0);
    const int count = roots_in_unit_interval(cubic, roots, sides);
    for (int r = 0; r < count; ++r) {
      const double t = roots[r];
      const Vector3d pa = p0 + t * dp0, pb = p1 + t * dp1, qa = q0 + t * dq0, qb = q1 + t * dq1;
      const Eigen::Vector2d su = closest_segment_parameters(pa, pb, qa, qb);
      const Vector3d gap = (qa + su[1] * (qb - qa)) - (pa + su[0] * (pb - pa));
      if (gap.norm() >= kCollisionThickness) continue;
      const Vector3d normal = (pb - pa).cross(qb - qa);
      const double length = normal.norm();
      if (length < 1e-16) continue;  // parallel edges: the vertex–face tests see this contact
      handle((std::uint64_t(1) << 63) | (std::uint64_t(pair.edge_a) << 32) | std::uint32_t(pair.edge_b), q,
             {-(1 - su[0]), -su[0], 1 - su[1], su[1]}, sides[r] * normal / length);
      break;
    }
  }
  dirty_.swap(dirty_next_);
  return found;
}

// Fail-safe (Provot 1997 impact zones; Bridson §7.4, translation only): the nodes of every
// collision left are merged into zones that move rigidly with their momentum-weighted mean
// displacement — a zone holding a gripped node moves with the gripper, one holding a node
// resting on the table does not move down. Nodes of one zone keep their relative
// positions, so they cannot collide with each other; new collisions with outside nodes merge
// zones, and so on until none is left (zones only grow, so this ends).
void ContactLayer::impact_zones(ParticleView& p) {
  const size_t n = p.x.size();
  zone_parent_.resize(n);
  std::iota(zone_parent_.begin(), zone_parent_.end(), 0);
  in_zone_.assign(n, 0);
  auto root = [&](int i) {
    while (zone_parent_[size_t(i)] != i) i = zone_parent_[size_t(i)] = zone_parent_[size_t(zone_parent_[size_t(i)])];
    return i;
  };
  dirty_.assign(n, 1);  // first round: every pair (failed responses moved nothing)
  std::vector<Vector3d> momentum(n);
  std::vector<double> mass(n);
  std::vector<char> has_held(n), has_fixed(n);
  std::vector<int> zone_nodes;
  const Vector3d table_normal = params_.table_to_world.col(2);
  for (int round = 0; round < kMaxZoneRounds; ++round) {
    const int found = detect_collisions(p, false);
    stats_.unresolved = found;
    if (found == 0) break;
    ++stats_.impact_zone_rounds;
    for (size_t k = 0; k < colliding_.size(); k += 4) {
      for (size_t j = 0; j < 4; ++j) in_zone_[size_t(colliding_[k + j])] = 1;
      const int r0 = root(colliding_[k]);
      for (size_t j = 1; j < 4; ++j) {
        const int rj = root(colliding_[k + j]);
        if (rj != r0) zone_parent_[size_t(std::max(rj, r0))] = std::min(rj, r0);
      }
    }
    zone_nodes.clear();
    for (size_t i = 0; i < n; ++i)
      if (in_zone_[i]) zone_nodes.push_back(int(i));
    for (int i : zone_nodes) {
      const size_t r = size_t(root(i));
      momentum[r].setZero();
      mass[r] = 0;
      has_held[r] = has_fixed[r] = 0;
    }
    for (int i : zone_nodes) {
      const size_t r = size_t(root(i)), ui = size_t(i);
      const Vector3d displacement = p.x[ui] - p.x_start[ui];
      if (held_[ui]) {
        has_held[r] = 1;
        momentum[r] = displacement;  // every held node moves by the gripper's displacement
      } else if (on_table_[ui] || weight_[ui] == 0) {
        has_fixed[r] = 1;
      } else if (!has_held[r]) {
        momentum[r] += displacement / weight_[ui];
        mass[r] += 1 / weight_[ui];
      }
    }
    dirty_.assign(n, 0);
    for (int i : zone_nodes) {
      const size_t r = size_t(root(i)), ui = size_t(i);
      if (held_[ui]) continue;
      Vector3d displacement = has_held[r] ? momentum[r] : mass[r] == 0 ? Vector3d::Zero() : Vector3d(momentum[r] / mass[r]);
      if (has_fixed[r] && !has_held[r]) {  // holds a node lying on the table: not downwards
        const double down = displacement.dot(table_normal);
        if (down < 0) displacement -= down * table_normal;
      }
      const Vector3d moved = p.x_start[ui] + displacement;
      if (moved != p.x[ui]) {
        p.x[ui] = moved;
        dirty_[ui] = 1;
        touched_[ui] = 1;
      }
    }
  }
  stats_.impact_zone_nodes = int(std::count(in_zone_.begin(), in_zone_.end(), 1));
}

// The table top as a plane with exact Coulomb friction at the velocity level: the normal
// impulse (per unit mass) j_n = max(−u_n, δ/dt) cancels the approach (u = Δx/dt, δ the
// penetration); the tangential velocity u_t is set to zero if |u_t| ≤ μ j_n (static friction)
// and otherwise shortened by μ j_n (sliding friction). The step's displacement is redone
// with the corrected velocity so no creep is left (Bridson et al. 2002, §7.2).
void ContactLayer::resolve_table_contact(ParticleView& p, double dt) {
  const Eigen::Matrix3d& R = params_.table_to_world;
  const double r = params_.node_radius, mu = params_.table_friction;
  for (size_t i = 0; i < p.x.size(); ++i) {
    if (p.inverse_mass[i] == 0 || on_table_[i]) continue;  // held by the gripper, or done
    Vector3d x = R.transpose() * p.x[i];
    if (x.z() >= r || std::abs(x.x()) > params_.table_half_size[0] ||
        std::abs(x.y()) > params_.table_half_size[1])
      continue;
    const Vector3d x_start = R.transpose() * p.x_start[i];
    Vector3d u = (x - x_start) / dt;
    const double penetration = r - x.z();
    const double normal_impulse = std::max(-u.z(), penetration / dt);
    Eigen::Vector2d tangential = u.head<2>();
    const double speed = tangential.norm();
    if (speed <= mu * normal_impulse) tangential.setZero();
    else tangential *= 1 - mu * normal_impulse / speed;
    x.head<2>() = x_start.head<2>() + tangential * dt;
    x.z() = r;
    p.x[i] = R * x;
    touched_[i] = on_table_[i] = 1;
  }
}

}  // namespace clothloop::sim_detail
