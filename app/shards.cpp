#include "app/shards.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <nlohmann/json.hpp>

#include "app/bench_statistics.h"
#include "app/benchmark_tables.h"
#include "app/common_options.h"
#include "app/method_variants.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"

namespace clothloop::app {
namespace {

namespace fs = std::filesystem;

nlohmann::json run_json(const BenchRun& run) {
  return {{"suite", run.suite.string()},
          {"calibration", run.calibration.string()},
          {"methods", run.methods},
          {"backend", run.backend},
          {"record", run.record},
          {"experiments", run.experiments}};
}

}  // namespace

BenchmarkEpisode load_finished_episode(const BenchEpisode& e) {
  return read_benchmark_episode(e.method, e.experiment, e.out);
}

Shard parse_shard(const std::string& text, const std::string& option) {
  Shard s;
  const auto slash = text.find('/');
  auto whole = [](std::string_view part, int& value) {
    const auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), value);
    return error == std::errc() && end == part.data() + part.size();
  };
  if (slash == std::string::npos || !whole(std::string_view(text).substr(0, slash), s.index) ||
      !whole(std::string_view(text).substr(slash + 1), s.count) || s.count < 1 || s.count > 100000 || s.index < 1 ||
      s.index > s.count)
    throw InputError(option + ": expected K/N with 1 ≤ K ≤ N ≤ 100000, not '" + text + "'");
  return s;
}

void record_bench_run(const fs::path& out_dir, const BenchRun& run) {
  const fs::path path = out_dir / "bench.json";
  const nlohmann::json wanted = run_json(run);
  if (fs::exists(path)) {
    if (read_bench_run(out_dir).suite.empty() || run_json(read_bench_run(out_dir)) != wanted)
      throw InputError(path.string() + ": this output folder holds a different bench run (suite, its states, "
                       "calibration, methods, backend or --record differ); use another --out");
    return;
  }
  // Shards starting together all write the same bytes: the last rename wins, harmlessly.
  write_file_atomically(path, wanted.dump(2) + "\n");
}

BenchRun read_bench_run(const fs::path& out_dir) {
  const fs::path path = out_dir / "bench.json";
  if (!fs::exists(path)) throw InputError(path.string() + ": not found (not a bench output folder?)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string() + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw InputError(path.string() + ": not a JSON object");
  // Each field read on its own, so an error names it.
  auto field = [&](const char* name, auto& value) {
    if (!j.contains(name)) throw InputError(path.string() + ": missing field '" + name + "'");
    try {
      j[name].get_to(value);
    } catch (const nlohmann::json::exception&) {
      throw InputError(path.string() + ": field '" + name + "' has the wrong type");
    }
  };
  BenchRun run;
  std::string suite, calibration;
  field("suite", suite);
  field("calibration", calibration);
  field("methods", run.methods);
  field("backend", run.backend);
  if (j.contains("record")) field("record", run.record);  // absent in runs made before --record
  field("experiments", run.experiments);
  run.suite = suite, run.calibration = calibration;
  if (run.methods.empty()) throw InputError(path.string() + ": field 'methods' is empty");
  if (run.experiments.empty()) throw InputError(path.string() + ": field 'experiments' is empty");
  // Names become paths: only the shapes this program writes (no "..", no slashes).
  for (const auto& m : run.methods) parse_method_variant(m, path.string() + ": field 'methods'");
  if (!run.backend.empty() && !choice_named<SimBackend>(run.backend))
    throw InputError(path.string() + ": field 'backend': unknown backend '" + run.backend + "'");
  for (const auto& x : run.experiments)
    if (x.size() < 4 || x.rfind("exp", 0) != 0 || x.find_first_not_of("0123456789", 3) != std::string::npos)
      throw InputError(path.string() + ": field 'experiments': '" + x + "' is not exp<N>");
  return run;
}

BenchRun describe_bench_run(const fs::path& suite, const fs::path& calibration, const std::vector<std::string>& methods,
                            const std::string& backend) {
  BenchRun run{fs::weakly_canonical(fs::absolute(suite)), fs::weakly_canonical(fs::absolute(calibration)), methods,
               backend, false, {}};
  for (const auto& s : suite_states(suite)) run.experiments.push_back(s.stem().string());
  return run;
}

std::vector<BenchEpisode> bench_episodes(const BenchRun& run, const fs::path& out_dir) {
  std::vector<BenchEpisode> all;
  for (const auto& m : run.methods)
    for (const auto& x : run.experiments) all.push_back({m, x, run.suite / (x + ".ply"), out_dir / "episodes" / m / x});
  return all;
}

bool in_shard(std::size_t position, const Shard& shard) {
  return position % std::size_t(shard.count) == std::size_t(shard.index - 1);
}

// `flatten` writes summary.json and then report.md, each atomically, after everything else: an
// episode killed between the two is not finished.
bool finished(const BenchEpisode& episode) {
  return fs::exists(episode.out / "summary.json") && fs::exists(episode.out / "report.md");
}

std::size_t write_bench_report(const fs::path& out_dir, std::optional<double> wall_s) {
  const BenchRun run = read_bench_run(out_dir);
  const auto all = bench_episodes(run, out_dir);
  // An experiment enters the tables once every method has finished it (the comparison is paired).
  std::vector<std::string> missing, incomplete;
  for (const auto& e : all)
    if (!finished(e)) {
      missing.push_back(e.method + "/" + e.experiment);
      if (std::find(incomplete.begin(), incomplete.end(), e.experiment) == incomplete.end())
        incomplete.push_back(e.experiment);
    }
  std::vector<BenchmarkEpisode> results;
  double episode_seconds = 0;
  for (const auto& e : all)
    if (std::find(incomplete.begin(), incomplete.end(), e.experiment) == incomplete.end()) {
      results.push_back(load_finished_episode(e));
      for (double s : results.back().wall_per_iteration_s) episode_seconds += s;
    }
  std::string note;
  if (results.empty()) {
    spdlog::warn("bench report: no experiment is finished by every method yet ({} episodes missing)", missing.size());
    write_file_atomically(out_dir / "report.md", "# Benchmark\n\nNo experiment is finished by every method yet.\n");
  } else {
    write_benchmark_outputs(out_dir, results, run.methods, wall_s ? *wall_s : episode_seconds);
    write_benchmark_statistics(out_dir, benchmark_statistics(results, run.methods));
    if (!wall_s) note += "\nWall time above: the sum of the episodes' own times (the run was sharded).\n";
  }
  if (!missing.empty()) {
    note += fmt::format("\n## Missing\n\n{} of {} episodes have not finished; experiments {} are left out of every "
                       "table: {}\n",
                       missing.size(), all.size(), fmt::join(incomplete, ", "), fmt::join(missing, ", "));
    spdlog::warn("bench report: {} of {} episodes missing ({}); tables over the {} complete experiments",
                 missing.size(), all.size(), fmt::join(missing, ", "), results.size() / run.methods.size());
  }
  write_file_atomically(out_dir / "report.md", read_file(out_dir / "report.md") + note);
  return missing.size();
}

}  // namespace clothloop::app
