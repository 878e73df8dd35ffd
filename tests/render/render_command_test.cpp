// `clothloop render` end to end: outputs, the camera YAML beside the depth, and exit code 2
// with a clear message for bad input. Runs the program with no DISPLAY.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "clothloop/core/camera.h"
#include "clothloop/core/depth_image.h"
#include "clothloop/core/files.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;

class RenderCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(CLOTHLOOP_EXE)) << "clothloop binary not built: " << CLOTHLOOP_EXE;
    dir_ = fs::temp_directory_path() / ("clothloop_render_command_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A flat 0.4 m square (OBJ, 3×3 nodes) 20 mm above the table.
    std::ofstream obj(dir_ / "flat.obj");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) obj << "v " << -0.2 + 0.2 * c << " " << -0.2 + 0.2 * r << " 0.02\n";
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c) {
        const int a = r * 3 + c + 1;
        obj << "f " << a << " " << a + 1 << " " << a + 4 << "\nf " << a << " " << a + 4 << " " << a + 3 << "\n";
      }
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  // Runs `clothloop render ARGS` without a display; returns the exit code, stderr in `errors`.
  int run(const std::string& args, std::string* errors = nullptr) {
    const fs::path err = dir_ / "stderr.txt";
    const std::string command = "cd '" + dir_.string() + "' && env -u DISPLAY -u WAYLAND_DISPLAY '" +
                                std::string(CLOTHLOOP_EXE) + "' -q render " + args + " 2> '" + err.string() + "'";
    const int status = std::system(command.c_str());
    if (errors) *errors = read_file(err);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
};

TEST_F(RenderCommand, PointDepthSourceSeesTheSamePlaneAndReportsItsDifferenceFromOsmesa) {
  // The 3×3 OBJ is no grid: the point path interpolates its triangles' planes, which for a
  // flat square is exact. Without -q the log carries the comparison with OSMesa.
  const fs::path err = dir_ / "points_stderr.txt";
  const std::string command = "cd '" + dir_.string() + "' && env -u DISPLAY '" + std::string(CLOTHLOOP_EXE) +
                              "' render --state flat.obj --depth p.tif --depth-source points > '" + err.string() + "' 2>&1";
  ASSERT_EQ(WEXITSTATUS(std::system(command.c_str())), 0);
  const cv::Mat1f depth = read_depth_image(dir_ / "p.tif");
  EXPECT_NEAR(depth(240, 320), 0.979f, 1e-5);
  EXPECT_NEAR(depth(10, 320), 1.000f, 1e-5);
  const std::string log = read_file(err);
  EXPECT_NE(log.find("point path vs OSMesa depth"), std::string::npos) << log;
  EXPECT_NE(log.find("mean 0.000 mm"), std::string::npos) << log;
}

TEST_F(RenderCommand, WritesDepthCameraColourMaskAndCloud) {
  ASSERT_EQ(run("--state flat.obj --depth out/d.png --rgb out/c.png --mask out/m.png --cloud out/p.ply --noise none"), 0);
  const cv::Mat1f depth = read_depth_image(dir_ / "out/d.png");
  ASSERT_EQ(depth.size(), cv::Size(640, 480));  // the default scene's camera
  // 1 m camera, cloth mid-surface 20 mm up, its top half the 2 mm thickness higher: 979 mm.
  EXPECT_FLOAT_EQ(depth(240, 320), 0.979f);
  EXPECT_FLOAT_EQ(depth(10, 320), 1.000f);       // the table top
  const Camera camera = read_camera_yaml(dir_ / "out/d.yaml");
  EXPECT_DOUBLE_EQ(camera.camera_to_world.translation().z(), 1.0);
  for (const char* file : {"out/c.png", "out/m.png", "out/p.ply"}) EXPECT_TRUE(fs::exists(dir_ / file)) << file;
}

TEST_F(RenderCommand, UsesTheCameraFile) {
  write_camera_yaml(dir_ / "cam.yaml", Camera::looking_down(0.5, 160, 120, 100, 100));
  ASSERT_EQ(run("--state flat.obj --camera cam.yaml --depth d.tif"), 0);
  const cv::Mat1f depth = read_depth_image(dir_ / "d.tif");
  ASSERT_EQ(depth.size(), cv::Size(160, 120));
  EXPECT_NEAR(depth(60, 80), 0.479f, 1e-5);  // 0.5 m camera, the cloth's top 21 mm up
}

TEST_F(RenderCommand, KinectNoiseIsSeeded) {
  ASSERT_EQ(run("--state flat.obj --depth a.tif --noise kinect --seed 4"), 0);
  ASSERT_EQ(run("--state flat.obj --depth b.tif --noise kinect --seed 4"), 0);
  ASSERT_EQ(run("--state flat.obj --depth c.tif --noise kinect --seed 5"), 0);
  const cv::Mat1f a = read_depth_image(dir_ / "a.tif"), c = read_depth_image(dir_ / "c.tif");
  EXPECT_EQ(read_file(dir_ / "a.tif"), read_file(dir_ / "b.tif"));  // same seed: same bytes
  int differing = 0;
  for (int v = 200; v < 280; ++v)
    for (int u = 280; u < 360; ++u) differing += a(v, u) != c(v, u);
  EXPECT_GT(differing, 1000);  // another seed: other noise (σ 1.4 mm vs 1 mm steps)
  EXPECT_NEAR(a(240, 320), 0.98f, 0.01);
}

TEST_F(RenderCommand, BadCameraYamlExitsWithCodeTwoNamingFileAndField) {
  std::ofstream(dir_ / "bad.yaml") << "width: 640\nheight: 480\nfx: 525\nfy: 525\ncx: 319.5\npose: [1, 0, 0, 0]\n";
  std::string errors;
  EXPECT_EQ(run("--state flat.obj --camera bad.yaml --depth d.png", &errors), 2);
  EXPECT_NE(errors.find("bad.yaml"), std::string::npos) << errors;
  EXPECT_NE(errors.find("cy"), std::string::npos) << errors;
  EXPECT_FALSE(fs::exists(dir_ / "d.png"));
}

TEST_F(RenderCommand, OtherBadInputExitsWithCodeTwo) {
  std::string errors;
  EXPECT_EQ(run("--state flat.obj --depth d.jpg", &errors), 2);
  EXPECT_NE(errors.find("d.jpg"), std::string::npos) << errors;
  EXPECT_EQ(run("--state flat.obj --depth d.png --noise kinnect", &errors), 2);
  EXPECT_EQ(run("--state missing.ply --depth d.png", &errors), 2);
  EXPECT_NE(errors.find("missing.ply"), std::string::npos) << errors;
}

}  // namespace
}  // namespace clothloop
