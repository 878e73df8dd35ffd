// The typed episode log: records survive log.jsonl unchanged, and a corrupt log read back (by
// bench, compare) is bad input naming the file and the line, exit code 2.
#include "app/episode_log.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "clothloop/core/errors.h"
#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;
using app::EpisodeRecord;

/// Two records as an episode writes them: a drag that settled, then the halt.
std::vector<EpisodeRecord> two_records() {
  EpisodeRecord pulled;
  pulled.iteration = 0;
  pulled.flatness.global = {1.25, 40.5};
  pulled.flatness.local = FlatnessValue{3000.0, std::nullopt};
  pulled.flatness.coverage = {0.8125, 70.0};
  pulled.coverage_mesh = 0.79;
  pulled.state = {16, 18, 2, 0.03125, -0.015625, 0.5, 0.25};
  pulled.wrinkles = 4;
  app::LoggedAction logged;
  logged.action.method = PlannerMethod::clustering;
  logged.action.grasp_px = {100.5, 200};
  logged.action.grasp_xy = {-0.125, 0.0625};
  logged.action.direction = {0.6, -0.8};
  logged.action.force = 1.75;
  logged.action.distance = 0.045;
  logged.action.wrinkle_rank = 2;
  logged.mode = PullMode::drag;
  pulled.action = logged;
  pulled.drag_distance_m = 0.04;
  pulled.settled = true;
  app::PullOutcome outcome;
  outcome.change = Flatness{};
  outcome.change->global = {-0.75, 12.5};
  outcome.change->coverage = {0.0625, std::nullopt};
  outcome.grasp_travel = {0.024, -0.032};
  outcome.grasp_error_m = 0.0;
  pulled.outcome = outcome;
  pulled.sim_time_s = 1.5;
  pulled.wall_s = {0.25, 0.125, 0.0625, 0.5, 1.0};
  EpisodeRecord halted;
  halted.iteration = 1;
  halted.flatness.global = {0.5, std::nullopt};
  halted.error = "the cloth tore";
  halted.sim_time_s = 1.5;
  halted.wall_s = {0.25, 0.125, 0.0625, std::nullopt, std::nullopt};
  return {pulled, halted};
}

TEST(EpisodeLog, RecordsReadBackAsTheyWereWritten) {
  const fs::path path = testing::scratch_dir() / "log.jsonl";
  const auto log = two_records();
  app::write_episode_log(path, log);
  const auto back = app::read_episode_log(path);
  ASSERT_EQ(back.size(), 2u);
  // Written again, the records read back give the very same bytes: no field is lost or changed.
  const fs::path again = path.parent_path() / "again.jsonl";
  app::write_episode_log(again, back);
  EXPECT_EQ(testing::read_bytes(again), testing::read_bytes(path));
  const EpisodeRecord& r = back[0];
  EXPECT_DOUBLE_EQ(*r.flatness.global.normalised, 40.5);
  EXPECT_FALSE(r.flatness.local->normalised);
  ASSERT_TRUE(r.action);
  EXPECT_EQ(r.action->action.method, PlannerMethod::clustering);
  EXPECT_EQ(r.action->action.grasp_xy, Eigen::Vector2d(-0.125, 0.0625));
  EXPECT_EQ(r.action->action.wrinkle_rank, 2);
  EXPECT_DOUBLE_EQ(r.wall_s.total(), 1.9375);
  EXPECT_EQ(r.state.intersecting_triangle_pairs, 2);
  EXPECT_FALSE(back[1].action);
  EXPECT_FALSE(back[1].flatness.local);
  EXPECT_FALSE(back[1].wall_s.execute);
  EXPECT_EQ(*back[1].error, "the cloth tore");
  ASSERT_TRUE(r.outcome && r.outcome->change);
  EXPECT_DOUBLE_EQ(*r.outcome->change->global.normalised, 12.5);
  EXPECT_FALSE(r.outcome->change->local);
  EXPECT_EQ(r.outcome->grasp_travel, Eigen::Vector2d(0.024, -0.032));
  EXPECT_FALSE(back[1].outcome);
}

/// A pull whose normalised global flatness changed by `points`.
app::PullOutcome pull_changing_global_by(std::optional<double> points) {
  app::PullOutcome o;
  o.change = Flatness{};
  o.change->global = {0.0, points};
  return o;
}

// Wasted: |Δ| < 1 point; harmful: Δ < −5 points (issue 15); the bounds belong to the milder class.
TEST(PullEffect, ClassifiedByTheChangeOfNormalisedGlobalFlatness) {
  using app::PullEffect;
  const std::vector<std::pair<std::optional<double>, PullEffect>> cases{
      {0.0, PullEffect::wasted},     {0.99, PullEffect::wasted},    {-0.99, PullEffect::wasted},
      {1.0, PullEffect::improved},   {30.0, PullEffect::improved},  {-1.0, PullEffect::setback},
      {-5.0, PullEffect::setback},   {-5.01, PullEffect::harmful},  {std::nullopt, PullEffect::unknown}};
  for (const auto& [points, effect] : cases)
    EXPECT_EQ(app::pull_effect(pull_changing_global_by(points)), effect) << (points ? *points : -999);
  EXPECT_EQ(app::pull_effect(app::PullOutcome{}), PullEffect::unknown);  // never observed after

  app::PullTally tally;
  for (const auto& [points, effect] : cases) tally.add(pull_changing_global_by(points));
  EXPECT_EQ(tally.pulls(), int(cases.size()));
  EXPECT_EQ(tally.wasted, 3);
  EXPECT_EQ(tally.improved, 2);
  EXPECT_EQ(tally.setback, 2);
  EXPECT_EQ(tally.harmful, 1);
  EXPECT_EQ(tally.unknown, 1);
}

TEST(PullEffect, ChangeIsAfterMinusBeforePerIndex) {
  Flatness before, after;
  before.global = {2.0, 20.0};
  after.global = {1.5, 35.0};
  before.coverage = {0.5, 40.0};
  after.coverage = {0.75, std::nullopt};
  after.local = FlatnessValue{100.0, 80.0};  // no local before: no local change
  const Flatness d = app::flatness_change(before, after);
  EXPECT_DOUBLE_EQ(d.global.raw, -0.5);
  EXPECT_DOUBLE_EQ(*d.global.normalised, 15.0);
  EXPECT_DOUBLE_EQ(d.coverage.raw, 0.25);
  EXPECT_FALSE(d.coverage.normalised);
  EXPECT_FALSE(d.local);
}

/// The message of reading `text` as a log, or "" if it reads.
std::string read_error(const std::string& text) {
  const fs::path path = testing::scratch_dir() / "log.jsonl";
  testing::write_text(path, text);
  try {
    app::read_episode_log(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(EpisodeLog, ACorruptLineIsBadInputNamingFileLineAndField) {
  const fs::path path = testing::scratch_dir() / "log.jsonl";
  app::write_episode_log(path, two_records());
  const std::string good = testing::read_bytes(path);
  const std::string first = good.substr(0, good.find('\n') + 1);
  std::string e = read_error(first + "{\"iteration\": 1, \"flat");  // cut off mid-record
  EXPECT_NE(e.find("log.jsonl:2"), std::string::npos) << e;
  e = read_error(first + "[1, 2]\n");
  EXPECT_NE(e.find("log.jsonl:2"), std::string::npos) << e;
  // A field of the wrong type or a missing one is named.
  std::string wrong = first;
  wrong.replace(wrong.find("\"coverage_mesh\":") + 16, 4, "\"x\"");
  e = read_error(wrong);
  EXPECT_NE(e.find("log.jsonl:1"), std::string::npos) << e;
  EXPECT_NE(e.find("coverage_mesh"), std::string::npos) << e;
  std::string unknown_method = first;
  unknown_method.replace(unknown_method.find("clustering"), 10, "magic");
  e = read_error(unknown_method);
  EXPECT_NE(e.find("log.jsonl:1"), std::string::npos) << e;
  EXPECT_NE(e.find("method"), std::string::npos) << e;
  EXPECT_NE(read_error("{}\n").find("missing field 'iteration'"), std::string::npos);
  EXPECT_EQ(read_error(good), "");
}

TEST(EpisodeLog, BenchReadingACorruptFinishedEpisodeExitsWithTwo) {
  // A finished episode (summary.json and report.md) is not rerun but read back for the tables.
  const fs::path dir = testing::scratch_dir(), suite = dir / "suite", episode = dir / "out/episodes/geometry/exp1";
  fs::create_directories(suite);
  fs::create_directories(episode);
  testing::write_text(suite / "scene.yaml", "cloth: {resolution: [8, 8], size: [0.3, 0.3]}\n");
  testing::write_text(suite / "scene.calibration.json",
                      "{\"global\": {\"min\": 0.0, \"max\": 1.0}, \"local\": null, \"coverage\": null}\n");
  testing::write_text(suite / "exp1.ply", "not read: its episode is finished\n");
  testing::write_text(episode / "summary.json", "{}\n");
  testing::write_text(episode / "report.md", "# episode\n");
  app::write_episode_log(episode / "log.jsonl", two_records());
  testing::write_text(episode / "log.jsonl", testing::read_bytes(episode / "log.jsonl") + "{\"iteration\": 2,\n");
  const auto r = testing::run_clothloop_bounded(
      "bench --methods geometry --suite " + suite.string() + " --out " + (dir / "out").string(), 30);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("log.jsonl:3"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace clothloop
