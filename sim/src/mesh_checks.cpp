#include "mesh_checks.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <tuple>

namespace clothloop::sim_detail {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

/// Six times the signed volume of tetrahedron (a, b, c, d): > 0 if d is above plane abc
/// (counter-clockwise seen from d's side).
double orient3(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& d) {
  return (b - a).cross(c - a).dot(d - a);
}

double orient2(const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  const Vector2d u = b - a, v = c - a;
  return u.x() * v.y() - u.y() * v.x();
}

bool point_in_triangle_2d(const Vector2d& p, const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  const double s1 = orient2(a, b, p), s2 = orient2(b, c, p), s3 = orient2(c, a, p);
  return (s1 >= 0 && s2 >= 0 && s3 >= 0) || (s1 <= 0 && s2 <= 0 && s3 <= 0);
}

bool on_segment_2d(const Vector2d& p, const Vector2d& a, const Vector2d& b) {
  return std::min(a.x(), b.x()) <= p.x() && p.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= p.y() &&
         p.y() <= std::max(a.y(), b.y());
}

/// Closed segments ab and cd meet (2-D).
bool segments_meet_2d(const Vector2d& a, const Vector2d& b, const Vector2d& c, const Vector2d& d) {
  const double d1 = orient2(c, d, a), d2 = orient2(c, d, b), d3 = orient2(a, b, c), d4 = orient2(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  return (d1 == 0 && on_segment_2d(a, c, d)) || (d2 == 0 && on_segment_2d(b, c, d)) ||
         (d3 == 0 && on_segment_2d(c, a, b)) || (d4 == 0 && on_segment_2d(d, a, b));
}

/// Closed segment pq meets closed triangle abc. A segment lying in the triangle's plane is
/// tested in 2-D (the plane projected along its dominant normal axis).
bool segment_meets_triangle(const Vector3d& p, const Vector3d& q, const Vector3d& a, const Vector3d& b,
                            const Vector3d& c) {
  const double dp = orient3(a, b, c, p), dq = orient3(a, b, c, q);
  if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0)) return false;
  if (dp == 0 && dq == 0) {
    const Vector3d n = (b - a).cross(c - a).cwiseAbs();
    int drop = 0;
    if (n.y() > n[drop]) drop = 1;
    if (n.z() > n[drop]) drop = 2;
    auto flat = [drop](const Vector3d& v) {
      return drop == 0 ? Vector2d(v.y(), v.z()) : drop == 1 ? Vector2d(v.z(), v.x()) : Vector2d(v.x(), v.y());
    };
    const Vector2d p2 = flat(p), q2 = flat(q), a2 = flat(a), b2 = flat(b), c2 = flat(c);
    return point_in_triangle_2d(p2, a2, b2, c2) || point_in_triangle_2d(q2, a2, b2, c2) ||
           segments_meet_2d(p2, q2, a2, b2) || segments_meet_2d(p2, q2, b2, c2) || segments_meet_2d(p2, q2, c2, a2);
  }
  // p and q on different sides of (or on) the plane: the segment meets the triangle iff the
  // line pq passes through it, i.e. pq turns the same way around all three edges.
  const double s1 = orient3(p, q, a, b), s2 = orient3(p, q, b, c), s3 = orient3(p, q, c, a);
  return (s1 >= 0 && s2 >= 0 && s3 >= 0) || (s1 <= 0 && s2 <= 0 && s3 <= 0);
}

}  // namespace

bool triangles_intersect(const Vector3d& a0, const Vector3d& a1, const Vector3d& a2, const Vector3d& b0,
                         const Vector3d& b1, const Vector3d& b2) {
  // Möller 1997, first rejection: all of one triangle strictly on one side of the other's plane.
  auto one_side = [](const Vector3d& p0, const Vector3d& p1, const Vector3d& p2, const Vector3d& q0,
                     const Vector3d& q1, const Vector3d& q2) {
    const double d0 = orient3(p0, p1, p2, q0), d1 = orient3(p0, p1, p2, q1), d2 = orient3(p0, p1, p2, q2);
    return (d0 > 0 && d1 > 0 && d2 > 0) || (d0 < 0 && d1 < 0 && d2 < 0);
  };
  if (one_side(a0, a1, a2, b0, b1, b2) || one_side(b0, b1, b2, a0, a1, a2)) return false;
  // The intersection of two non-coplanar triangles is a segment whose end points lie on edges
  // of the triangles; coplanar ones overlap iff edges cross or one contains the other, which
  // the 2-D branch of segment_meets_triangle covers (a contained edge has its ends inside).
  return segment_meets_triangle(a0, a1, b0, b1, b2) || segment_meets_triangle(a1, a2, b0, b1, b2) ||
         segment_meets_triangle(a2, a0, b0, b1, b2) || segment_meets_triangle(b0, b1, a0, a1, a2) ||
         segment_meets_triangle(b1, b2, a0, a1, a2) || segment_meets_triangle(b2, b0, a0, a1, a2);
}

std::vector<std::array<int, 2>> self_intersections(const ClothMesh& mesh) {
  const auto& x = mesh.positions;
  const auto& faces = mesh.faces;
  std::vector<std::array<int, 2>> result;
  if (faces.size() < 2) return result;

  std::vector<double> edges;
  edges.reserve(faces.size() * 3);
  for (const auto& f : faces)
    for (int k = 0; k < 3; ++k) edges.push_back((x[size_t(f[size_t(k)])] - x[size_t(f[size_t((k + 1) % 3)])]).norm());
  std::nth_element(edges.begin(), edges.begin() + long(edges.size() / 2), edges.end());
  const double cell = std::max(edges[edges.size() / 2], 1e-9), inv = 1.0 / cell;

  using Cell = std::array<std::int64_t, 3>;
  auto cell_of = [inv](const Vector3d& p) {
    return Cell{std::int64_t(std::floor(p.x() * inv)), std::int64_t(std::floor(p.y() * inv)),
                std::int64_t(std::floor(p.z() * inv))};
  };
  std::vector<Eigen::AlignedBox3d> boxes(faces.size());
  std::vector<std::pair<Cell, int>> entries;  // (cell, face), sorted below: deterministic
  for (size_t f = 0; f < faces.size(); ++f) {
    for (int k : faces[f]) boxes[f].extend(x[size_t(k)]);
    const Cell lo = cell_of(boxes[f].min()), hi = cell_of(boxes[f].max());
    for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int64_t k = lo[2]; k <= hi[2]; ++k) entries.push_back({Cell{i, j, k}, int(f)});
  }
  std::sort(entries.begin(), entries.end());

  auto share_vertex = [&](int f, int g) {
    for (int a : faces[size_t(f)])
      for (int b : faces[size_t(g)])
        if (a == b) return true;
    return false;
  };
  for (size_t begin = 0; begin < entries.size();) {
    size_t end = begin;
    while (end < entries.size() && entries[end].first == entries[begin].first) ++end;
    for (size_t s = begin; s < end; ++s)
      for (size_t t = s + 1; t < end; ++t) {
        const int f = entries[s].second, g = entries[t].second;
        const auto& bf = boxes[size_t(f)];
        const auto& bg = boxes[size_t(g)];
        if (!bf.intersects(bg)) continue;
        // Test each pair once: in the cell holding the lowest corner of the boxes' overlap.
        if (cell_of(bf.min().cwiseMax(bg.min())) != entries[begin].first) continue;
        if (share_vertex(f, g)) continue;
        const auto& F = faces[size_t(f)];
        const auto& G = faces[size_t(g)];
        if (triangles_intersect(x[size_t(F[0])], x[size_t(F[1])], x[size_t(F[2])], x[size_t(G[0])],
                                x[size_t(G[1])], x[size_t(G[2])]))
          result.push_back({std::min(f, g), std::max(f, g)});
      }
    begin = end;
  }
  std::sort(result.begin(), result.end());
  return result;
}

}  // namespace clothloop::sim_detail
