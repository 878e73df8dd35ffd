// Calibration measures what the episodes it normalises measure (paper §4.2): calibrating a
// scene and then perceiving its flat, settled cloth in an episode reads ~100 % flat, whatever
// the sensor noise or table pose.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>
#include <nlohmann/json.hpp>

#include "app/calibration_io.h"
#include "clothloop/core/errors.h"
#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

using testing::run_clothloop;
using testing::scratch_dir;
using testing::write_text;

/// A small cloth that halts after its first observation (no planning): the first record is all
/// we read. The seed's crumple must stay crumpled: with seed 3 the 3-drop crumple on the tilted
/// table lay flat again after the contact change of session contact8 (coverage 0.985, against
/// 0.587 before; crumples are chaotic, seeds 1, 4, 5, 6 went 0.66 → 0.81, 0.47 → 0.43,
/// 0.64 → 0.52, 0.81 → 0.69), and calibrate rightly refused the empty range.
constexpr const char* kSmallCloth =
    "cloth: {resolution: [16, 16], size: [0.3, 0.3]}\n"
    "sim: {settle_max_time: 1.5, seed: 5}\n"
    "crumple: {lift_height: [0.3, 0.4]}\n"
    "planner: {max_iterations: 0}\n";

struct Reading {
  nlohmann::json calibration, first_record;
};

/// calibrate, settle the flat cloth (dropped from 5 cm), and the first episode record of it.
Reading calibrate_then_observe_flat(const std::filesystem::path& dir, const std::string& extra_scene_keys) {
  const auto scene = (dir / "scene.yaml").string();
  write_text(scene, std::string(kSmallCloth) + extra_scene_keys);
  const auto calibrated = run_clothloop("calibrate --scene " + scene + " --drops 3");
  EXPECT_EQ(calibrated.exit_code, 0) << calibrated.output;
  const auto flat = (dir / "flat.ply").string();
  const auto settled = run_clothloop("simulate --scene " + scene + " --time 1.0 --out " + flat);
  EXPECT_EQ(settled.exit_code, 0) << settled.output;
  const auto episode = run_clothloop("flatten --scene " + scene + " --state " + flat + " --out " + (dir / "ep").string());
  EXPECT_EQ(episode.exit_code, 0) << episode.output;
  Reading r;
  r.calibration = nlohmann::json::parse(testing::read_bytes(dir / "scene.calibration.json"));
  std::ifstream log(dir / "ep" / "log.jsonl");
  std::string line;
  std::getline(log, line);
  r.first_record = nlohmann::json::parse(line);
  return r;
}

void expect_consistent(const Reading& r) {
  const auto& flatness = r.first_record["flatness"];
  EXPECT_GE(flatness["global"]["normalised"].get<double>(), 95.0) << flatness << "\n" << r.calibration;
  EXPECT_GE(flatness["coverage"]["normalised"].get<double>(), 95.0) << flatness << "\n" << r.calibration;
  // Coverage is projected cloth area / flat area: the table never counts as cloth.
  EXPECT_LE(r.calibration["coverage"]["min"].get<double>(), 1.05) << r.calibration;
  EXPECT_LE(r.calibration["coverage"]["max"].get<double>(), 1.05) << r.calibration;
  EXPECT_LE(flatness["coverage"]["raw"].get<double>(), 1.05) << flatness;
  // The crumpled cloth is clearly less flat than the flat one (a range, not noise).
  EXPECT_GT(r.calibration["global"]["max"].get<double>(), r.calibration["global"]["min"].get<double>() + 0.5)
      << r.calibration;
}

TEST(CalibrationConsistency, AFlatClothReadsFlatUnderKinectNoise) {
  expect_consistent(calibrate_then_observe_flat(scratch_dir(), "camera: {noise: kinect}\n"));
}

TEST(CalibrationConsistency, AFlatClothReadsFlatOnATiltedTable) {
  expect_consistent(calibrate_then_observe_flat(scratch_dir(), "table: {tilt_deg: 10}\n"));
}

// The crumpled end of each range is the most crumpled reading over the states after every drop,
// not the last state's: one drop can land the cloth nearly flat again (with seed 4 the small
// cloth's third drop does, and reads as flat as the flat cloth; its fourth reads 0.88 against
// the first drop's 1.62, at dt 1/480).
TEST(CalibrationRanges, TheCrumpledEndIsTheMostCrumpledReadingOverAllDrops) {
  const auto dir = scratch_dir();
  const auto scene = (dir / "scene.yaml").string();
  std::string keys = kSmallCloth;
  keys.replace(keys.find("seed: 5"), 7, "seed: 4");
  write_text(scene, keys);
  const auto calibrated = run_clothloop("calibrate --scene " + scene + " --drops 4 --out " + (dir / "c.json").string());
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.output;
  // The readings after each drop, from the log lines "after grasp-and-drop K: global G, ...".
  std::vector<double> global, coverage;
  std::istringstream lines(calibrated.output);
  for (std::string line; std::getline(lines, line);) {
    const size_t at = line.find("after grasp-and-drop ");
    if (at == std::string::npos) continue;
    int drop = 0;
    double g = 0, l = 0, c = 0;
    ASSERT_EQ(std::sscanf(line.c_str() + at, "after grasp-and-drop %d: global %lf, local %lf, coverage %lf", &drop, &g,
                          &l, &c), 4) << line;
    global.push_back(g), coverage.push_back(c);
  }
  ASSERT_EQ(global.size(), 4u) << calibrated.output;
  const double most_global = *std::max_element(global.begin(), global.end());
  const double least_coverage = *std::min_element(coverage.begin(), coverage.end());
  ASSERT_LT(global.back(), most_global) << "this seed's last drop is its most crumpled: pick one where it is not";
  const auto c = nlohmann::json::parse(testing::read_bytes(dir / "c.json"));
  EXPECT_NEAR(c["global"]["max"].get<double>(), most_global, 5e-5) << c;  // the log prints 4 decimals
  EXPECT_NEAR(c["coverage"]["max"].get<double>(), least_coverage, 5e-5) << c;
}

TEST(CalibrationRanges, AnIndexThatReadsTheSameFlatAndCrumpledIsRefusedByName) {
  // A crumple the camera cannot tell from the flat cloth would give a zero-width range, which
  // every later read of the file refuses: calibrate refuses it first, naming the index.
  Flatness flat, crumpled;
  flat.global.raw = 0.8, crumpled.global.raw = 2.4;
  flat.local = FlatnessValue{10.0, {}}, crumpled.local = FlatnessValue{900.0, {}};
  flat.coverage.raw = 1.0, crumpled.coverage.raw = 0.5;
  const Calibration c = app::calibration_from(flat, crumpled, 0.25);
  EXPECT_EQ(c.global->min, 0.8);
  EXPECT_EQ(c.global->max, 2.4);
  EXPECT_EQ(c.local->max, 900.0);
  EXPECT_EQ(c.coverage->max, 0.5);
  EXPECT_EQ(c.flat_area_m2, 0.25);
  for (const std::string index : {"global flatness", "local flatness", "coverage"}) {
    Flatness same = crumpled;
    if (index == "global flatness") same.global.raw = flat.global.raw;
    if (index == "local flatness") same.local->raw = flat.local->raw;
    if (index == "coverage") same.coverage.raw = flat.coverage.raw;
    try {
      app::calibration_from(flat, same, 0.25);
      ADD_FAILURE() << index << ": expected an InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("same " + index), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace clothloop
