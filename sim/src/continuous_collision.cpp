#include "continuous_collision.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>

namespace clothloop::sim_detail {

using Eigen::Vector3d;

Vector3d closest_barycentric(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                             const Vector3d& c, bool& inside) {
  inside = false;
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
  inside = true;
  return {1 - (vb + vc) * denom, vb * denom, vc * denom};
}


std::array<double, 2> closest_segment_parameters(const Vector3d& p, const Vector3d& q, const Vector3d& r,
                                                 const Vector3d& s) {
  const Vector3d d1 = q - p, d2 = s - r, w = p - r;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(w);
  constexpr double kTiny = 1e-30;
  if (a <= kTiny && e <= kTiny) return {0, 0};
  if (a <= kTiny) return {0, std::clamp(f / e, 0.0, 1.0)};
  const double c = d1.dot(w);
  if (e <= kTiny) return {std::clamp(-c / a, 0.0, 1.0), 0};
  const double b = d1.dot(d2), denominator = a * e - b * b;
  double u = denominator > 0 ? std::clamp((b * f - c * e) / denominator, 0.0, 1.0) : 0.0;
  double v = (b * u + f) / e;
  if (v < 0) v = 0, u = std::clamp(-c / a, 0.0, 1.0);
  else if (v > 1) v = 1, u = std::clamp((b - c) / a, 0.0, 1.0);
  return {u, v};
}

namespace {

/// f(t) = P(t) · (B(t) × C(t)) for P, B, C moving linearly: a cubic, coefficients of t^0..t^3.
/// It vanishes when the four points behind P, B, C are coplanar.
std::array<double, 4> coplanarity_cubic(const Vector3d& P0, const Vector3d& dP, const Vector3d& B0,
                                        const Vector3d& dB, const Vector3d& C0, const Vector3d& dC) {
  const Vector3d n0 = B0.cross(C0), n1 = B0.cross(dC) + dB.cross(C0), n2 = dB.cross(dC);
  return {P0.dot(n0), P0.dot(n1) + dP.dot(n0), P0.dot(n2) + dP.dot(n1), dP.dot(n2)};
}

double evaluate(const std::array<double, 4>& k, double t) { return ((k[3] * t + k[2]) * t + k[1]) * t + k[0]; }

/// A time in (0, 1] where the cubic changes sign (or reaches exactly 0 from a non-zero value),
/// and its sign just before.
struct SignChange {
  double time;
  double sign_before;
};

/// The sign changes of the cubic in (0, 1], in increasing order; returns how many (at most 3).
/// The interval is cut at the cubic's turning points, so every piece is monotone and holds at
/// most one root, found by bisection to double precision.
int sign_changes(const std::array<double, 4>& k, std::array<SignChange, 3>& roots) {
  // Quick rejection: |f(t) − f(0)| ≤ |k1| + |k2| + |k3| on [0, 1], so no root if f(0) is larger.
  if (std::abs(k[0]) > std::abs(k[1]) + std::abs(k[2]) + std::abs(k[3])) return 0;
  std::array<double, 4> cuts{0, 1, 1, 1};
  int cut_count = 1;
  // turning points: 3 k3 t² + 2 k2 t + k1 = 0
  const double qa = 3 * k[3], qb = 2 * k[2], qc = k[1];
  auto add_cut = [&](double t) {
    if (t > 0 && t < 1) cuts[size_t(cut_count++)] = t;
  };
  if (qa != 0) {
    const double discriminant = qb * qb - 4 * qa * qc;
    if (discriminant >= 0) {
      const double root = std::sqrt(discriminant);
      // the numerically stable pair of roots
      const double m = -0.5 * (qb + (qb >= 0 ? root : -root));
      if (m != 0) {
        add_cut(m / qa);
        add_cut(qc / m);
      } else {
        add_cut(0.0);
      }
    }
  } else if (qb != 0) {
    add_cut(-qc / qb);
  }
  if (cut_count == 3 && cuts[1] > cuts[2]) std::swap(cuts[1], cuts[2]);
  cuts[size_t(cut_count++)] = 1;
  int found = 0;
  for (int piece = 0; piece + 1 < cut_count; ++piece) {
    double lo = cuts[size_t(piece)], hi = cuts[size_t(piece + 1)];
    double f_lo = evaluate(k, lo);
    const double f_hi = evaluate(k, hi);
    const double sign_before = f_lo < 0 ? -1.0 : 1.0;
    if (f_hi == 0 && f_lo != 0) {
      roots[size_t(found++)] = {hi, sign_before};
      continue;
    }
    if (!((f_lo < 0 && f_hi > 0) || (f_lo > 0 && f_hi < 0))) continue;
    for (int iteration = 0; iteration < 60 && hi - lo > 1e-12; ++iteration) {
      const double mid = 0.5 * (lo + hi), f_mid = evaluate(k, mid);
      if ((f_mid < 0) == (f_lo < 0)) lo = mid, f_lo = f_mid;
      else hi = mid;
    }
    roots[size_t(found++)] = {hi, sign_before};
  }
  return found;
}

}  // namespace

namespace {

// True if the boxes swept by the two primitives' points over the step lie more than twice the
// tolerance apart along an axis. Every point of a primitive stays in its box at every moment
// (the motions are linear), so the primitives never come within the tolerance and neither
// test below could find an impact: this rejects most broad-phase pairs before the cubic (the
// factor two covers rounding in Motion::at). The results are those without it.
template <size_t M, size_t N>
bool swept_apart(const std::array<const Motion*, M>& first, const std::array<const Motion*, N>& second,
                 double tolerance) {
  Eigen::AlignedBox3d u, w;
  for (const Motion* m : first) u.extend(m->x0).extend(m->x1);
  for (const Motion* m : second) w.extend(m->x0).extend(m->x1);
  const double gap = 2 * tolerance;
  return (u.min() - w.max()).maxCoeff() > gap || (w.min() - u.max()).maxCoeff() > gap;
}

}  // namespace

std::optional<Impact> vertex_face_impact(const Motion& p, const Motion& a, const Motion& b, const Motion& c,
                                         double tolerance) {
  if (swept_apart<1, 3>({&p}, {&a, &b, &c}, tolerance)) return std::nullopt;
  // f(t) = (p − a) · ((b − a) × (c − a)): the signed distance of p to the plane, times twice
  // the triangle's area.
  const Vector3d da = a.x1 - a.x0;
  const std::array<double, 4> k = coplanarity_cubic(p.x0 - a.x0, (p.x1 - p.x0) - da, b.x0 - a.x0,
                                                    (b.x1 - b.x0) - da, c.x0 - a.x0, (c.x1 - c.x0) - da);
  std::array<SignChange, 3> roots{};
  const int count = sign_changes(k, roots);
  for (int m = 0; m < count; ++m) {
    const double t = roots[size_t(m)].time;
    const Vector3d pt = p.at(t), at = a.at(t), bt = b.at(t), ct = c.at(t);
    bool inside = false;
    const Vector3d w = closest_barycentric(pt, at, bt, ct, inside);
    if ((pt - (w[0] * at + w[1] * bt + w[2] * ct)).norm() >= tolerance) continue;
    const Vector3d normal = (bt - at).cross(ct - at);
    if (normal.norm() <= 1e-12 * (bt - at).squaredNorm()) continue;  // a degenerate triangle has no side
    return Impact{t, {1, -w[0], -w[1], -w[2]}, roots[size_t(m)].sign_before * normal.normalized()};
  }
  // Touching at the end of the step counts too (the next step could not tell the sides apart):
  // pushed apart to the side it ends on.
  const double f_end = evaluate(k, 1);
  const Vector3d normal = (b.x1 - a.x1).cross(c.x1 - a.x1);
  // f(1) / |normal| is the distance to the plane: no closer look when that is beyond reach
  if (f_end == 0 || std::abs(f_end) >= tolerance * normal.norm() || normal.norm() <= 1e-12 * (b.x1 - a.x1).squaredNorm())
    return std::nullopt;
  bool inside = false;
  const Vector3d w = closest_barycentric(p.x1, a.x1, b.x1, c.x1, inside);
  if ((p.x1 - (w[0] * a.x1 + w[1] * b.x1 + w[2] * c.x1)).norm() >= tolerance) return std::nullopt;
  return Impact{1, {1, -w[0], -w[1], -w[2]}, (f_end < 0 ? -1.0 : 1.0) * normal.normalized()};
}

std::optional<Impact> edge_edge_impact(const Motion& p, const Motion& q, const Motion& r, const Motion& s,
                                       double tolerance) {
  if (swept_apart<2, 2>({&p, &q}, {&r, &s}, tolerance)) return std::nullopt;
  // f(t) = (r − p) · ((q − p) × (s − r)); the relative position (edge 1 − edge 2) along the
  // common normal N = (q − p) × (s − r) is −f.
  const Vector3d dp = p.x1 - p.x0;
  const std::array<double, 4> k = coplanarity_cubic(r.x0 - p.x0, (r.x1 - r.x0) - dp, q.x0 - p.x0,
                                                    (q.x1 - q.x0) - dp, s.x0 - r.x0, (s.x1 - s.x0) - (r.x1 - r.x0));
  std::array<SignChange, 3> roots{};
  const int count = sign_changes(k, roots);
  for (int m = 0; m < count; ++m) {
    const double t = roots[size_t(m)].time;
    const Vector3d pt = p.at(t), qt = q.at(t), rt = r.at(t), st = s.at(t);
    const auto [u, v] = closest_segment_parameters(pt, qt, rt, st);
    if (((pt + u * (qt - pt)) - (rt + v * (st - rt))).norm() >= tolerance) continue;
    const Vector3d normal = (qt - pt).cross(st - rt);
    // parallel edges have no common normal: the vertex–face tests see those crossings
    if (normal.norm() <= 1e-9 * (qt - pt).norm() * (st - rt).norm()) continue;
    return Impact{t, {1 - u, u, -(1 - v), -v}, -roots[size_t(m)].sign_before * normal.normalized()};
  }
  // Touching at the end of the step counts too.
  const double f_end = evaluate(k, 1);
  const Vector3d normal = (q.x1 - p.x1).cross(s.x1 - r.x1);
  // f(1) / |normal| is the distance between the edges' lines, a lower bound of theirs
  if (f_end == 0 || std::abs(f_end) >= tolerance * normal.norm() ||
      normal.norm() <= 1e-9 * (q.x1 - p.x1).norm() * (s.x1 - r.x1).norm())
    return std::nullopt;
  const auto [u, v] = closest_segment_parameters(p.x1, q.x1, r.x1, s.x1);
  if (((p.x1 + u * (q.x1 - p.x1)) - (r.x1 + v * (s.x1 - r.x1))).norm() >= tolerance) return std::nullopt;
  return Impact{1, {1 - u, u, -(1 - v), -v}, -(f_end < 0 ? -1.0 : 1.0) * normal.normalized()};
}

}  // namespace clothloop::sim_detail
