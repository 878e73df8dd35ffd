#include "clothloop/render/depth_output.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <string>

#include "clothloop/core/depth_image.h"
#include "clothloop/core/files.h"

namespace clothloop {

std::filesystem::path camera_yaml_beside(const std::filesystem::path& depth_path) {
  std::filesystem::path yaml = depth_path;
  yaml.replace_extension(".yaml");
  return yaml;
}

void write_depth_with_camera(const std::filesystem::path& depth_path, const cv::Mat1f& depth_m,
                             const Camera& camera) {
  write_depth_image(depth_path, depth_m);
  write_camera_yaml(camera_yaml_beside(depth_path), camera);
}

std::vector<Eigen::Vector3d> back_project(const cv::Mat1f& depth_m, const Camera& camera) {
  std::vector<Eigen::Vector3d> points;
  for (int v = 0; v < depth_m.rows; ++v)
    for (int u = 0; u < depth_m.cols; ++u) {
      const float z = depth_m(v, u);
      if (std::isfinite(z) && z > 0) points.push_back(camera.point_in_world(u, v, z));
    }
  return points;
}

void write_point_cloud_ply(const std::filesystem::path& path,
                           const std::vector<Eigen::Vector3d>& points_m) {
  std::string bytes = "ply\nformat binary_little_endian 1.0\ncomment clothloop point cloud, world frame, metres\n"
                      "element vertex " + std::to_string(points_m.size()) +
                      "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  const size_t header = bytes.size();
  bytes.resize(header + points_m.size() * 3 * sizeof(float));
  char* out = bytes.data() + header;
  static_assert(std::endian::native == std::endian::little, "PLY writer assumes a little-endian host");
  for (const auto& p : points_m) {
    const float xyz[3] = {float(p.x()), float(p.y()), float(p.z())};
    std::memcpy(out, xyz, sizeof xyz);
    out += sizeof xyz;
  }
  write_file_atomically(path, bytes);
}

}  // namespace clothloop
