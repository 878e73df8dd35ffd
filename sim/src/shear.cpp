#include "shear.h"

#include <Eigen/Geometry>
#include <utility>

namespace clothloop::sim_detail {

using Eigen::Vector3d;

ImplicitShear::ImplicitShear(const std::vector<Link>& links, std::vector<double> masses, double stiffness,
                             double rayleigh_beta, double dt)
    : masses_(std::move(masses)), stiffness_(stiffness), beta_(rayleigh_beta), dt_(dt) {
  std::vector<Eigen::Triplet<double>> l;
  for (const Link& link : links) {
    if (link.kind != LinkKind::kShear || link.a == link.b) continue;
    springs_.push_back({link.a, link.b, link.rest_length});
    l.emplace_back(link.a, link.a, 1.0);
    l.emplace_back(link.b, link.b, 1.0);
    l.emplace_back(link.a, link.b, -1.0);
    l.emplace_back(link.b, link.a, -1.0);
  }
  const int n = int(masses_.size());
  L_.resize(n, n);
  L_.setFromTriplets(l.begin(), l.end());
}

/// Factorises both matrices when the kinematic set changed; false if they cannot be solved.
bool ImplicitShear::prepare(const std::vector<double>& inverse_mass) {
  if (!active()) return false;
  if (factorised_ && same_kinematic_set(kinematic_, inverse_mass)) return true;
  const size_t n = masses_.size();
  kinematic_.resize(n);
  for (size_t i = 0; i < n; ++i) kinematic_[i] = inverse_mass[i] == 0;
  factorised_ = elastic_.factorise(L_, masses_, kinematic_, dt_ * dt_ * stiffness_) &&
                (beta_ <= 0 || damping_.factorise(L_, masses_, kinematic_, dt_ * beta_ * stiffness_));
  return factorised_;
}

void ImplicitShear::fill_rhs(const std::vector<Vector3d>& v, double scale) {
  const size_t n = masses_.size();
  rhs_.resize(n);
  for (size_t i = 0; i < n; ++i) rhs_[i] = masses_[i] * v[i] + scale * g_[i];
}

// Local step: the part of each link's relative velocity that keeps its length (shear.h); global
// step: (M + dt β k L) v₁ = M v + dt β k Σ A_sᵀ p_s.
void ImplicitShear::damp(const std::vector<Vector3d>& x, std::vector<Vector3d>& v,
                         const std::vector<double>& inverse_mass) {
  if (beta_ <= 0 || !prepare(inverse_mass)) return;
  g_.assign(masses_.size(), Vector3d::Zero());
  for (const Spring& s : springs_) {
    const Vector3d axis = x[size_t(s.a)] - x[size_t(s.b)];
    const double length = axis.norm();
    const Vector3d relative = v[size_t(s.a)] - v[size_t(s.b)];
    // A link of no length has no direction: all of its relative velocity is left alone.
    const Vector3d p = length > 1e-12 ? Vector3d(relative - relative.dot(axis / length) * (axis / length)) : relative;
    g_[size_t(s.a)] += p;
    g_[size_t(s.b)] -= p;
  }
  fill_rhs(v, dt_ * beta_ * stiffness_);
  damping_.solve(rhs_, v, kinematic_);
}

// Local step at the prediction y = x + dt v: d_s = L_s A_s y / |A_s y|; global step:
// (M + dt² k L) v' = M v + dt k Σ A_sᵀ (d_s − A_s x).
void ImplicitShear::push(const std::vector<Vector3d>& x, std::vector<Vector3d>& v,
                         const std::vector<double>& inverse_mass) {
  if (!prepare(inverse_mass)) return;
  g_.assign(masses_.size(), Vector3d::Zero());
  for (const Spring& s : springs_) {
    const Vector3d now = x[size_t(s.a)] - x[size_t(s.b)];
    const Vector3d predicted = now + dt_ * (v[size_t(s.a)] - v[size_t(s.b)]);
    const double length = predicted.norm();
    // A link predicted to shrink to a point has no direction to restore: it is left as predicted.
    const Vector3d target = length > 1e-12 ? Vector3d(s.rest / length * predicted) : predicted;
    g_[size_t(s.a)] += target - now;
    g_[size_t(s.b)] -= target - now;
  }
  fill_rhs(v, dt_ * stiffness_);
  elastic_.solve(rhs_, v, kinematic_);
}

}  // namespace clothloop::sim_detail
