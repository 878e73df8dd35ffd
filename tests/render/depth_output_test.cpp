// Depth images carry their camera YAML; point clouds are the back-projected pixels.
#include "clothloop/render/depth_output.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "clothloop/core/depth_image.h"
#include "clothloop/core/files.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;

// Removes this process's scratch folder when the test program ends.
struct ScratchCleanup {
  ~ScratchCleanup() {
    std::error_code ignored;
    fs::remove_all(fs::temp_directory_path() / ("clothloop_depth_output_" + std::to_string(::getpid())), ignored);
  }
} scratch_cleanup;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("clothloop_depth_output_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

TEST(DepthOutput, CameraYamlSitsBesideTheDepthImage) {
  EXPECT_EQ(camera_yaml_beside("out/d.png"), fs::path("out/d.yaml"));
  EXPECT_EQ(camera_yaml_beside("frames/0007.tif"), fs::path("frames/0007.yaml"));
  const Camera camera = Camera::looking_down(0.8, 64, 48, 60, 61);
  cv::Mat1f depth(48, 64, 0.8f);
  depth(0, 0) = NAN;
  const fs::path path = scratch("d.png");
  write_depth_with_camera(path, depth, camera);
  const cv::Mat1f back = read_depth_image(path);
  EXPECT_TRUE(std::isnan(back(0, 0)));
  EXPECT_FLOAT_EQ(back(10, 10), 0.8f);
  const Camera read = read_camera_yaml(camera_yaml_beside(path));
  EXPECT_EQ(read.width, 64);
  EXPECT_DOUBLE_EQ(read.fy, 61);
  EXPECT_TRUE(read.camera_to_world.isApprox(camera.camera_to_world));
}

TEST(DepthOutput, BackProjectionInvertsProjection) {
  const Camera camera = Camera::looking_down(1.0, 40, 30, 35, 35);
  cv::Mat1f depth(30, 40, NAN);
  depth(7, 11) = 0.95f;
  depth(20, 33) = 0.99f;
  const auto points = back_project(depth, camera);
  ASSERT_EQ(points.size(), 2u);
  const Eigen::Vector3d pixel = camera.project(points[0]);
  EXPECT_NEAR(pixel.x(), 11, 1e-9);
  EXPECT_NEAR(pixel.y(), 7, 1e-9);
  EXPECT_NEAR(points[0].z(), 1.0 - 0.95, 1e-6);  // looking down from 1 m
}

TEST(DepthOutput, PointCloudPlyHoldsThePointsInFloat) {
  const std::vector<Eigen::Vector3d> points{{0.1, -0.2, 0.003}, {1.5, 2.5, -0.25}};
  const fs::path path = scratch("cloud.ply");
  write_point_cloud_ply(path, points);
  const std::string bytes = read_file(path);
  const std::string end = "end_header\n";
  const size_t body = bytes.find(end) + end.size();
  EXPECT_NE(bytes.find("element vertex 2\n"), std::string::npos);
  EXPECT_NE(bytes.find("format binary_little_endian 1.0"), std::string::npos);
  ASSERT_EQ(bytes.size() - body, 2 * 3 * sizeof(float));
  float xyz[6];
  std::memcpy(xyz, bytes.data() + body, sizeof xyz);
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(xyz[i], float(points[size_t(i / 3)][i % 3]));
}

}  // namespace
}  // namespace clothloop
