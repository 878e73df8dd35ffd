// Sharded benchmarks (docs/benchmark.md "Sharding and Slurm"): a bench run is described once in
// its output folder (bench.json), any number of processes on any number of machines run
// deterministic shares of its episodes into that folder, and the report is made from whatever
// has finished. A finished episode is one with summary.json and report.md (written last, atomically), so a
// killed or requeued shard resumes where it stopped.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/benchmark_tables.h"

namespace clothloop::app {

/// Shard `index` of `count` (1 ≤ index ≤ count): the episodes whose position in the run's
/// episode list is index − 1 modulo count.
struct Shard {
  int index = 1, count = 1;
};

/// Parses "K/N"; InputError naming `option` for anything else.
Shard parse_shard(const std::string& text, const std::string& option = "--shard");

/// What a bench run is: written to <out>/bench.json by its first process, read by the others
/// and by `bench --report`. Paths are absolute, so tasks on other nodes find them.
struct BenchRun {
  std::filesystem::path suite;        ///< the suite folder (scene.yaml, exp<N>.ply)
  std::filesystem::path calibration;  ///< the calibration every episode normalises with
  std::vector<std::string> methods;
  std::string backend;                ///< empty: the scene's
  bool record = false;                ///< every episode writes episode.h5 (`--record`)
  /// The suite's states (file stems, suite order) when the run was first described: shards
  /// started while a suite is still growing still agree on the episode list.
  std::vector<std::string> experiments;
};

/// One episode of a run: a method on one initial state, written to `out`.
struct BenchEpisode {
  std::string method, experiment;  ///< experiment = state file stem (exp1 …)
  std::filesystem::path state, out;
};

/// The run of `suite` with its current states (InputError for a suite without states).
BenchRun describe_bench_run(const std::filesystem::path& suite, const std::filesystem::path& calibration,
                            const std::vector<std::string>& methods, const std::string& backend);
/// Writes <out>/bench.json, or checks that the one there describes the same run (InputError
/// otherwise: one output folder holds one run).
void record_bench_run(const std::filesystem::path& out_dir, const BenchRun& run);
/// Reads <out>/bench.json (InputError naming the file and field when missing or malformed).
BenchRun read_bench_run(const std::filesystem::path& out_dir);

/// Every episode of the run, method-major, experiments in suite order (the shard order).
std::vector<BenchEpisode> bench_episodes(const BenchRun& run, const std::filesystem::path& out_dir);
bool in_shard(std::size_t position, const Shard& shard);
bool finished(const BenchEpisode& episode);
/// A finished episode's results: the one place sharded reports and Slurm estimates read an
/// episode's log, so a change of the episode record touches only this function.
BenchmarkEpisode load_finished_episode(const BenchEpisode& episode);

/// Writes the tables, plots, statistics and report.md of the experiments every method has
/// finished, into `out_dir`; names what is missing (also in report.md). Returns the number of
/// unfinished episodes. `wall_s` is the run's wall time when known (else the sum of the
/// episodes' own times is reported).
std::size_t write_bench_report(const std::filesystem::path& out_dir, std::optional<double> wall_s = std::nullopt);

}  // namespace clothloop::app
