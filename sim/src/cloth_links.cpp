#include "cloth_links.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace clothloop::sim_detail {
namespace {

std::vector<Link> grid_links(const ClothState& state) {
  const ClothMesh& m = state.mesh;
  const double dx = state.rest_spacing[0], dy = state.rest_spacing[1];
  const double diagonal = std::hypot(dx, dy);
  std::vector<Link> links;
  auto add = [&](int r0, int c0, int r1, int c1, double rest, LinkKind kind) {
    if (r1 < m.rows && c1 >= 0 && c1 < m.cols) links.push_back({m.node(r0, c0), m.node(r1, c1), rest, kind});
  };
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) {
      add(r, c, r, c + 1, dx, LinkKind::kStructural);
      add(r, c, r + 1, c, dy, LinkKind::kStructural);
    }
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) {
      add(r, c, r + 1, c + 1, diagonal, LinkKind::kShear);
      add(r, c, r + 1, c - 1, diagonal, LinkKind::kShear);
    }
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) {
      add(r, c, r, c + 2, 2 * dx, LinkKind::kBending);
      add(r, c, r + 2, c, 2 * dy, LinkKind::kBending);
    }
  return links;
}

std::vector<Link> mesh_links(const ClothState& state) {
  const auto& x = state.mesh.positions;
  // edge (low, high) -> vertices opposite to it in the faces that share it
  std::map<std::pair<int, int>, std::vector<int>> opposite;
  for (const auto& f : state.mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[size_t(k)], b = f[size_t((k + 1) % 3)];
      opposite[{std::min(a, b), std::max(a, b)}].push_back(f[size_t((k + 2) % 3)]);
    }
  std::vector<Link> links;
  auto distance = [&](int a, int b) { return (x[size_t(a)] - x[size_t(b)]).norm(); };
  for (const auto& [edge, others] : opposite) {
    links.push_back({edge.first, edge.second, distance(edge.first, edge.second), LinkKind::kStructural});
  }
  for (const auto& [edge, others] : opposite) {
    if (others.size() == 2 && others[0] != others[1])
      links.push_back({others[0], others[1], distance(others[0], others[1]), LinkKind::kBending});
  }
  return links;
}

}  // namespace

std::vector<Eigen::Vector3d> rest_positions(const ClothState& state) {
  const ClothMesh& m = state.mesh;
  if (!(m.is_grid() && state.rest_spacing[0] > 0)) return m.positions;
  std::vector<Eigen::Vector3d> rest(m.positions.size());
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) rest[size_t(m.node(r, c))] = {c * state.rest_spacing[0], r * state.rest_spacing[1], 0};
  return rest;
}

std::vector<Link> cloth_links(const ClothState& state) {
  if (!state.constraints.empty()) return state.constraints;  // the paper's loaded spring list
  if (state.mesh.is_grid() && state.rest_spacing[0] > 0 && state.rest_spacing[1] > 0)
    return grid_links(state);
  return mesh_links(state);
}

}  // namespace clothloop::sim_detail

namespace clothloop::sim_detail {

double membrane_spring_constant(LinkKind kind, const FabricMaterial& fabric) {
  switch (kind) {
    case LinkKind::kStructural: return fabric.stretch_stiffness - fabric.shear_stiffness;
    case LinkKind::kShear: return fabric.shear_stiffness;
    case LinkKind::kBending: return 0.0;
  }
  return 0.0;
}

}  // namespace clothloop::sim_detail
