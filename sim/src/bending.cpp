#include "bending.h"

#include "cloth_links.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace clothloop::sim_detail {
namespace {

using Eigen::Vector3d;
using Triplets = std::vector<Eigen::Triplet<double>>;

/// What the rest mesh says about one edge: the summed cotangents of the angles facing it, and
/// how many faces it borders (1: boundary).
struct EdgeInfo {
  double cotangents = 0;
  int faces = 0;
};

/// The operator's row at one node: L_i x = Σ coefficient·x_node.
struct LaplacianRow {
  std::vector<std::pair<int, double>> entries;
  double area = 0;  // A_i (m²)
};

/// Adds A_i L_iᵀ L_i to Q.
void add_row(const LaplacianRow& row, Triplets& q) {
  for (const auto& [a, ca] : row.entries)
    for (const auto& [b, cb] : row.entries) q.emplace_back(a, b, row.area * ca * cb);
}

/// Interior node: (Δx)_i = 1/(2A_i) Σ_j (cot α_ij + cot β_ij)(x_j − x_i).
LaplacianRow interior_row(int i, const std::vector<std::pair<int, double>>& neighbours, double area) {
  LaplacianRow row{{}, area};
  double diagonal = 0;
  for (const auto& [j, cotangents] : neighbours) {
    const double c = cotangents / (2 * area);
    row.entries.emplace_back(j, c);
    diagonal -= c;
  }
  row.entries.emplace_back(i, diagonal);
  return row;
}

/// Boundary node between boundary neighbours p and q: the second derivative along the boundary
/// curve, 2/(l_p + l_q)·((x_p − x_i)/l_p + (x_q − x_i)/l_q). Empty where the rest boundary is not
/// straight (corners): there it would not vanish on the flat cloth.
LaplacianRow boundary_row(int i, int p, int q, const std::vector<Vector3d>& rest, double area) {
  const double lp = (rest[size_t(p)] - rest[size_t(i)]).norm(), lq = (rest[size_t(q)] - rest[size_t(i)]).norm();
  if (lp <= 0 || lq <= 0) return {};
  const double ap = 2 / ((lp + lq) * lp), aq = 2 / ((lp + lq) * lq);
  const Vector3d flat = ap * rest[size_t(p)] + aq * rest[size_t(q)] - (ap + aq) * rest[size_t(i)];
  if (flat.norm() * (lp + lq) > 1e-6) return {};  // the boundary turns here
  return {{{p, ap}, {q, aq}, {i, -(ap + aq)}}, area};
}

}  // namespace

Eigen::SparseMatrix<double> bending_matrix(const std::vector<Vector3d>& rest,
                                           const std::vector<std::array<int, 3>>& faces) {
  const int n = int(rest.size());
  std::map<std::pair<int, int>, EdgeInfo> edges;
  std::vector<double> area(static_cast<size_t>(n), 0.0);
  for (const auto& f : faces) {
    const Vector3d normal = (rest[size_t(f[1])] - rest[size_t(f[0])]).cross(rest[size_t(f[2])] - rest[size_t(f[0])]);
    const double twice_area = normal.norm();
    const double scale = (rest[size_t(f[1])] - rest[size_t(f[0])]).squaredNorm();
    if (!(twice_area > 1e-9 * scale)) continue;  // degenerate: no angles, no area
    for (int k = 0; k < 3; ++k) {
      const int i = f[size_t(k)], j = f[size_t((k + 1) % 3)], l = f[size_t((k + 2) % 3)];
      // the angle at i faces edge (j, l): cot = (e_ij · e_il) / |e_ij × e_il|
      const double cot = (rest[size_t(j)] - rest[size_t(i)]).dot(rest[size_t(l)] - rest[size_t(i)]) / twice_area;
      EdgeInfo& e = edges[std::minmax(j, l)];
      e.cotangents += cot;
      ++e.faces;
      area[size_t(i)] += twice_area / 6;  // a third of the face
    }
  }
  std::vector<std::vector<std::pair<int, double>>> neighbours(static_cast<size_t>(n));
  std::vector<std::vector<int>> boundary_neighbours(static_cast<size_t>(n));
  for (const auto& [ends, e] : edges) {
    neighbours[size_t(ends.first)].emplace_back(ends.second, e.cotangents);
    neighbours[size_t(ends.second)].emplace_back(ends.first, e.cotangents);
    if (e.faces == 1) {
      boundary_neighbours[size_t(ends.first)].push_back(ends.second);
      boundary_neighbours[size_t(ends.second)].push_back(ends.first);
    }
  }
  Triplets q;
  for (int i = 0; i < n; ++i) {
    if (area[size_t(i)] <= 0) continue;  // in no (proper) face
    const auto& b = boundary_neighbours[size_t(i)];
    if (b.empty()) add_row(interior_row(i, neighbours[size_t(i)], area[size_t(i)]), q);
    else if (b.size() == 2) add_row(boundary_row(i, b[0], b[1], rest, area[size_t(i)]), q);
    // more than two boundary edges at a node: not a manifold boundary; no bending term there
  }
  Eigen::SparseMatrix<double> Q(n, n);
  Q.setFromTriplets(q.begin(), q.end());
  return Q;
}

Eigen::SparseMatrix<double> grid_bending_matrix(int rows, int cols, double dx, double dy) {
  Triplets q;
  auto node = [cols](int r, int c) { return r * cols + c; };
  const double cell = dx * dy;
  // x_uu at every node between two others along its row; a boundary row holds half a cell.
  for (int r = 0; r < rows; ++r)
    for (int c = 1; c + 1 < cols; ++c) {
      const double area = (r == 0 || r == rows - 1) ? cell / 2 : cell;
      const double k = 1 / (dx * dx);
      add_row({{{node(r, c - 1), k}, {node(r, c), -2 * k}, {node(r, c + 1), k}}, rows > 1 ? area : dx}, q);
    }
  // x_vv likewise along the columns
  for (int c = 0; c < cols; ++c)
    for (int r = 1; r + 1 < rows; ++r) {
      const double area = (c == 0 || c == cols - 1) ? cell / 2 : cell;
      const double k = 1 / (dy * dy);
      add_row({{{node(r - 1, c), k}, {node(r, c), -2 * k}, {node(r + 1, c), k}}, cols > 1 ? area : dy}, q);
    }
  // 2 |x_uv|² at every cell centre
  for (int r = 0; r + 1 < rows; ++r)
    for (int c = 0; c + 1 < cols; ++c) {
      const double k = 1 / cell;
      add_row({{{node(r, c), k}, {node(r, c + 1), -k}, {node(r + 1, c), -k}, {node(r + 1, c + 1), k}}, 2 * cell}, q);
    }
  Eigen::SparseMatrix<double> Q(rows * cols, rows * cols);
  Q.setFromTriplets(q.begin(), q.end());
  return Q;
}

Eigen::SparseMatrix<double> bending_matrix_of(const ClothState& state) {
  const ClothMesh& m = state.mesh;
  if (m.is_grid() && state.rest_spacing[0] > 0 && state.rest_spacing[1] > 0)
    return grid_bending_matrix(m.rows, m.cols, state.rest_spacing[0], state.rest_spacing[1]);
  return bending_matrix(rest_positions(state), m.faces);
}

void multiply(const Eigen::SparseMatrix<double>& Q, const std::vector<Vector3d>& x, std::vector<Vector3d>& y) {
  y.assign(x.size(), Vector3d::Zero());
  for (int col = 0; col < Q.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(Q, col); it; ++it)
      y[size_t(it.row())] += it.value() * x[size_t(col)];
}

ImplicitBending::ImplicitBending(Eigen::SparseMatrix<double> Q, std::vector<double> masses, double rigidity,
                                 double rayleigh_beta, double dt)
    : Q_(std::move(Q)), masses_(std::move(masses)), rigidity_(rigidity), beta_(rayleigh_beta), dt_(dt) {}

/// A = M + weight K on the free nodes, identity on the kinematic ones; the free–kinematic
/// block goes to the right-hand side through `coupling`.
bool ImplicitSystem::factorise(const Eigen::SparseMatrix<double>& K, const std::vector<double>& masses,
                               const std::vector<char>& kinematic, double weight) {
  const int n = int(masses.size());
  Triplets a, c;
  for (int i = 0; i < n; ++i) a.emplace_back(i, i, kinematic[size_t(i)] ? 1.0 : masses[size_t(i)]);
  for (int col = 0; col < K.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(K, col); it; ++it) {
      const bool row_free = !kinematic[size_t(it.row())], col_free = !kinematic[size_t(col)];
      if (row_free && col_free) a.emplace_back(int(it.row()), col, weight * it.value());
      else if (row_free) c.emplace_back(int(it.row()), col, weight * it.value());
    }
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(a.begin(), a.end());
  coupling.resize(n, n);
  coupling.setFromTriplets(c.begin(), c.end());
  solver.compute(A);
  return solver.info() == Eigen::Success;
}

// rhs ← rhs − coupling · (kinematic velocities), then A v' = rhs through A = P⁻¹ L D Lᵀ P⁻ᵀ:
// each stage as Eigen performs it (a product into a zeroed temporary, then the subtraction;
// the unit-lower column sweep skipping zero entries; multiplication by 1/d; the unit-upper row
// sweep), one coordinate of a Vector3d where Eigen has one vector per coordinate.
void ImplicitSystem::solve(std::vector<Vector3d>& rhs, std::vector<Vector3d>& v, const std::vector<char>& kinematic) {
  using Iterator = Eigen::SparseMatrix<double>::InnerIterator;
  const size_t n = v.size();
  for (size_t i = 0; i < n; ++i)
    if (kinematic[i]) rhs[i] = v[i];
  coupled_.assign(n, Vector3d::Zero());
  for (int col = 0; col < coupling.outerSize(); ++col) {
    if (!kinematic[size_t(col)]) continue;  // no entries: coupling's columns are the kinematic nodes
    for (Iterator it(coupling, col); it; ++it) coupled_[size_t(it.row())] += it.value() * v[size_t(col)];
  }
  for (size_t i = 0; i < n; ++i) rhs[i] -= coupled_[i];

  const auto& L = solver.matrixL().nestedExpression();  // strictly lower, column-major
  const auto& D = solver.vectorD();
  const auto& P = solver.permutationP().indices();
  const auto& P_inverse = solver.permutationPinv().indices();
  using Eigen::Vector4d;
  std::vector<Vector4d>& y = permuted_;
  y.resize(n);
  for (size_t i = 0; i < n; ++i) y[size_t(P[Eigen::Index(i)])] << rhs[i], 0.0;
  for (int col = 0; col < L.outerSize(); ++col) {  // L y' = y
    const Vector4d t = y[size_t(col)];
    if (t.x() != 0 && t.y() != 0 && t.z() != 0) {
      for (Iterator it(L, col); it; ++it) y[size_t(it.row())] -= t * it.value();
      continue;
    }
    for (int d = 0; d < 3; ++d) {  // Eigen skips a column for a coordinate that is zero there
      if (t[d] == 0) continue;
      for (Iterator it(L, col); it; ++it) y[size_t(it.row())][d] -= t[d] * it.value();
    }
  }
  for (size_t i = 0; i < n; ++i) y[i] = (1.0 / D[Eigen::Index(i)]) * y[i];  // D y'' = y'
  for (int row = int(L.outerSize()) - 1; row >= 0; --row) {  // Lᵀ z = y''
    Vector4d t = y[size_t(row)];
    for (Iterator it(L, row); it; ++it) t -= it.value() * y[size_t(it.row())];
    y[size_t(row)] = t;
  }
  for (size_t i = 0; i < n; ++i)
    if (!kinematic[size_t(P_inverse[Eigen::Index(i)])]) v[size_t(P_inverse[Eigen::Index(i)])] = y[i].head<3>();
}

bool same_kinematic_set(const std::vector<char>& kinematic, const std::vector<double>& inverse_mass) {
  if (kinematic.size() != inverse_mass.size()) return false;
  for (size_t i = 0; i < kinematic.size(); ++i)
    if (bool(kinematic[i]) != (inverse_mass[i] == 0)) return false;
  return true;
}

/// Factorises both matrices when the kinematic set changed; false if they cannot be solved.
bool ImplicitBending::prepare(const std::vector<double>& inverse_mass) {
  if (!active()) return false;
  if (factorised_ && same_kinematic_set(kinematic_, inverse_mass)) return true;
  const size_t n = masses_.size();
  kinematic_.resize(n);
  for (size_t i = 0; i < n; ++i) kinematic_[i] = inverse_mass[i] == 0;
  // Q is semi-definite and M positive: only a NaN mass fails here
  factorised_ = elastic_.factorise(Q_, masses_, kinematic_, dt_ * dt_ * rigidity_) &&
                (beta_ <= 0 || damping_.factorise(Q_, masses_, kinematic_, dt_ * beta_ * rigidity_));
  return factorised_;
}

// Two backward-Euler solves (bending.h): the Rayleigh damping on the velocity the step starts
// with, (M + dt β G Q) v₁ = M v, then the elastic force, (M + dt² G Q) v' = M v₁ − dt G Q x.
// A rest state has v = 0, so the damping leaves it alone and only dt² caps the stiffness the
// links and contacts see.
void ImplicitBending::damp(std::vector<Vector3d>& v, const std::vector<double>& inverse_mass) {
  if (beta_ <= 0 || !prepare(inverse_mass)) return;
  const size_t n = masses_.size();
  rhs_.resize(n);
  for (size_t i = 0; i < n; ++i) rhs_[i] = masses_[i] * v[i];
  damping_.solve(rhs_, v, kinematic_);
}

void ImplicitBending::push(const std::vector<Vector3d>& x, std::vector<Vector3d>& v,
                           const std::vector<double>& inverse_mass) {
  if (!prepare(inverse_mass)) return;
  const size_t n = masses_.size();
  multiply(Q_, x, qx_);
  rhs_.resize(n);
  for (size_t i = 0; i < n; ++i) rhs_[i] = masses_[i] * v[i] - dt_ * rigidity_ * qx_[i];
  elastic_.solve(rhs_, v, kinematic_);
}

}  // namespace clothloop::sim_detail
