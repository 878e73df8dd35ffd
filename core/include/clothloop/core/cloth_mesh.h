// The cloth surface as every module sees it: a triangle mesh, optionally a regular grid.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace clothloop {

/// A triangle mesh of the cloth in the world frame (metres; z up, table top at z = 0).
/// When the cloth is a regular grid, `rows * cols == positions.size()` and node (r, c) has
/// index r * cols + c, with c running along +x and r along +y of the flat cloth.
struct ClothMesh {
  std::vector<Eigen::Vector3d> positions;
  std::vector<std::array<int, 3>> faces;  ///< counter-clockwise seen from +z when flat
  int rows = 0;                           ///< 0 when the mesh is not a grid
  int cols = 0;

  bool is_grid() const { return rows > 0 && cols > 0 && rows * cols == int(positions.size()); }
  int node(int row, int col) const { return row * cols + col; }
};

/// Two triangles per grid cell, split along alternating diagonals so the mesh has no
/// preferred direction (a uniform split makes the cloth fold more easily along one diagonal).
std::vector<std::array<int, 3>> grid_faces(int rows, int cols);

/// Area of the mesh (m²), the sum of its triangle areas.
double surface_area(const ClothMesh& mesh);

}  // namespace clothloop
