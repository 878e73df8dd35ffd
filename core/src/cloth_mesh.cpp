#include "clothloop/core/cloth_mesh.h"

#include <Eigen/Geometry>

namespace clothloop {

std::vector<std::array<int, 3>> grid_faces(int rows, int cols) {
  std::vector<std::array<int, 3>> faces;
  faces.reserve(size_t(std::max(0, 2 * (rows - 1) * (cols - 1))));
  for (int r = 0; r + 1 < rows; ++r) {
    for (int c = 0; c + 1 < cols; ++c) {
      const int a = r * cols + c, b = a + 1, d = a + cols, e = d + 1;  // a b / d e
      if ((r + c) % 2 == 0) {
        faces.push_back({a, b, e});
        faces.push_back({a, e, d});
      } else {
        faces.push_back({a, b, d});
        faces.push_back({b, e, d});
      }
    }
  }
  return faces;
}

double surface_area(const ClothMesh& mesh) {
  double area = 0;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d& p0 = mesh.positions[size_t(f[0])];
    area += 0.5 * (mesh.positions[size_t(f[1])] - p0).cross(mesh.positions[size_t(f[2])] - p0).norm();
  }
  return area;
}

}  // namespace clothloop
