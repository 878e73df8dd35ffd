#include "clothloop/core/camera.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"

namespace clothloop {

Camera Camera::looking_down(double distance, int width, int height, double fx, double fy, double x,
                            double y) {
  Camera camera;
  camera.width = width;
  camera.height = height;
  camera.fx = fx;
  camera.fy = fy;
  camera.cx = (width - 1) / 2.0;
  camera.cy = (height - 1) / 2.0;
  Eigen::Matrix3d rotation;  // columns: camera x, y, z axes in the world frame
  rotation.col(0) = Eigen::Vector3d(1, 0, 0);
  rotation.col(1) = Eigen::Vector3d(0, -1, 0);
  rotation.col(2) = Eigen::Vector3d(0, 0, -1);
  camera.camera_to_world.linear() = rotation;
  camera.camera_to_world.translation() = Eigen::Vector3d(x, y, distance);
  return camera;
}

namespace {

std::string where(const std::filesystem::path& path, const YAML::Node& node) {
  return path.string() + ":" + std::to_string(node.Mark().line + 1);
}

template <typename T>
T required(const std::filesystem::path& path, const YAML::Node& root, const char* key) {
  const YAML::Node node = root[key];
  if (!node) throw InputError(path.string() + ": camera field '" + key + "' is missing");
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(where(path, node) + ": camera field '" + key + "' has the wrong type");
  }
}

}  // namespace

Camera read_camera_yaml(const std::filesystem::path& path) {
  YAML::Node root;
  try {
    root = YAML::Load(read_file(path));
  } catch (const YAML::Exception& e) {
    throw InputError(path.string() + ":" + std::to_string(e.mark.line + 1) +
                     ": malformed camera YAML: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(path.string() + ": camera YAML must be a mapping");
  Camera camera;
  camera.width = required<int>(path, root, "width");
  camera.height = required<int>(path, root, "height");
  camera.fx = required<double>(path, root, "fx");
  camera.fy = required<double>(path, root, "fy");
  camera.cx = required<double>(path, root, "cx");
  camera.cy = required<double>(path, root, "cy");
  if (camera.width < 1 || camera.height < 1)
    throw InputError(path.string() + ": camera width and height must be positive");
  if (!(camera.fx > 0) || !(camera.fy > 0) || !std::isfinite(camera.fx) || !std::isfinite(camera.fy))
    throw InputError(path.string() + ": camera fx and fy must be positive");
  if (const YAML::Node unit = root["depth_unit"]) {
    const double value = required<double>(path, root, "depth_unit");
    if (std::abs(value - 0.001) > 1e-12)
      throw InputError(where(path, unit) + ": depth_unit must be 0.001 (depth PNGs are in mm)");
  }
  const auto pose = required<std::vector<double>>(path, root, "pose");
  if (pose.size() != 16)
    throw InputError(where(path, root["pose"]) + ": camera field 'pose' needs 16 numbers (4x4 row-major)");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = pose[size_t(i)];
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if (!m.allFinite() || (r * r.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      r.determinant() < 0 || m.row(3).transpose() != Eigen::Vector4d(0, 0, 0, 1))
    throw InputError(where(path, root["pose"]) + ": camera field 'pose' is not a rigid transform");
  camera.camera_to_world.matrix() = m;
  return camera;
}

void write_camera_yaml(const std::filesystem::path& path, const Camera& camera) {
  std::ostringstream out;
  out.precision(17);
  out << "width: " << camera.width << "\nheight: " << camera.height << "\nfx: " << camera.fx
      << "\nfy: " << camera.fy << "\ncx: " << camera.cx << "\ncy: " << camera.cy << "\npose: [";
  const Eigen::Matrix4d& m = camera.camera_to_world.matrix();
  for (int i = 0; i < 16; ++i) out << (i ? ", " : "") << m(i / 4, i % 4);
  out << "]\ndepth_unit: 0.001\n";
  write_file_atomically(path, out.str());
}

}  // namespace clothloop
