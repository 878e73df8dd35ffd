// Writing rendered views: depth images with their camera YAML, and point clouds.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "clothloop/core/camera.h"

namespace clothloop {

/// The camera YAML that belongs to a depth image: the same path with the extension replaced
/// by `.yaml` (d.png -> d.yaml, frames/0007.tif -> frames/0007.yaml).
std::filesystem::path camera_yaml_beside(const std::filesystem::path& depth_path);

/// Writes `depth_m` (m, NaN = none) as a 16-bit mm PNG or float32 TIFF (by extension) and
/// the camera YAML beside it (camera_yaml_beside); both atomically.
void write_depth_with_camera(const std::filesystem::path& depth_path, const cv::Mat1f& depth_m,
                             const Camera& camera);

/// World-frame points (m) of every valid depth pixel, back-projected through the camera's
/// intrinsics and pose; row-major pixel order.
std::vector<Eigen::Vector3d> back_project(const cv::Mat1f& depth_m, const Camera& camera);

/// Writes points as a binary little-endian PLY (`float x y z`, world metres), atomically.
void write_point_cloud_ply(const std::filesystem::path& path,
                           const std::vector<Eigen::Vector3d>& points_m);

}  // namespace clothloop
