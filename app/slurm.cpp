#include "app/slurm.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <thread>

#include "app/common_options.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"

namespace clothloop::app {
namespace {

namespace fs = std::filesystem;

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::vector<std::string> words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

/// Runs a command (words quoted for the shell); its exit code and standard output.
std::pair<int, std::string> capture(const std::vector<std::string>& command) {
  std::string line;
  for (const auto& w : command) line += (line.empty() ? "" : " ") + quoted(w);
  FILE* pipe = popen((line + " 2>&1").c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run " + command.front());
  std::string output;
  std::array<char, 4096> buffer;
  for (size_t n; (n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

std::vector<std::string> sbatch_command(const SlurmOptions& options, const fs::path& script) {
  std::vector<std::string> command{"sbatch", "--parsable"};
  for (const auto& w : words(options.sbatch_args)) command.push_back(w);
  command.push_back(script.string());
  return command;
}

/// Finished episodes of the run, and all of them.
std::pair<std::size_t, std::size_t> progress(const fs::path& out_dir, const BenchRun& run) {
  const auto all = bench_episodes(run, out_dir);
  return {std::size_t(std::count_if(all.begin(), all.end(), finished)), all.size()};
}

/// True while the job (any task of the array) is pending or running.
bool queued(const std::string& job) {
  const auto [code, output] = capture({"squeue", "-h", "-j", job, "-o", "%i"});
  // A job that has left the controller's memory is an "Invalid job id": it is over.
  return code == 0 && output.find_first_not_of(" \n") != std::string::npos;
}

}  // namespace

void add_slurm_options(CLI::App* cmd, SlurmOptions& o) {
  cmd->add_flag("--slurm", o.use, "Submit the run as a Slurm job array (one task per shard) and merge the report");
  cmd->add_option("--shards", o.shards, "--slurm: number of array tasks")->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--cpus-per-task", o.cpus_per_task, "--slurm: episodes in parallel per task")
      ->capture_default_str()->check(CLI::Range(1, 64));
  cmd->add_option("--time-limit", o.time_minutes, "--slurm: minutes per task (default: estimated from the suite)")
      ->check(CLI::Range(1, 525600));
  cmd->add_option("--sbatch-args", o.sbatch_args, "--slurm: extra sbatch options, e.g. \"--partition=p --account=a\"");
  cmd->add_flag("--dry-run", o.dry_run, "--slurm: print the job script and the sbatch command; submit nothing");
  cmd->add_flag("!--no-wait", o.wait, "--slurm: return after submitting (then: bench --report OUT)");
  cmd->add_option("--poll-seconds", o.poll_seconds, "--slurm: progress check interval while waiting")
      ->capture_default_str()->check(CLI::Range(1, 3600));
}

int slurm_time_minutes(const fs::path& out_dir, const BenchRun& run, const SlurmOptions& o) {
  const auto all = bench_episodes(run, out_dir);
  std::vector<double> seconds;
  for (const auto& e : all)
    if (finished(e)) {
      double s = 0;
      for (double t : load_finished_episode(e).wall_per_iteration_s) s += t;
      seconds.push_back(s);
    }
  double per_episode = 5.0 * load_scene_option((run.suite / "scene.yaml").string(), run.backend).planner.max_iterations;
  if (!seconds.empty()) {
    std::sort(seconds.begin(), seconds.end());
    per_episode = seconds[seconds.size() / 2];
  }
  const std::size_t per_shard = (all.size() + std::size_t(o.shards) - 1) / std::size_t(o.shards);
  const std::size_t rounds = (per_shard + std::size_t(o.cpus_per_task) - 1) / std::size_t(o.cpus_per_task);
  return int(std::ceil(2.0 * double(rounds) * per_episode / 60.0)) + 10;
}

std::string slurm_script(const fs::path& out_dir, const BenchRun& run, const SlurmOptions& o, int minutes,
                         const std::string& executable) {
  const fs::path out = fs::absolute(out_dir);
  std::string s = "#!/bin/bash\n";
  s += "# clothloop bench on Slurm: array task K runs shard K of the episodes into the shared output folder\n";
  s += "# (docs/benchmark.md \"Sharding and Slurm\"). Requeue-safe: a rerun task skips its finished episodes.\n";
  s += "#SBATCH --job-name=clothloop-bench\n";
  s += fmt::format("#SBATCH --array=1-{}\n", o.shards);
  s += fmt::format("#SBATCH --cpus-per-task={}\n", o.cpus_per_task);
  s += fmt::format("#SBATCH --time={:02d}:{:02d}:00\n", minutes / 60, minutes % 60);
  s += "#SBATCH --requeue\n#SBATCH --open-mode=append\n";
  s += fmt::format("#SBATCH --output={}/slurm/shard-%a.log\n", out.string());
  s += "set -euo pipefail\n";
  std::string command = quoted(executable) + " bench --suite " + quoted(run.suite.string()) + " --methods " +
                        quoted(fmt::format("{}", fmt::join(run.methods, ","))) + " --out " + quoted(out.string());
  if (!run.backend.empty()) command += " --backend " + quoted(run.backend);
  if (run.record) command += " --record";
  command += fmt::format(" --shard \"${{SLURM_ARRAY_TASK_ID}}/{}\" --jobs \"${{SLURM_CPUS_PER_TASK:-{}}}\"", o.shards,
                         o.cpus_per_task);
  return s + "exec " + command + "\n";
}

void submit_slurm(const fs::path& out_dir, const BenchRun& run, const SlurmOptions& o, bool quiet) {
  const int minutes = o.time_minutes > 0 ? o.time_minutes : slurm_time_minutes(out_dir, run, o);
  const std::string executable = fs::read_symlink("/proc/self/exe").string();
  const fs::path script = out_dir / "slurm" / "bench.sbatch";
  const std::string text = slurm_script(out_dir, run, o, minutes, executable);
  const auto command = sbatch_command(o, script);
  if (o.dry_run) {
    std::cout << text << "\n# submit with:";
    for (const auto& w : command) std::cout << " " << quoted(w);
    std::cout << "\n";
    return;
  }
  write_file_atomically(script, text);
  const auto [code, output] = capture(command);
  if (code != 0) throw std::runtime_error("sbatch failed (exit " + std::to_string(code) + "): " + output);
  const std::string job = output.substr(0, output.find_first_of(";\n"));
  write_file_atomically(out_dir / "slurm" / "job_id", job + "\n");
  spdlog::info("bench: submitted Slurm job {} ({} tasks, {} cpus each, time limit {} min)", job, o.shards,
               o.cpus_per_task, minutes);
  if (!o.wait) {
    spdlog::info("bench: when it ends: clothloop bench --report {}", out_dir.string());
    return;
  }
  std::size_t shown = std::size_t(-1);
  for (;;) {
    const bool running = queued(job);
    const auto [done, total] = progress(out_dir, run);
    if (done != shown && !quiet) spdlog::info("bench: {}/{} episodes finished", done, total), shown = done;
    if (!running) break;
    std::this_thread::sleep_for(std::chrono::seconds(o.poll_seconds));
  }
  const std::size_t missing = write_bench_report(out_dir);
  if (missing > 0)
    throw std::runtime_error(fmt::format("Slurm job {} ended with {} episodes unfinished (see {}/slurm/shard-*.log); "
                                         "submit again to run only those",
                                         job, missing, out_dir.string()));
  spdlog::info("bench: Slurm job {} finished; tables and plots in {}", job, out_dir.string());
}

}  // namespace clothloop::app
