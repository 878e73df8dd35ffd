// The pinhole camera: projection and back-projection are inverses; the YAML round-trips.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "clothloop/core/camera.h"
#include "clothloop/core/errors.h"

namespace clothloop {
namespace {

TEST(Camera, LookingDownSeesTheTableCentreAtThePrincipalPoint) {
  const Camera camera = Camera::looking_down(1.0);
  const Eigen::Vector3d p = camera.project({0, 0, 0});
  EXPECT_NEAR(p.x(), 319.5, 1e-9);
  EXPECT_NEAR(p.y(), 239.5, 1e-9);
  EXPECT_NEAR(p.z(), 1.0, 1e-12);
  // World +x is image right, world +y is image up (smaller v).
  EXPECT_GT(camera.project({0.1, 0, 0}).x(), 319.5);
  EXPECT_LT(camera.project({0, 0.1, 0}).y(), 239.5);
}

TEST(Camera, BackProjectionInvertsProjection) {
  const Camera camera = Camera::looking_down(1.2, 640, 480, 525, 530, 0.05, -0.02);
  const Eigen::Vector3d world(0.13, -0.21, 0.04);
  const Eigen::Vector3d uvz = camera.project(world);
  EXPECT_LT((camera.point_in_world(uvz.x(), uvz.y(), uvz.z()) - world).norm(), 1e-12);
}

TEST(Camera, YamlRoundTripAndMissingField) {
  const auto dir = std::filesystem::temp_directory_path() / ("clothloop_camera_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const Camera camera = Camera::looking_down(0.9, 320, 240, 300, 310, 0.1, 0.2);
  write_camera_yaml(dir / "cam.yaml", camera);
  const Camera back = read_camera_yaml(dir / "cam.yaml");
  EXPECT_EQ(back.width, 320);
  EXPECT_DOUBLE_EQ(back.fy, 310);
  EXPECT_TRUE(back.camera_to_world.isApprox(camera.camera_to_world, 1e-15));

  std::ofstream(dir / "bad.yaml") << "width: 640\nheight: 480\nfx: 525\nfy: 525\ncx: 319.5\n";
  try {
    read_camera_yaml(dir / "bad.yaml");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'cy'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace clothloop
