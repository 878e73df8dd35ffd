// `bench --slurm` for real: a private single-node Slurm cluster (scripts/local_slurm.sh, started
// and stopped here) runs a tiny suite (2 configurations, 2 methods) as a 2-task job array; the merged report equals a
// one-process run, and a cancelled array submitted again redoes no finished episode. Skipped,
// saying why, where Slurm or munge is not installed or the test is not root.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <thread>

#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;
using testing::read_bytes;
using testing::run_clothloop;
using testing::run_command;
using testing::write_text;

/// The local cluster of one test: started in `dir`, stopped when the test ends.
class LocalSlurm {
 public:
  explicit LocalSlurm(const fs::path& dir) : dir_(dir) {
    const auto r = run_command("bash " SOURCE_DIR "/scripts/local_slurm.sh start " + dir.string() + " 2");
    started_ = r.exit_code == 0;
    output_ = r.output;
    if (started_) setenv("SLURM_CONF", (dir / "slurm.conf").c_str(), 1);
  }
  ~LocalSlurm() {
    run_command("bash " SOURCE_DIR "/scripts/local_slurm.sh stop " + dir_.string());
    unsetenv("SLURM_CONF");
    fs::remove_all(dir_);
  }
  bool started() const { return started_; }
  const std::string& output() const { return output_; }

 private:
  fs::path dir_;
  bool started_ = false;
  std::string output_;
};

std::string missing_slurm() {
  for (const char* tool : {"sbatch", "squeue", "scancel", "slurmctld", "slurmd", "munged"})
    if (run_command(std::string("command -v ") + tool).exit_code != 0)
      return std::string(tool) + " not installed (apt-get install slurm-wlm munge; docs/benchmark.md)";
  if (::geteuid() != 0) return "the local Slurm cluster needs root (slurmd)";
  return "";
}

std::map<fs::path, fs::file_time_type> summaries(const fs::path& out) {
  std::map<fs::path, fs::file_time_type> found;
  if (!fs::exists(out / "episodes")) return found;
  for (const auto& entry : fs::recursive_directory_iterator(out / "episodes"))
    if (entry.path().filename() == "summary.json") found[entry.path()] = fs::last_write_time(entry.path());
  return found;
}

TEST(BenchSlurm, AJobArrayGivesTheTablesOfOneRunAndResubmittingRedoesNothingFinished) {
  const std::string why = missing_slurm();
  if (!why.empty()) GTEST_SKIP() << "CLOTHLOOP_TEST_SKIPPED: Slurm test skipped: " << why;
  const auto dir = testing::scratch_dir();
  // The cluster's folder is short: it holds unix sockets (at most 108 bytes of path).
  const fs::path cluster_dir = "/tmp/clothloop-slurm." + std::to_string(::getpid());
  LocalSlurm cluster(cluster_dir);
  ASSERT_TRUE(cluster.started()) << cluster.output();

  write_text(dir / "tiny.yaml", "cloth: {resolution: [16, 16], size: [0.3, 0.3]}\nsim: {settle_max_time: 1.0}\n"
                                "planner: {max_iterations: 2}\n");
  ASSERT_EQ(run_clothloop("suite make --configs 2 --drops 1-2 --seed 5 --calibration-drops 2 --scene " +
                          (dir / "tiny.yaml").string() + " --out " + (dir / "suite").string()).exit_code, 0);
  const std::string bench = "bench --suite " + (dir / "suite").string() + " --methods geometry,corner ";
  ASSERT_EQ(run_clothloop(bench + "--jobs 2 --out " + (dir / "whole").string()).exit_code, 0);

  const auto out = dir / "slurm";
  const std::string slurm = bench + "--out " + out.string() + " --slurm --shards 2 --cpus-per-task 1 --poll-seconds 1";
  // First submission, cancelled as soon as one episode has finished: tasks die mid-episode.
  const auto submitted = run_clothloop(slurm + " --no-wait");
  ASSERT_EQ(submitted.exit_code, 0) << submitted.output;
  const std::string job = read_bytes(out / "slurm" / "job_id");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (summaries(out).empty() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  run_command("scancel " + job);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const auto before = summaries(out);
  ASSERT_FALSE(before.empty()) << "no episode finished within 2 minutes";
  ASSERT_LT(before.size(), 4u) << "the array ended before it was cancelled";

  // Submitted again (as a requeued task would run): only the unfinished episodes run.
  const auto rerun = run_clothloop(slurm);
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output << read_bytes(out / "slurm" / "shard-1.log");
  for (const auto& [path, time] : before) EXPECT_EQ(fs::last_write_time(path), time) << path << " was redone";
  EXPECT_EQ(summaries(out).size(), 4u);
  for (const char* table : {"table1_rni.csv", "table2_stability.csv", "highest_flatness.csv", "statistics.csv",
                            "paired.csv"})
    EXPECT_EQ(read_bytes(dir / "whole" / table), read_bytes(out / table)) << table;
  const std::string script = read_bytes(out / "slurm" / "bench.sbatch");
  EXPECT_NE(script.find("#SBATCH --array=1-2"), std::string::npos) << script;
}

}  // namespace
}  // namespace clothloop
