// Suites of any size and sharded benchmarks: `suite make` is deterministic and resumable, any
// shard split gives the tables of one run, a killed shard resumes, and the Slurm script is what
// the options ask for. Tiny scenes (16 × 16 nodes, 2 iterations) keep each test to seconds.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;
using testing::read_bytes;
using testing::run_clothloop;
using testing::write_text;

const char* kTinyScene =
    "cloth: {resolution: [16, 16], size: [0.3, 0.3]}\nsim: {settle_max_time: 1.0}\nplanner: {max_iterations: 2}\n";

std::string make_suite(const fs::path& dir, const fs::path& out, int configs, const std::string& extra = "",
                       const std::string& drops = "1-2", int calibration_drops = 2) {
  return "suite make --configs " + std::to_string(configs) + " --drops " + drops + " --seed 5 --calibration-drops " +
         std::to_string(calibration_drops) + " --scene " + (dir / "tiny.yaml").string() + " --out " + out.string() +
         " " + extra;
}

const char* kTables[] = {"table1_rni.csv", "table2_stability.csv", "highest_flatness.csv", "statistics.csv",
                         "paired.csv"};

TEST(SuiteMake, IsDeterministicAndResumable) {
  const auto dir = testing::scratch_dir();
  write_text(dir / "tiny.yaml", kTinyScene);
  const auto a = run_clothloop(make_suite(dir, dir / "a", 3, "--jobs 2"));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  // Another process count, and a suite of 2 extended to 3: the same files.
  ASSERT_EQ(run_clothloop(make_suite(dir, dir / "b", 2, "--jobs 1")).exit_code, 0);
  ASSERT_EQ(run_clothloop(make_suite(dir, dir / "b", 3, "--jobs 1")).exit_code, 0);
  for (const char* f : {"exp1.ply", "exp2.ply", "exp3.ply", "manifest.json", "scene.yaml", "scene.calibration.json"})
    EXPECT_EQ(read_bytes(dir / "a" / f), read_bytes(dir / "b" / f)) << f;
  EXPECT_EQ(read_bytes(dir / "a" / "scene.yaml"), kTinyScene);

  // The manifest records each state's drops (within 1-2) and distinct seeds.
  const auto manifest = nlohmann::json::parse(read_bytes(dir / "a" / "manifest.json"));
  ASSERT_EQ(manifest["states"].size(), 3u);
  for (const auto& s : manifest["states"]) EXPECT_TRUE(s["drops"] == 1 || s["drops"] == 2) << s;
  EXPECT_NE(manifest["states"][0]["seed"], manifest["states"][1]["seed"]);

  // Resumed: a lost state is made again, identical; the others are not touched.
  const std::string exp2 = read_bytes(dir / "a" / "exp2.ply");
  fs::remove(dir / "a" / "exp2.ply");
  const auto kept = fs::last_write_time(dir / "a" / "exp1.ply");
  const auto resumed = run_clothloop(make_suite(dir, dir / "a", 3));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("1 to make"), std::string::npos) << resumed.output;
  EXPECT_EQ(read_bytes(dir / "a" / "exp2.ply"), exp2);
  EXPECT_EQ(fs::last_write_time(dir / "a" / "exp1.ply"), kept);

  // Another seed into the same folder is a different suite: refused, naming the field.
  const auto other = run_clothloop("suite make --configs 3 --drops 1-2 --seed 6 --calibration-drops 2 --scene " +
                                   (dir / "tiny.yaml").string() + " --out " + (dir / "a").string());
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("'seed'"), std::string::npos) << other.output;
  const auto backwards = run_clothloop(make_suite(dir, dir / "c", 2, "", "4-2"));
  EXPECT_EQ(backwards.exit_code, 2);
  EXPECT_NE(backwards.output.find("--drops"), std::string::npos) << backwards.output;
}

// Suites whose states all need flattening: with no drawn drops every cloth would start flat
// (100 %); --until-flatness drops each again until the episode's first image reads at most the
// target, and the manifest's reading is the very one the episode starts from.
TEST(SuiteMake, UntilFlatnessDropsEachStateUntilTheEpisodesFirstImageReadsCrumpled) {
  const auto dir = testing::scratch_dir();
  write_text(dir / "tiny.yaml", kTinyScene);
  const double target = 60;
  const auto made = run_clothloop(make_suite(dir, dir / "s", 3, "--until-flatness 60 --max-drops 8", "0", 4));
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const auto manifest = nlohmann::json::parse(read_bytes(dir / "s" / "manifest.json"));
  EXPECT_EQ(manifest["until_flatness"], target);
  EXPECT_EQ(manifest["max_drops"], 8);
  ASSERT_EQ(manifest["states"].size(), 3u);
  int reached = 0;
  for (const auto& s : manifest["states"]) {
    EXPECT_EQ(s["drops"], 0) << s;
    EXPECT_GE(s["drops_made"].get<int>(), 1) << s;
    EXPECT_LE(s["drops_made"].get<int>(), 8) << s;
    const double first = s["first_image_global_flatness"].get<double>();
    EXPECT_EQ(s["reached"].get<bool>(), first <= target) << s;
    // A state that did not reach the target used every drop it was allowed.
    if (s["reached"].get<bool>()) ++reached;
    else EXPECT_EQ(s["drops_made"], 8) << s;
  }
  EXPECT_GE(reached, 2) << manifest.dump(2);

  // The episode's first record reads exactly what the manifest says.
  const auto episode = run_clothloop("--quiet flatten --scene " + (dir / "s" / "scene.yaml").string() + " --state " +
                                     (dir / "s" / "exp1.ply").string() +
                                     " --set planner.max_iterations=0 --out " + (dir / "e").string());
  ASSERT_EQ(episode.exit_code, 0) << episode.output;
  std::istringstream log(read_bytes(dir / "e" / "log.jsonl"));
  std::string first_line;
  std::getline(log, first_line);
  EXPECT_EQ(nlohmann::json::parse(first_line)["flatness"]["global"]["normalised"],
            manifest["states"][0]["first_image_global_flatness"]);

  // The filter is part of the suite: another target into the same folder is refused.
  const auto other = run_clothloop(make_suite(dir, dir / "s", 3, "--until-flatness 50 --max-drops 8", "0", 4));
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("'until_flatness'"), std::string::npos) << other.output;
  const auto unfiltered = run_clothloop(make_suite(dir, dir / "s", 3, "", "0", 4));
  EXPECT_EQ(unfiltered.exit_code, 2) << unfiltered.output;
}

TEST(BenchShards, AnySplitGivesTheTablesOfOneRunAndAKilledShardResumes) {
  const auto dir = testing::scratch_dir();
  write_text(dir / "tiny.yaml", kTinyScene);
  ASSERT_EQ(run_clothloop(make_suite(dir, dir / "suite", 2)).exit_code, 0);
  const std::string bench = "bench --suite " + (dir / "suite").string() + " --methods geometry,corner --jobs 2 ";
  const auto whole = run_clothloop(bench + "--out " + (dir / "whole").string());
  ASSERT_EQ(whole.exit_code, 0) << whole.output;

  for (int n : {2, 3}) {
    const auto out = dir / ("split" + std::to_string(n));
    for (int k = 1; k <= n; ++k) {
      const auto shard = run_clothloop(bench + "--out " + out.string() + " --shard " + std::to_string(k) + "/" +
                                       std::to_string(n));
      ASSERT_EQ(shard.exit_code, 0) << shard.output;
      if (k == 1) {
        EXPECT_FALSE(fs::exists(out / "table1_rni.csv")) << "a shard writes no tables";
      }
      if (k == 1 && n == 2) {
        // Before the other shard (exp1 done by both methods, exp2 by neither): the report has
        // the tables of exp1, names what is missing, and fails.
        const auto partial = run_clothloop("bench --report " + out.string());
        EXPECT_EQ(partial.exit_code, 1) << partial.output;
        EXPECT_NE(read_bytes(out / "report.md").find("have not finished"), std::string::npos);
      }
    }
    const auto report = run_clothloop("bench --report " + out.string());
    ASSERT_EQ(report.exit_code, 0) << report.output;
    for (const char* table : kTables)
      EXPECT_EQ(read_bytes(dir / "whole" / table), read_bytes(out / table)) << n << " shards: " << table;
  }

  // Shard 1/2 killed half-way: one episode has no summary. The rerun does only that one.
  const auto out = dir / "split2";
  const auto lost = out / "episodes" / "geometry" / "exp1";  // position 0: shard 1 of 2
  const auto done = out / "episodes" / "corner" / "exp1";    // position 2: shard 1 of 2
  fs::remove(lost / "summary.json");
  const auto kept = fs::last_write_time(done / "summary.json");
  const auto rerun = run_clothloop(bench + "--out " + out.string() + " --shard 1/2");
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_NE(rerun.output.find("2 episodes, 1 already finished"), std::string::npos) << rerun.output;
  EXPECT_EQ(fs::last_write_time(done / "summary.json"), kept);
  ASSERT_EQ(run_clothloop("bench --report " + out.string()).exit_code, 0);
  for (const char* table : kTables) EXPECT_EQ(read_bytes(dir / "whole" / table), read_bytes(out / table)) << table;

  // One output folder, one run: other methods into it are refused.
  const auto mixed = run_clothloop("bench --suite " + (dir / "suite").string() + " --methods geometry --out " +
                                   out.string() + " --shard 1/2");
  EXPECT_EQ(mixed.exit_code, 2) << mixed.output;
  EXPECT_EQ(run_clothloop(bench + "--out " + out.string() + " --shard 3/2").exit_code, 2);
  // A suite that grew after the run began is another run (shards must agree on the episodes).
  fs::copy_file(dir / "suite" / "exp1.ply", dir / "suite" / "exp9.ply");
  const auto grown = run_clothloop(bench + "--out " + out.string() + " --shard 2/2");
  EXPECT_EQ(grown.exit_code, 2) << grown.output;
  EXPECT_NE(grown.output.find("different bench run"), std::string::npos) << grown.output;
  EXPECT_EQ(run_clothloop(bench + "--out " + out.string() + " --shard 1/").exit_code, 2);
}

TEST(BenchVariants, AVariantRunsItsPlannerSettingsOnTheSameStatesAndIsComparedPaired) {
  const auto dir = testing::scratch_dir();
  write_text(dir / "tiny.yaml", kTinyScene);
  ASSERT_EQ(run_clothloop(make_suite(dir, dir / "suite", 2)).exit_code, 0);
  const std::string variant = "corner:max_iterations=1:pull_max=0.04";
  const auto r = run_clothloop("bench --suite " + (dir / "suite").string() + " --methods corner," + variant +
                               " --jobs 2 --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* x : {"exp1", "exp2"}) {
    const auto base = nlohmann::json::parse(read_bytes(dir / "out" / "episodes" / "corner" / x / "summary.json"));
    const auto changed = nlohmann::json::parse(read_bytes(dir / "out" / "episodes" / variant / x / "summary.json"));
    EXPECT_EQ(base["iterations"], 2) << x;  // the suite scene's max_iterations
    EXPECT_FALSE(base.contains("planner_sets"));
    EXPECT_EQ(changed["iterations"], 1) << x;  // the variant's
    EXPECT_EQ(changed["planner_sets"], nlohmann::json({"planner.max_iterations=1", "planner.pull_max=0.04"}));
    EXPECT_EQ(changed["method"], "corner");
  }
  // The variant is a method of the tables, compared paired against the first.
  const std::string paired = read_bytes(dir / "out" / "paired.csv");
  EXPECT_NE(paired.find(variant), std::string::npos) << paired;

  // Bad variants are refused before any episode runs, naming what is wrong.
  for (const auto& [bad, named] : std::vector<std::pair<std::string, std::string>>{
           {"corner:pull_sizing=sideways", "pull_sizing"},
           {"corner:max_iteration=3", "max_iteration"},
           {"corner:cloth.size=1", "planner key"},
           {"sideways:max_iterations=1", "sideways"},
           {"corner:pull_max=0.1/../x", "METHOD"}}) {
    const auto refused = run_clothloop("bench --suite " + (dir / "suite").string() + " --methods corner," + bad +
                                       " --out " + (dir / ("bad" + std::to_string(bad.size()))).string());
    EXPECT_EQ(refused.exit_code, 2) << bad << "\n" << refused.output;
    EXPECT_NE(refused.output.find(named), std::string::npos) << bad << "\n" << refused.output;
    EXPECT_FALSE(fs::exists(dir / ("bad" + std::to_string(bad.size())) / "episodes")) << bad;
  }
  // flatten's --set changes planner keys only.
  const auto world = run_clothloop("flatten --scene " + (dir / "tiny.yaml").string() + " --set sim.dt=0.001 --out " +
                                   (dir / "flat").string());
  EXPECT_EQ(world.exit_code, 2) << world.output;
  EXPECT_NE(world.output.find("only planner.* keys"), std::string::npos) << world.output;
}

TEST(BenchSlurm, DryRunPrintsTheJobArrayScript) {
  const auto dir = testing::scratch_dir();
  write_text(dir / "tiny.yaml", kTinyScene);
  // Flat states (no drops) and a one-drop calibration: the script needs a suite, not a good one.
  ASSERT_EQ(run_clothloop(make_suite(dir, dir / "suite", 2, "", "0", 1)).exit_code, 0);
  const auto r = run_clothloop("bench --suite " + (dir / "suite").string() + " --methods geometry,corner --out " +
                               (dir / "out").string() +
                               " --slurm --dry-run --shards 3 --cpus-per-task 2 --sbatch-args '--partition=p --account=a'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* line : {"#SBATCH --array=1-3\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --requeue\n",
                           "--shard \"${SLURM_ARRAY_TASK_ID}/3\"", "--jobs \"${SLURM_CPUS_PER_TASK:-2}\"",
                           "'sbatch' '--parsable' '--partition=p' '--account=a'"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  // The estimate: 4 episodes over 3 tasks = 2 per task, one round of 2 cpus, 2 iterations × 5 s
  // each before anything ran: ceil(2 · 10 / 60) + 10 = 11 minutes.
  EXPECT_NE(r.output.find("#SBATCH --time=00:11:00\n"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out" / "slurm" / "bench.sbatch")) << "a dry run writes no script";
}

}  // namespace
}  // namespace clothloop
