// The benchmark: its measures on series with known answers, and resuming an interrupted run.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/benchmark_tables.h"
#include "support/episode_logs.h"
#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

using testing::read_bytes;
using testing::run_clothloop;
using testing::without_wall_times;
using testing::write_text;

TEST(BenchmarkMeasures, RniIsTheFirstIterationAtFiftyPercent) {
  EXPECT_EQ(app::rni({10, 30, 49.9, 50, 70}), 3);
  EXPECT_EQ(app::rni({60}), 0);
  EXPECT_FALSE(app::rni({10, 20, NAN, 40}).has_value());  // censored
}

TEST(BenchmarkTables, CsvCellsWithCommasOrQuotesAreQuoted) {
  const auto dir = testing::scratch_dir();
  app::write_table(dir / "t", {"method", "RNI (mean ± SD, reached)"}, {{"geometry", "say \"9\""}});
  EXPECT_EQ(read_bytes(dir / "t.csv"), "method,\"RNI (mean ± SD, reached)\"\ngeometry,\"say \"\"9\"\"\"\n");
  EXPECT_NE(read_bytes(dir / "t.md").find("| RNI (mean ± SD, reached) |"), std::string::npos);
}

TEST(BenchmarkMeasures, StabilityIsTheSdOfIterationDifferences) {
  // Differences 10, 10, 10: perfectly steady progress has stability 0.
  EXPECT_NEAR(app::stability({0, 10, 20, 30}), 0.0, 1e-12);
  // Differences +20, −20: SD (n − 1) of {20, −20} = 28.28…
  EXPECT_NEAR(app::stability({50, 70, 50}), std::sqrt(800.0), 1e-9);
  EXPECT_DOUBLE_EQ(app::highest({3, NAN, 9, 4}), 9);
}

TEST(BenchCommand, AnInterruptedRunResumesWithoutRedoingFinishedEpisodes) {
  const auto dir = testing::scratch_dir();
  const auto suite = dir / "suite";
  std::filesystem::create_directories(suite);
  write_text(suite / "scene.yaml", "cloth: {resolution: [16, 16], size: [0.3, 0.3]}\nsim: {settle_max_time: 1.0}\n"
                                   "planner: {max_iterations: 2}\n");
  for (int k = 1; k <= 2; ++k)
    ASSERT_EQ(run_clothloop("crumple --scene " + (suite / "scene.yaml").string() + " --drops 1 --seed " +
                            std::to_string(k) + " --out " + (suite / ("exp" + std::to_string(k) + ".ply")).string()).exit_code, 0);
  const std::string bench = "bench --suite " + suite.string() + " --methods geometry,corner --jobs 2 --calibration-drops 3 --out ";
  const auto whole = run_clothloop(bench + (dir / "whole").string());
  ASSERT_EQ(whole.exit_code, 0) << whole.output;

  // An interrupted run: one episode finished, one killed half-way (log but no summary), two
  // never started.
  const auto resumed = dir / "resumed";
  ASSERT_EQ(run_clothloop(bench + resumed.string()).exit_code, 0);
  const auto finished = resumed / "episodes" / "geometry" / "exp1";
  const auto killed = resumed / "episodes" / "corner" / "exp2";
  std::filesystem::remove(killed / "summary.json");
  std::filesystem::remove_all(resumed / "episodes" / "geometry" / "exp2");
  std::filesystem::remove_all(resumed / "episodes" / "corner" / "exp1");
  const auto finished_time = std::filesystem::last_write_time(finished / "summary.json");

  const auto rerun = run_clothloop(bench + resumed.string());
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_NE(rerun.output.find("1 already finished"), std::string::npos) << rerun.output;
  EXPECT_EQ(std::filesystem::last_write_time(finished / "summary.json"), finished_time) << "was recomputed";
  for (const char* table : {"table1_rni.csv", "table2_stability.csv", "highest_flatness.csv"})
    EXPECT_EQ(read_bytes(dir / "whole" / table), read_bytes(resumed / table)) << table;
  // Recomputed episodes equal the uninterrupted ones in everything but their wall times.
  for (const char* episode : {"geometry/exp2", "corner/exp1", "corner/exp2"})
    EXPECT_EQ(without_wall_times(dir / "whole" / "episodes" / episode / "log.jsonl"),
              without_wall_times(resumed / "episodes" / episode / "log.jsonl")) << episode;
  EXPECT_TRUE(std::filesystem::exists(resumed / "exp1.png"));
  EXPECT_TRUE(std::filesystem::exists(resumed / "report.md"));
}

}  // namespace
}  // namespace clothloop
