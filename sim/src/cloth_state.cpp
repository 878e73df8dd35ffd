#include "clothloop/sim/cloth_state.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "clothloop/core/table.h"

namespace clothloop {

ClothState flat_cloth(const Scene& scene, double height) {
  const int cols = scene.cloth.resolution[0], rows = scene.cloth.resolution[1];
  const double dx = scene.cloth.size[0] / (cols - 1), dy = scene.cloth.size[1] / (rows - 1);
  const Table table(scene.table);
  ClothState state;
  state.mesh.rows = rows;
  state.mesh.cols = cols;
  state.rest_spacing = {dx, dy};
  const double z = scene.cloth.thickness / 2 + height;  // node centres sit half a thickness up
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      state.mesh.positions.push_back(table.X_WT * Eigen::Vector3d((c - (cols - 1) / 2.0) * dx,
                                                                  (r - (rows - 1) / 2.0) * dy, z));
  state.mesh.faces = grid_faces(rows, cols);
  state.velocities.assign(state.mesh.positions.size(), Eigen::Vector3d::Zero());
  // Each node carries the mass of the area it stands for (a cell, half a cell on an edge, a
  // quarter at a corner), so the cloth's weight per area is uniform up to its border.
  auto share = [](int i, int n) { return (i == 0 || i == n - 1) ? 0.5 : 1.0; };
  const double per_cell = scene.cloth.mass / double((rows - 1) * (cols - 1));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) state.masses.push_back(per_cell * share(r, rows) * share(c, cols));
  return state;
}

double max_structural_strain(const ClothState& state) {
  const ClothMesh& m = state.mesh;
  if (!m.is_grid()) return 0.0;
  double strain = 0;
  auto check = [&](int a, int b, double rest) {
    strain = std::max(strain, std::abs((m.positions[size_t(a)] - m.positions[size_t(b)]).norm() - rest) / rest);
  };
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) {
      if (c + 1 < m.cols) check(m.node(r, c), m.node(r, c + 1), state.rest_spacing[0]);
      if (r + 1 < m.rows) check(m.node(r, c), m.node(r + 1, c), state.rest_spacing[1]);
    }
  return strain;
}

}  // namespace clothloop
