// `clothloop bench --slurm`: the shards of a bench run as one Slurm job array (docs/benchmark.md
// "Sharding and Slurm"). Slurm schedules; this program only writes the script, calls sbatch,
// watches finished episodes and merges the report. The output folder (and the suite and this
// program's path) must be the same on every node: a shared file system.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

#include "app/shards.h"

namespace clothloop::app {

struct SlurmOptions {
  bool use = false;          ///< --slurm
  int shards = 10;           ///< array tasks (one shard each)
  int cpus_per_task = 4;     ///< episodes in parallel within a task
  int time_minutes = 0;      ///< per task; 0 = estimated from the suite (slurm_time_minutes)
  std::string sbatch_args;   ///< extra sbatch options, split at white space, passed through
  bool dry_run = false;      ///< print the script and the sbatch command; submit nothing
  bool wait = true;          ///< wait for the array, showing progress, then write the report
  int poll_seconds = 15;     ///< how often progress is checked while waiting
};

void add_slurm_options(CLI::App* cmd, SlurmOptions& options);

/// Per-task time limit (minutes): the episodes of the largest shard, `cpus_per_task` at a time,
/// each costing the median wall time of the run's finished episodes (or, before any has
/// finished, planner.max_iterations × 5 s, about twice the measured cost per iteration of
/// docs/benchmark.md), doubled for safety plus 10 minutes of start-up.
int slurm_time_minutes(const std::filesystem::path& out_dir, const BenchRun& run, const SlurmOptions& options);

/// The job-array script: task K runs `bench --shard K/N` into `out_dir`, requeue-safe.
std::string slurm_script(const std::filesystem::path& out_dir, const BenchRun& run, const SlurmOptions& options,
                         int time_minutes, const std::string& executable);

/// Writes <out>/slurm/bench.sbatch and submits it (or prints it with --dry-run); with `wait`,
/// shows progress until the array has left the queue and writes the report. Throws
/// std::runtime_error when sbatch fails or episodes are still missing at the end.
void submit_slurm(const std::filesystem::path& out_dir, const BenchRun& run, const SlurmOptions& options, bool quiet);

}  // namespace clothloop::app
