#include "fast_projection.h"

#include <algorithm>
#include <cmath>

namespace clothloop::sim_detail {

using Eigen::Vector3d;

FastProjection::FastProjection(std::vector<Link> links, size_t nodes) : links_(std::move(links)) {
  build_pattern(nodes);
}

// The pattern of A = J W Jᵀ: A(i, j) ≠ 0 exactly where links i and j share a node. Stored as the
// lower triangle, which is what SimplicialLDLT reads; the ordering and symbolic factorisation
// depend on the pattern only and are done here once.
void FastProjection::build_pattern(size_t nodes) {
  const int m = int(links_.size());
  node_start_.assign(nodes + 1, 0);
  for (const Link& link : links_) ++node_start_[size_t(link.a) + 1], ++node_start_[size_t(link.b) + 1];
  for (size_t k = 0; k < nodes; ++k) node_start_[k + 1] += node_start_[k];
  node_links_.resize(size_t(node_start_[nodes]));
  std::vector<int> fill(node_start_.begin(), node_start_.end() - 1);
  for (int i = 0; i < m; ++i) {
    node_links_[size_t(fill[size_t(links_[size_t(i)].a)]++)] = i;
    node_links_[size_t(fill[size_t(links_[size_t(i)].b)]++)] = i;
  }
  std::vector<Eigen::Triplet<double>> triplets;
  for (size_t k = 0; k < nodes; ++k)
    for (int p = node_start_[k]; p < node_start_[k + 1]; ++p)
      for (int q = node_start_[k]; q < node_start_[k + 1]; ++q)
        if (node_links_[size_t(p)] >= node_links_[size_t(q)])
          triplets.emplace_back(node_links_[size_t(p)], node_links_[size_t(q)], 1.0);
  A_.resize(m, m);
  A_.setFromTriplets(triplets.begin(), triplets.end());
  A_.makeCompressed();
  // Where each (i, j, node) contribution lands among A's stored values.
  const auto value_index = [&](int row, int col) {
    const int* begin = A_.innerIndexPtr() + A_.outerIndexPtr()[col];
    const int* end = A_.innerIndexPtr() + A_.outerIndexPtr()[col + 1];
    return int(std::lower_bound(begin, end, row) - A_.innerIndexPtr());
  };
  terms_.clear();
  for (size_t k = 0; k < nodes; ++k)
    for (int p = node_start_[k]; p < node_start_[k + 1]; ++p)
      for (int q = node_start_[k]; q < node_start_[k + 1]; ++q) {
        const int i = node_links_[size_t(p)], j = node_links_[size_t(q)];
        if (i >= j) terms_.push_back({value_index(i, j), int(k), gradient_index(i, k), gradient_index(j, k)});
      }
  diagonal_.resize(size_t(m));
  for (int i = 0; i < m; ++i) diagonal_[size_t(i)] = value_index(i, i);
  solver_.analyzePattern(A_);
  gradient_.resize(2 * size_t(m));
  pulley_.assign(size_t(m), Vector3d::Zero());
  has_pulley_.assign(size_t(m), 0);
  dx_.resize(nodes);
  error_.resize(m);
  lambda_.resize(m);
}

int FastProjection::gradient_index(int link, size_t node) const {
  return 2 * link + (links_[size_t(link)].a == int(node) ? 0 : 1);
}

void FastProjection::set_pulley(size_t link, const Vector3d& point) {
  pulley_[link] = point;
  has_pulley_[link] = 1;
}

void FastProjection::clear_pulleys() { std::fill(has_pulley_.begin(), has_pulley_.end(), 0); }

// The link's length, straight or over its pulley point p (a link wrapping the table's rim):
// |x_a − p| + |p − x_b|, with its gradients at both ends into gradient_ when asked.
double FastProjection::path_length(size_t i, const std::vector<Vector3d>& x, bool gradients) {
  const Vector3d &a = x[size_t(links_[i].a)], &b = x[size_t(links_[i].b)];
  const auto unit = [](const Vector3d& v) { const double n = v.norm(); return n > 1e-12 ? Vector3d(v / n) : Vector3d::UnitX(); };
  if (!has_pulley_[i]) {
    if (gradients) gradient_[2 * i + 1] = unit(b - a), gradient_[2 * i] = -gradient_[2 * i + 1];
    return (b - a).norm();
  }
  if (gradients) gradient_[2 * i] = unit(a - pulley_[i]), gradient_[2 * i + 1] = unit(b - pulley_[i]);
  return (a - pulley_[i]).norm() + (b - pulley_[i]).norm();
}

double FastProjection::max_strain(const std::vector<Vector3d>& x) const {
  double largest = 0;
  for (const Link& link : links_)
    largest = std::max(largest, std::abs((x[size_t(link.b)] - x[size_t(link.a)]).norm() / link.rest_length - 1));
  return largest;
}

// A = J W Jᵀ: the sum over shared nodes k of w_k ∇_k C_i · P_k ∇_k C_j (for a straight link
// ∇_a C = −g, ∇_b C = +g, g its unit direction).
void FastProjection::assemble(const std::vector<double>& inverse_mass, const std::vector<Eigen::Matrix3d>* freedom) {
  double* values = A_.valuePtr();
  std::fill(values, values + A_.nonZeros(), 0.0);
  for (const Term& t : terms_) {
    const double w = inverse_mass[size_t(t.node)];
    if (w == 0) continue;
    const Vector3d& gi = gradient_[size_t(t.gi)];
    const Vector3d& gj = gradient_[size_t(t.gj)];
    values[t.value] += w * (freedom ? gi.dot((*freedom)[size_t(t.node)] * gj) : gi.dot(gj));
  }
  for (size_t i = 0; i < links_.size(); ++i) values[diagonal_[i]] *= 1 + damping_;
  // A link that cannot change its length (both ends fixed, or their freedom nearly orthogonal
  // to it, locked by contacts) is left alone: C_i = 0 and a regular diagonal; its off-diagonal
  // entries are as small as its locked diagonal, so the matrix stays well conditioned.
  for (size_t i = 0; i < links_.size(); ++i) {
    const Link& link = links_[i];
    const double free_weight = inverse_mass[size_t(link.a)] + inverse_mass[size_t(link.b)];
    if (values[diagonal_[i]] <= kLocked * free_weight || free_weight == 0)
      values[diagonal_[i]] = std::max(free_weight, 1.0), error_[Eigen::Index(i)] = 0;
  }
}

// A backtracking line search on the summed squared strain (the largest strain may rise for a
// step while the others fall): a nearly singular system (a chain locked by contacts) can ask
// for a huge step; the full Newton step is taken whenever it helps.
double FastProjection::squared_strain(const std::vector<Vector3d>& x) {
  double sum = 0;
  for (size_t i = 0; i < links_.size(); ++i) {
    const double strain = path_length(i, x, false) / links_[i].rest_length - 1;
    sum += strain * strain;
  }
  return sum;
}

bool FastProjection::take_step(std::vector<Vector3d>& x, std::vector<char>& moved) {
  const double before = squared_strain(x);
  start_ = x;
  double scale = 1;
  for (int halving = 0; halving < kHalvings; ++halving, scale /= 2) {
    for (size_t k = 0; k < dx_.size(); ++k) x[k] = start_[k] + scale * dx_[k];
    if (squared_strain(x) < before) {
      for (size_t k = 0; k < dx_.size(); ++k) moved[k] |= dx_[k] != Vector3d::Zero();
      return true;
    }
  }
  x = start_;  // no step helped: leave the positions as they were
  return false;
}

bool FastProjection::iterate(std::vector<Vector3d>& x, const std::vector<double>& inverse_mass, double band,
                             std::vector<char>& moved, const std::vector<Eigen::Matrix3d>* freedom) {
  for (size_t i = 0; i < links_.size(); ++i) {
    const Link& link = links_[i];
    const double length = path_length(i, x, true);
    const double target = std::clamp(length, (1 - band) * link.rest_length, (1 + band) * link.rest_length);
    error_[Eigen::Index(i)] = length - target;
  }
  assemble(inverse_mass, freedom);
  solver_.factorize(A_);
  if (solver_.info() != Eigen::Success) return false;
  lambda_ = solver_.solve(error_);
  if (!lambda_.allFinite()) return false;
  // Δx_k = −w_k P_k Σ_i λ_i ∇_k C_i over the links at node k.
  for (size_t k = 0; k < dx_.size(); ++k) {
    dx_[k].setZero();
    const double w = inverse_mass[k];
    if (w == 0) continue;
    for (int p = node_start_[k]; p < node_start_[k + 1]; ++p) {
      const int i = node_links_[size_t(p)];
      dx_[k] -= (w * lambda_[i]) * gradient_[size_t(gradient_index(i, k))];
    }
    if (freedom) dx_[k] = (*freedom)[k] * dx_[k];
  }
  return take_step(x, moved);
}

ProjectionResult FastProjection::project(std::vector<Vector3d>& x, const std::vector<double>& inverse_mass,
                                         double tolerance, double band, int max_iterations,
                                         std::vector<char>& moved) {
  ProjectionResult result;
  result.max_strain = max_strain(x);
  while (result.max_strain > tolerance && result.iterations < max_iterations) {
    if (!iterate(x, inverse_mass, band, moved)) break;
    ++result.iterations;
    result.max_strain = max_strain(x);
  }
  return result;
}

}  // namespace clothloop::sim_detail
