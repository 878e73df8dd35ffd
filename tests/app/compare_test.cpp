// `clothloop compare`: both backends through the physical checks and the benchmark on a small
// suite, side by side; a rerun resumes instead of recomputing.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

using testing::read_bytes;
using testing::run_clothloop;
using testing::write_text;

TEST(CompareCommand, ChecksAndBenchmarksBothBackendsSideBySide) {
  const auto dir = testing::scratch_dir();
  const auto suite = dir / "suite";
  std::filesystem::create_directories(suite);
  write_text(suite / "scene.yaml", "cloth: {resolution: [12, 12], size: [0.3, 0.3]}\nsim: {settle_max_time: 0.5}\n"
                                   "planner: {max_iterations: 1}\n");
  ASSERT_EQ(run_clothloop("crumple --scene " + (suite / "scene.yaml").string() + " --drops 1 --seed 4 --out " +
                          (suite / "exp1.ply").string()).exit_code, 0);
  const std::string compare = "compare --suite " + suite.string() + " --jobs 2 --out " + (dir / "cmp").string();
  // A stored calibration, so neither backend spends time calibrating.
  write_text(suite / "scene.calibration.json",
             R"({"global": {"min": 0.0, "max": 3.0}, "local": {"min": 0.0, "max": 20000.0},)"
             R"( "coverage": {"min": 1.0, "max": 0.3}, "flat_area_m2": 0.09})");
  const auto result = run_clothloop(compare);
  ASSERT_EQ(result.exit_code, 0) << result.output;

  for (const char* backend : {"bullet", "massspring"}) {
    const auto checks = nlohmann::json::parse(read_bytes(dir / "cmp" / ("checks_" + std::string(backend) + ".json")));
    EXPECT_EQ(checks["backend"], backend);
    // Both are real simulations of the same cloth: it rests on the table and does not
    // pass through itself when folded; friction lands near Coulomb's law.
    EXPECT_TRUE(checks["rest"]["settled"].get<bool>()) << backend;
    EXPECT_GE(checks["rest"]["lowest_mm"].get<double>(), 0.0) << backend;
    EXPECT_EQ(checks["fold"]["intersecting_triangle_pairs"].get<int>(), 0) << backend;
    EXPECT_LT(checks["friction"]["relative_error"].get<double>(), 0.2) << backend;
    EXPECT_GT(checks["ms_per_step"].get<double>(), 0.0) << backend;
    EXPECT_TRUE(std::filesystem::exists(dir / "cmp" / backend / "episodes" / "geometry" / "exp1" / "summary.json"));
  }
  const std::string table = read_bytes(dir / "cmp" / "benchmark_comparison.md");
  EXPECT_NE(table.find("| bullet | geometry |"), std::string::npos) << table;
  EXPECT_NE(table.find("| massspring | geometry |"), std::string::npos) << table;
  // The validity columns are the worst simulated state each backend's episodes saw, as the
  // episode logs record it (clothloop inspect).
  for (const std::string backend : {"bullet", "massspring"}) {
    int most = 0;
    std::istringstream log(read_bytes(dir / "cmp" / backend / "episodes" / "geometry" / "exp1" / "log.jsonl"));
    for (std::string line; std::getline(log, line);)
      most = std::max(most, nlohmann::json::parse(line)["state"]["intersecting_triangle_pairs"].get<int>());
    const auto at = table.find("| " + backend + " | geometry |");
    ASSERT_NE(at, std::string::npos);
    std::vector<std::string> cells;
    std::istringstream row(table.substr(at, table.find('\n', at) - at));
    for (std::string cell; std::getline(row, cell, '|');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 10u) << table;
    EXPECT_EQ(std::stoi(cells[8]), most) << table;  // intersecting triangle pairs (most)
  }
  EXPECT_NE(read_bytes(dir / "cmp" / "report.md").find("Physical checks"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "cmp" / "plots" / "geometry_exp1.png"));

  // A rerun finds everything done.
  const auto checks_time = std::filesystem::last_write_time(dir / "cmp" / "checks_massspring.json");
  const auto rerun = run_clothloop(compare);
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_EQ(std::filesystem::last_write_time(dir / "cmp" / "checks_massspring.json"), checks_time);
  EXPECT_NE(rerun.output.find("1 already finished"), std::string::npos) << rerun.output;
}

TEST(CompareCommand, BadInputExitsWithCodeTwo) {
  const auto dir = testing::scratch_dir();
  EXPECT_EQ(run_clothloop("compare --suite " + (dir / "nowhere").string() + " --out " + (dir / "o").string()).exit_code, 2);
  std::filesystem::create_directories(dir / "suite");
  write_text(dir / "suite" / "scene.yaml", "cloth: {resolution: [8, 8]}\n");
  const auto bad = run_clothloop("compare --suite " + (dir / "suite").string() + " --backends bullet,physx --out " +
                                 (dir / "o").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("physx"), std::string::npos) << bad.output;

  // A finished check read back with a field of the wrong type (or a file that is not JSON):
  // bad input naming the file and the field, not an internal error.
  const auto out = dir / "o";
  std::filesystem::create_directories(out);
  write_text(out / "checks_bullet.json", R"({"backend": "bullet", "rest": {"settled": "yes"}})");
  const std::string checks_only = "compare --suite " + (dir / "suite").string() + " --backends bullet --checks-only --out " +
                                  out.string();
  const auto mistyped = run_clothloop(checks_only);
  EXPECT_EQ(mistyped.exit_code, 2) << mistyped.output;
  EXPECT_NE(mistyped.output.find("checks_bullet.json"), std::string::npos) << mistyped.output;
  EXPECT_NE(mistyped.output.find("settled"), std::string::npos) << mistyped.output;
  write_text(out / "checks_bullet.json", "{\"backend\": ");
  const auto truncated = run_clothloop(checks_only);
  EXPECT_EQ(truncated.exit_code, 2) << truncated.output;
  EXPECT_NE(truncated.output.find("checks_bullet.json"), std::string::npos) << truncated.output;
}

}  // namespace
}  // namespace clothloop
