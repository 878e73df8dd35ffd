// Calibration of the flatness indexes: normalisation and JSON I/O.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "clothloop/core/errors.h"
#include "clothloop/perception/calibration.h"

namespace clothloop {
namespace {

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("clothloop_perception_tests_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

void write_text(const std::filesystem::path& path, const std::string& text) { std::ofstream(path) << text; }

std::string error_of(const std::filesystem::path& path) {
  try {
    read_calibration(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Normalise, MapsTheRangeTo100To0AndClamps) {
  EXPECT_DOUBLE_EQ(normalise(0.373, 0.373, 3.0127), 100.0);  // the paper's flat cloth
  EXPECT_DOUBLE_EQ(normalise(3.0127, 0.373, 3.0127), 0.0);
  EXPECT_NEAR(normalise(1.0, 0.0, 4.0), 75.0, 1e-12);
  EXPECT_DOUBLE_EQ(normalise(-1.0, 0.0, 4.0), 100.0);
  EXPECT_DOUBLE_EQ(normalise(9.0, 0.0, 4.0), 0.0);
  // Coverage: the flat value is the larger one.
  EXPECT_NEAR(normalise(0.8, 1.0, 0.6), 50.0, 1e-12);
  EXPECT_DOUBLE_EQ(normalise(1.2, 1.0, 0.6), 100.0);
  EXPECT_DOUBLE_EQ(normalise(2.0, 2.0, 2.0), 100.0);
  EXPECT_DOUBLE_EQ(normalise(2.5, 2.0, 2.0), 0.0);
}

TEST(CalibrationFile, RoundTrips) {
  Calibration calibration;
  calibration.global = CalibrationRange{0.373, 3.0127};
  calibration.coverage = CalibrationRange{1.0, 0.45};
  calibration.flat_area_m2 = 0.25;
  const auto path = scratch("calibration.json");
  write_calibration(path, calibration);
  const Calibration read = read_calibration(path);
  ASSERT_TRUE(read.global);
  EXPECT_EQ(read.global->min, 0.373);
  EXPECT_EQ(read.global->max, 3.0127);
  EXPECT_FALSE(read.local);
  ASSERT_TRUE(read.coverage);
  EXPECT_EQ(read.coverage->max, 0.45);
  EXPECT_EQ(read.flat_area_m2, 0.25);
}

TEST(CalibrationFile, BadFilesNameTheProblem) {
  const auto path = scratch("bad_calibration.json");
  write_text(path, "{\"global\": {\"min\": 0.3}}");
  EXPECT_NE(error_of(path).find("global.max"), std::string::npos) << error_of(path);
  write_text(path, "{\"global\": {\"min\": 0.3, \"max\": \"high\"}}");
  EXPECT_NE(error_of(path).find("global.max"), std::string::npos) << error_of(path);
  write_text(path, "{\"global\": {\"min\": 1, \"max\": 1}}");
  EXPECT_NE(error_of(path).find("equal"), std::string::npos) << error_of(path);
  write_text(path, "{\"globle\": null}");
  EXPECT_NE(error_of(path).find("globle"), std::string::npos) << error_of(path);
  write_text(path, "{\"global\": ");
  EXPECT_NE(error_of(path).find("malformed"), std::string::npos) << error_of(path);
  write_text(path, "{\"flat_area_m2\": -1}");
  EXPECT_NE(error_of(path).find("flat_area_m2"), std::string::npos) << error_of(path);
  EXPECT_NE(error_of(scratch("missing.json")).find("missing.json"), std::string::npos);
  // Every message names the file.
  write_text(path, "[1, 2]");
  EXPECT_NE(error_of(path).find(path.string()), std::string::npos) << error_of(path);
}

}  // namespace
}  // namespace clothloop
