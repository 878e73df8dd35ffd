// `clothloop perceive` end to end (runs the program: CLOTHLOOP_EXE), plus the library-level
// errors for bad depth and camera files.

#include <gtest/gtest.h>
#include <unistd.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "clothloop/core/camera.h"
#include "clothloop/core/depth_image.h"
#include "clothloop/core/errors.h"
#include "clothloop/perception/calibration.h"
#include "perception/synthetic.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;

fs::path scratch_dir() {
  // One folder per process: ctest runs these tests in parallel processes.
  const fs::path dir = fs::temp_directory_path() / ("clothloop_perceive_cli_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

// Built with append: GCC 12 warns falsely (-Wrestrict) on "'" + std::string.
std::string quoted(const fs::path& path) {
  std::string text(1, '\'');
  text.append(path.string()).push_back('\'');
  return text;
}

struct CommandRun {
  int code = -1;
  std::string output;  // stdout + stderr
};

// Runs `clothloop perceive <arguments>`; skips the test when the program is not built.
CommandRun perceive(const std::string& arguments) {
  const fs::path exe = CLOTHLOOP_EXE;
  if (!fs::exists(exe)) return {-2, "clothloop not built: " + exe.string()};
  const fs::path log = scratch_dir() / "output.txt";
  std::string command = quoted(exe);
  command.append(" perceive ").append(arguments).append(" > ").append(quoted(log)).append(" 2>&1");
  const int status = std::system(command.c_str());
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

#define RUN_OR_FAIL(run, arguments)                       \
  const CommandRun run = perceive(arguments);                    \
  ASSERT_NE(run.code, -2) << run.output;

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

const fs::path kReal = fs::path(TEST_DATA_DIR) / "real";

TEST(PerceiveCommand, RealKinectImagesGiveJsonAndOverlay) {
  for (const char* name : {"cloD00023.png", "cloD02321.png"}) {
    for (const std::string method : {"clustering", "geometry"}) {
    SCOPED_TRACE(method);
    SCOPED_TRACE(name);
    const fs::path out = scratch_dir() / (std::string(name) + ".json");
    const fs::path overlay = scratch_dir() / (std::string(name) + ".overlay.png");
    fs::remove(out), fs::remove(overlay);
    RUN_OR_FAIL(run, "--depth " + quoted(kReal / name) + " --method " + method + " --out " + quoted(out) +
                         " --overlay " + quoted(overlay));
    ASSERT_EQ(run.code, 0) << run.output;
    const nlohmann::json j = read_json(out);
    EXPECT_EQ(j["method"], method);
    const bool geometry = method == "geometry";
    EXPECT_TRUE(j["table"]["fitted"].get<bool>());
    EXPECT_GT(j["table"]["inlier_pixels"].get<int>(), j["table"]["valid_pixels"].get<int>() / 2);
    EXPECT_GT(j["cloth_area_px"].get<int>(), 20000);
    EXPECT_EQ(j["flatness"]["local"].is_null(), !geometry);  // local wrinkledness is geometry's
    EXPECT_TRUE(j["flatness"]["global"]["normalised"].is_null());
    ASSERT_GE(j["wrinkles"].size(), 1u);
    for (size_t i = 0; i < j["wrinkles"].size(); ++i) {
      EXPECT_EQ(j["wrinkles"][i]["rank"].get<int>(), int(i) + 1);
      EXPECT_EQ(j["wrinkles"][i]["height_mm"].is_null(), !geometry);  // clustering measures no height
      if (i > 0) {
      EXPECT_LE(j["wrinkles"][i]["score"].get<double>(), j["wrinkles"][i - 1]["score"].get<double>());
    }
    }
    const cv::Mat image = cv::imread(overlay.string());
    ASSERT_FALSE(image.empty());
    EXPECT_EQ(image.cols, 640);
    EXPECT_EQ(image.rows, 480);
    }
  }
}

TEST(PerceiveCommand, SimulatedRidgeWithCameraFileAndCalibration) {
  const Camera camera = test::test_camera();
  const auto surface = test::cloth(-0.2, 0.2, -0.2, 0.2, 0.002, test::ridge(0.01, 0.004, 0.0, 0.05, 0.0));
  const fs::path depth = scratch_dir() / "ridge.tiff", camera_file = scratch_dir() / "ridge.yaml";
  const fs::path calibration_file = scratch_dir() / "ridge_calibration.json", out = scratch_dir() / "ridge.json";
  write_depth_image(depth, test::render_depth(camera, surface));
  write_camera_yaml(camera_file, camera);
  Calibration calibration;
  calibration.global = CalibrationRange{0.0, 3.0};
  calibration.coverage = CalibrationRange{1.0, 0.4};
  calibration.flat_area_m2 = 0.16;
  write_calibration(calibration_file, calibration);
  RUN_OR_FAIL(run, "--depth " + quoted(depth) + " --camera " + quoted(camera_file) + " --calibration " +
                       quoted(calibration_file) + " --out " + quoted(out));
  ASSERT_EQ(run.code, 0) << run.output;
  const nlohmann::json j = read_json(out);
  EXPECT_FALSE(j["table"]["fitted"].get<bool>());
  EXPECT_NEAR(j["mm_per_px"].get<double>(), 1000.0 / 525.0, 1e-9);
  ASSERT_EQ(j["wrinkles"].size(), 1u);
  // The ridge runs along world x at y = 0.05 m: image direction (1, 0), row 239.5 − 0.05·525.
  const auto& w = j["wrinkles"][0];
  EXPECT_NEAR(w["centre_px"][1].get<double>(), 239.5 - 0.05 * 525 / (1 - 0.012), 5.0);
  EXPECT_NEAR(std::abs(w["direction_px"][0].get<double>()), 1.0, 0.02);
  EXPECT_NEAR(w["centre_m"][1].get<double>(), 0.05, 0.005);
  EXPECT_NEAR(j["flatness"]["coverage"]["raw"].get<double>(), 1.0, 0.01);
  EXPECT_NEAR(j["flatness"]["coverage"]["normalised"].get<double>(), 100.0, 2.0);
  EXPECT_TRUE(j["flatness"]["global"]["normalised"].is_number());
}

TEST(PerceiveCommand, TheSceneGivesTheTablePoseACameraFileLacks) {
  // A flat 0.3 m cloth on a table tilted by 10° about world x, as `render` would image it: the
  // camera file alone implies an untilted table (half the table counts as cloth); --scene
  // gives the table's pose.
  const double tilt = 10.0 * std::numbers::pi / 180.0;
  const fs::path depth = scratch_dir() / "tilted.tiff", camera_file = scratch_dir() / "tilted.yaml";
  const fs::path scene = scratch_dir() / "tilted_scene.yaml";
  write_depth_image(depth, test::render_depth(test::test_camera(), [=](double x, double y) {
    const bool on_cloth = std::abs(x) <= 0.15 && std::abs(y) <= 0.15 * std::cos(tilt);
    return y * std::tan(tilt) + (on_cloth ? 0.002 / std::cos(tilt) : 0.0);
  }, 0.2));
  write_camera_yaml(camera_file, test::test_camera());
  std::ofstream(scene) << "table: {tilt_deg: 10}\ncloth: {size: [0.3, 0.3]}\n";
  const fs::path untilted = scratch_dir() / "untilted.json", posed = scratch_dir() / "posed.json";
  RUN_OR_FAIL(without, "--depth " + quoted(depth) + " --camera " + quoted(camera_file) + " --flat-area 0.09 --out " +
                           quoted(untilted));
  ASSERT_EQ(without.code, 0) << without.output;
  EXPECT_GT(read_json(untilted)["flatness"]["coverage"]["raw"].get<double>(), 1.5);
  RUN_OR_FAIL(with, "--depth " + quoted(depth) + " --camera " + quoted(camera_file) + " --scene " + quoted(scene) +
                        " --out " + quoted(posed));
  ASSERT_EQ(with.code, 0) << with.output;
  const nlohmann::json j = read_json(posed);
  EXPECT_NEAR(j["flatness"]["coverage"]["raw"].get<double>(), 1.0, 0.03);  // flat area from the scene's cloth
  EXPECT_LT(j["flatness"]["global"]["raw"].get<double>(), 0.05);
  EXPECT_TRUE(j["wrinkles"].empty());
  EXPECT_EQ(j["scene_file"].get<std::string>(), scene.string());
}

// Bad input files, written once.
struct BadFiles {
  fs::path eight_bit, empty, zeros, nan_tiff, camera_missing_fx, small_camera;
  BadFiles() {
    const fs::path dir = scratch_dir();
    eight_bit = dir / "eight_bit.png";
    cv::imwrite(eight_bit.string(), cv::Mat1b(480, 640, uchar(100)));
    empty = dir / "empty.png";
    std::ofstream(empty).close();
    zeros = dir / "zeros.png";
    cv::imwrite(zeros.string(), cv::Mat_<uint16_t>(480, 640, uint16_t(0)));
    nan_tiff = dir / "nan.tiff";
    cv::imwrite(nan_tiff.string(), cv::Mat1f(480, 640, std::numeric_limits<float>::quiet_NaN()));
    camera_missing_fx = dir / "missing_fx.yaml";
    std::ofstream(camera_missing_fx) << "width: 640\nheight: 480\nfy: 525\ncx: 319.5\ncy: 239.5\n"
                                        "pose: [1,0,0,0, 0,-1,0,0, 0,0,-1,1, 0,0,0,1]\n";
    small_camera = dir / "small.yaml";
    Camera small = test::test_camera();
    small.width = 320, small.height = 240;
    write_camera_yaml(small_camera, small);
  }
};

const BadFiles& bad_files() {
  static const BadFiles files;
  return files;
}

std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(BadInput, LibraryThrowsInputErrorNamingTheProblem) {
  const BadFiles& bad = bad_files();
  EXPECT_NE(input_error([&] { read_depth_image(bad.eight_bit); }).find("8-bit"), std::string::npos);
  EXPECT_NE(input_error([&] { read_depth_image(bad.empty); }).find("empty.png"), std::string::npos);
  EXPECT_NE(input_error([&] { read_depth_image(bad.zeros); }).find("no valid reading"), std::string::npos);
  EXPECT_NE(input_error([&] { read_depth_image(bad.nan_tiff); }).find("no valid reading"), std::string::npos);
  EXPECT_NE(input_error([&] { read_camera_yaml(bad.camera_missing_fx); }).find("'fx'"), std::string::npos);
}

TEST(BadInput, PerceiveExitsWithCode2AndAMessage) {
  const BadFiles& bad = bad_files();
  const std::string out = " --out " + quoted(scratch_dir() / "bad.json");
  const std::string real = quoted(kReal / "cloD00023.png");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--depth " + quoted(bad.eight_bit) + out, "8-bit"},
      {"--depth " + quoted(bad.empty) + out, "empty.png"},
      {"--depth " + quoted(bad.zeros) + out, "no valid reading"},
      {"--depth " + quoted(bad.nan_tiff) + out, "no valid reading"},
      {"--depth " + quoted(scratch_dir() / "absent.png") + out, "not found"},
      {"--depth " + real + " --camera " + quoted(bad.camera_missing_fx) + out, "'fx'"},
      {"--depth " + real + " --camera " + quoted(bad.small_camera) + out, "320x240"},
      {"--depth " + real + " --method magic" + out, "magic"},
      {"--depth " + real + " --calibration " + quoted(scratch_dir() / "absent.json") + out, "absent.json"},
  };
  for (const auto& [arguments, message] : cases) {
    RUN_OR_FAIL(run, arguments);
    EXPECT_EQ(run.code, 2) << arguments << "\n" << run.output;
    EXPECT_NE(run.output.find(message), std::string::npos) << arguments << "\n" << run.output;
  }
}

}  // namespace
}  // namespace clothloop
