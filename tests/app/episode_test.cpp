// The closed loop as users run it: flattening episodes, the main job's files, bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

using testing::run_clothloop;
using testing::scratch_dir;
using testing::write_text;

constexpr const char* kSmallScene =
    "cloth: {resolution: [16, 16], size: [0.3, 0.3]}\n"
    "sim: {settle_max_time: 1.5, seed: 3}\n"
    "crumple: {lift_height: [0.3, 0.4]}\n"
    "planner: {max_iterations: 8}\n";

std::vector<nlohmann::json> read_log(const std::filesystem::path& path) {
  std::vector<nlohmann::json> log;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) log.push_back(nlohmann::json::parse(line));
  return log;
}

double normalised_global(const nlohmann::json& record) {
  return record["flatness"]["global"]["normalised"].get<double>();
}

/// A crumpled 16 × 16 cloth and a calibration of its scene, shared by the episode tests.
class SmallClothEpisode : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(std::filesystem::temp_directory_path() / "clothloop_tests" /
                                     ("small_episode_" + std::to_string(::getpid())));
    std::filesystem::remove_all(*dir_);
    std::filesystem::create_directories(*dir_);
    write_text(*dir_ / "small.yaml", kSmallScene);
    // Seed 10: a crumple the geometry planner needs 4 pulls for (seed 9, one pull since the
    // table's friction stopped pinning squeezed links in session 19; seed 6 until the step became
    // 1/480 s, seed 5 until the crossing guard changed the drops; the tests need several pulls).
    // No ASSERT here: see SetUp.
    setup_failure_ = new std::string;
    const auto crumpled = run_clothloop("crumple --scene " + scene() + " --drops 2 --seed 10 --out " + state());
    if (crumpled.exit_code != 0) *setup_failure_ = "crumple failed:\n" + crumpled.output;
    const auto calibrated = run_clothloop("calibrate --scene " + scene() + " --drops 4");
    if (setup_failure_->empty() && calibrated.exit_code != 0) *setup_failure_ = "calibrate failed:\n" + calibrated.output;
  }
  // A failed set-up fails every test of the fixture. An ASSERT in SetUpTestSuite would not: gtest
  // then reports the tests as "[  SKIPPED ]", which ctest counts as skipped (tests/CMakeLists.txt).
  void SetUp() override { ASSERT_TRUE(setup_failure_->empty()) << *setup_failure_; }
  static std::string scene() { return (*dir_ / "small.yaml").string(); }
  static std::string state() { return (*dir_ / "crumpled.ply").string(); }
  static std::filesystem::path* dir_;
  static std::string* setup_failure_;
};
std::filesystem::path* SmallClothEpisode::dir_ = nullptr;
std::string* SmallClothEpisode::setup_failure_ = nullptr;

TEST_F(SmallClothEpisode, EightGeometryIterationsFlattenTheClothAndBeatDoingNothing) {
  const auto out = *dir_ / "geometry";
  const auto result = run_clothloop("flatten --scene " + scene() + " --state " + state() + " --method geometry --out " +
                                    out.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const auto log = read_log(out / "log.jsonl");
  ASSERT_GE(log.size(), 2u);
  const auto& start = log.front();
  const auto& end = log.back();
  EXPECT_GT(end["flatness"]["coverage"]["raw"].get<double>(), start["flatness"]["coverage"]["raw"].get<double>());
  EXPECT_GT(end["coverage_mesh"].get<double>(), start["coverage_mesh"].get<double>());
  EXPECT_GT(normalised_global(end), normalised_global(start));

  // Doing nothing for the same simulated time leaves the settled cloth as it was.
  const double sim_time = end["sim_time_s"].get<double>();
  const auto idle_state = (*dir_ / "idle.ply").string();
  ASSERT_EQ(run_clothloop("simulate --scene " + scene() + " --state " + state() + " --time " +
                          std::to_string(sim_time) + " --out " + idle_state).exit_code, 0);
  const auto idle_out = *dir_ / "idle";
  ASSERT_EQ(run_clothloop("flatten --scene " + scene() + " --state " + idle_state + " --out " + idle_out.string() +
                          " --method geometry").exit_code, 0);
  const auto idle = read_log(idle_out / "log.jsonl").front();
  EXPECT_GT(normalised_global(end), normalised_global(idle));
  EXPECT_GT(end["coverage_mesh"].get<double>(), idle["coverage_mesh"].get<double>());
}

// Each pull's record says what it did (issue 15): the next record's flatness minus its own,
// where the gripped cloth went (a drag holds it kinematically, so exactly as commanded), and
// the summary counts the pulls by that change.
TEST_F(SmallClothEpisode, EachPullLogsWhatItDid) {
  const auto out = *dir_ / "outcomes";
  ASSERT_EQ(run_clothloop("flatten --scene " + scene() + " --state " + state() + " --method geometry --out " +
                          out.string()).exit_code, 0);
  const auto log = read_log(out / "log.jsonl");
  ASSERT_GE(log.size(), 3u);
  int wasted = 0, harmful = 0, pulls = 0;
  for (size_t i = 0; i + 1 < log.size(); ++i) {
    const auto& outcome = log[i]["outcome"];
    ASSERT_TRUE(outcome.is_object()) << i;
    ++pulls;
    const double change = normalised_global(log[i + 1]) - normalised_global(log[i]);
    EXPECT_DOUBLE_EQ(outcome["change"]["global"]["normalised"].get<double>(), change) << i;
    EXPECT_DOUBLE_EQ(outcome["change"]["coverage"]["raw"].get<double>(),
                     log[i + 1]["flatness"]["coverage"]["raw"].get<double>() -
                         log[i]["flatness"]["coverage"]["raw"].get<double>()) << i;
    wasted += std::abs(change) < 1.0;
    harmful += change < -5.0;
    const double commanded = log[i]["drag_distance_m"].get<double>();
    const double travelled = std::hypot(outcome["grasp_travel_m"][0].get<double>(),
                                        outcome["grasp_travel_m"][1].get<double>());
    EXPECT_NEAR(travelled, commanded, 1e-3) << i;
    EXPECT_LT(outcome["grasp_error_m"].get<double>(), 1e-3) << i;
  }
  EXPECT_FALSE(log.back().contains("outcome"));
  const auto summary = nlohmann::json::parse(testing::read_bytes(out / "summary.json"));
  const auto& counted = summary["pulls"];
  EXPECT_EQ(counted["wasted"].get<int>(), wasted);
  EXPECT_EQ(counted["harmful"].get<int>(), harmful);
  EXPECT_EQ(counted["improved"].get<int>() + counted["wasted"].get<int>() + counted["setback"].get<int>() +
                counted["harmful"].get<int>(), pulls);
  EXPECT_EQ(counted["unknown"].get<int>(), 0);  // the scene is calibrated
}

TEST_F(SmallClothEpisode, EveryIterationIsLoggedWithTheSchemaOfDesign) {
  const auto out = *dir_ / "clustering";
  ASSERT_EQ(run_clothloop("flatten --scene " + scene() + " --state " + state() + " --method clustering --out " +
                          out.string()).exit_code, 0);
  const auto log = read_log(out / "log.jsonl");
  ASSERT_FALSE(log.empty());
  for (size_t i = 0; i < log.size(); ++i) {
    const auto& r = log[i];
    EXPECT_EQ(r["iteration"].get<int>(), int(i));
    for (const char* index : {"global", "local", "coverage"}) {
      EXPECT_TRUE(r["flatness"][index]["raw"].is_number()) << index;
      EXPECT_TRUE(r["flatness"][index]["normalised"].is_number()) << index;  // the scene is calibrated
    }
    EXPECT_TRUE(r["wrinkles"].is_number());
    EXPECT_TRUE(r["sim_time_s"].is_number());
    for (const char* phase : {"render", "perceive", "plan"}) EXPECT_TRUE(r["wall_s"][phase].is_number()) << phase;
    if (i + 1 < log.size()) {  // every iteration but the last acted
      ASSERT_TRUE(r["action"].is_object());
      EXPECT_EQ(r["action"]["method"], "clustering");
      EXPECT_TRUE(r["wall_s"]["execute"].is_number());
    }
  }
  const auto summary = nlohmann::json::parse(testing::read_bytes(out / "summary.json"));
  EXPECT_EQ(summary["iterations"].get<int>(), int(log.size()) - 1);
}

TEST(RunCommand, WritesEveryPromisedFileAndADecodableVideo) {
  const auto dir = scratch_dir();
  // Seed 2 crumples this cloth into wrinkles that take more than one pull (a crumple can land
  // flat or nearly: seed 1 did until the table's friction stopped pinning squeezed links in
  // session 19; since then seeds 1, 4, 5 and 6 leave at most one pull's work), so the run acts
  // twice and its video holds more than the first frames.
  write_text(dir / "small.yaml", "cloth: {resolution: [16, 16], size: [0.3, 0.3]}\nsim: {settle_max_time: 1.0, seed: 2}\n"
                                 "crumple: {drops: 2, lift_height: [0.3, 0.4]}\nplanner: {max_iterations: 2}\n");
  const auto result = run_clothloop("run --scene " + (dir / "small.yaml").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* file : {"crumpled.ply", "final.ply", "log.jsonl", "summary.json", "flatness.png", "report.md",
                           "video.mp4"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / file)) << file;
  ASSERT_NE(result.output.find("flattened in 2 actions"), std::string::npos) << result.output;
  cv::VideoCapture video((dir / "out" / "video.mp4").string());
  ASSERT_TRUE(video.isOpened());
  EXPECT_GT(video.get(cv::CAP_PROP_FRAME_COUNT), 10);
  cv::Mat frame;
  EXPECT_TRUE(video.read(frame));
  EXPECT_EQ(frame.cols, 3 * 320);
  EXPECT_NE(result.output.find("flattened in"), std::string::npos) << result.output;
}

TEST(FlattenCommand, BadInputExitsWithCodeTwo) {
  const auto dir = scratch_dir();
  auto expect_two = [](const testing::CommandResult& r, const std::string& mention) {
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(mention), std::string::npos) << r.output;
  };
  const std::string out = " --out " + (dir / "o").string();
  expect_two(run_clothloop("flatten --state " + (dir / "missing.ply").string() + out), "missing.ply");
  write_text(dir / "bad_planner.yaml", "planner:\n  force_min: 2\n  force_max: 1\n");
  expect_two(run_clothloop("flatten --scene " + (dir / "bad_planner.yaml").string() + out), "bad_planner.yaml:3");
  write_text(dir / "bad_method.yaml", "planner: {method: magic}\n");
  expect_two(run_clothloop("flatten --scene " + (dir / "bad_method.yaml").string() + out), "method");
  expect_two(run_clothloop("flatten --method magic" + out), "magic");
  write_text(dir / "bad.calibration.json", "{\"global\": {\"min\": \"low\"}}");
  expect_two(run_clothloop("flatten --calibration " + (dir / "bad.calibration.json").string() + out),
             "bad.calibration.json");
}

}  // namespace
}  // namespace clothloop
