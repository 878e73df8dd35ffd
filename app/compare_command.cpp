// `clothloop compare`: the Bullet backend against the paper-style mass-spring backend (issue
// #7) — the reference physical checks, and the benchmark from the same stored states on
// each, side by side in report.md, comparison tables and per-experiment plots.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <nlohmann/json.hpp>

#include "app/benchmark_tables.h"
#include "app/commands.h"
#include "app/common_options.h"
#include "app/plots.h"
#include "app/physical_checks_json.h"
#include "app/process_pool.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "clothloop/sim/physical_checks.h"

namespace clothloop::app {
namespace {

namespace fs = std::filesystem;

struct CompareOptions {
  std::string suite = "scenes/benchmark", methods = "geometry", backends = "bullet,massspring", out;
  int jobs = 0;  // 0: one per core
  bool checks_only = false;
};

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, ',');)
    if (!part.empty()) parts.push_back(part);
  return parts;
}

/// The physical checks of `backend`, run now or read back from an earlier (finished) run; a
/// corrupt earlier file is bad input naming it.
PhysicalChecks backend_checks(const fs::path& scene, SimBackend backend, const fs::path& out_dir) {
  const std::string name(name_of(backend));
  const fs::path path = out_dir / ("checks_" + name + ".json");
  if (fs::exists(path)) {
    nlohmann::json json;
    try {
      json = nlohmann::json::parse(read_file(path));
    } catch (const nlohmann::json::parse_error& e) {
      throw InputError(path.string() + ": not JSON (" + e.what() + "); delete it to rerun the checks");
    }
    return checks_from_json(json, path.string());
  }
  spdlog::info("compare: physical checks on {}", name);
  const PhysicalChecks checks = run_physical_checks(load_scene_option(scene.string(), name));
  write_file_atomically(path, checks_json(checks).dump(2) + "\n");
  return checks;
}

/// Runs `clothloop bench` for one backend in a child process (it resumes on its own).
void run_bench(const CompareOptions& o, const std::string& backend, const fs::path& bench_dir, bool quiet) {
  std::vector<std::string> args;
  if (quiet) args.push_back("--quiet");
  args.insert(args.end(), {"bench", "--suite", o.suite, "--methods", o.methods, "--backend", backend, "--out",
                           bench_dir.string()});
  if (o.jobs > 0) args.insert(args.end(), {"--jobs", std::to_string(o.jobs)});
  if (run_process_pool({{args, "the benchmark on " + backend}}, 1) > 0)
    throw std::runtime_error("the benchmark on " + backend + " failed; rerun compare to resume it");
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

double last_finite(const std::vector<double>& v) {
  for (auto it = v.rbegin(); it != v.rend(); ++it)
    if (std::isfinite(*it)) return *it;
  return NAN;
}

/// The benchmark episodes of one backend, by method then experiment (sorted by name).
std::map<std::string, std::vector<BenchmarkEpisode>> read_episodes(const fs::path& bench_dir,
                                                                   const std::vector<std::string>& methods) {
  std::map<std::string, std::vector<BenchmarkEpisode>> episodes;
  for (const auto& m : methods) {
    const fs::path dir = bench_dir / "episodes" / m;
    if (!fs::exists(dir)) continue;
    std::vector<fs::path> experiments;
    for (const auto& entry : fs::directory_iterator(dir)) experiments.push_back(entry.path());
    std::sort(experiments.begin(), experiments.end());
    for (const auto& e : experiments) episodes[m].push_back(read_benchmark_episode(m, e.filename().string(), e));
  }
  return episodes;
}

std::vector<std::string> check_rows(const PhysicalChecks& c) {
  return {c.rest.settled ? "settled in " + number(c.rest.settle_time_s) + " s" : "not settled",
          number(c.rest.lowest_mm) + " – " + number(c.rest.highest_mm),
          number(100 * c.rest.strain, 1),
          number(c.friction.measured_acceleration, 3) + " (" + number(100 * c.friction.relative_error, 1) + " %)",
          number(c.friction.stick_travel_mm),
          std::to_string(c.fold.intersecting_triangle_pairs),
          c.fold.compared_nodes > 0 ? number(100 * c.fold.upper_layer_above, 1) : "–",
          number(c.drag.target_error_mm, 1),
          number(100 * c.drag.peak_strain, 1) + " / " + number(100 * c.drag.final_strain, 1),
          number(c.ms_per_step) + " (" + number(1000 / c.ms_per_step, 0) + ")"};
}

void write_checks_table(const fs::path& out_dir, const std::vector<PhysicalChecks>& checks) {
  const std::vector<std::string> names{"rest: settling (5 cm drop)", "rest: node heights (mm)",
                                       "rest: largest strain (%)",
                                       "20° slope, μ 0.2: acceleration m/s² (error)",
                                       "20° slope, μ 0.5: travel in 2 s (mm)", "fold: intersecting triangle pairs",
                                       "fold: upper layer above (%)", "drag 10 cm: corner error (mm)",
                                       "drag: peak / final strain (%)", "ms per step (steps/s)"};
  std::vector<std::string> header{"check"};
  std::vector<std::vector<std::string>> columns;
  for (const auto& c : checks) {
    header.push_back(std::string(name_of(c.backend)));
    columns.push_back(check_rows(c));
  }
  std::vector<std::vector<std::string>> rows;
  for (size_t r = 0; r < names.size(); ++r) {
    rows.push_back({names[r]});
    for (const auto& column : columns) rows.back().push_back(column[r]);
  }
  if (!checks.empty()) {
    rows.push_back({"20° slope, μ 0.2: analytic acceleration m/s²"});
    for (size_t b = 0; b < checks.size(); ++b)
      rows.back().push_back(number(checks.front().friction.expected_acceleration, 3));
  }
  write_table(out_dir / "physical_checks", header, rows);
}

/// RNI to 50 % global flatness, highest global flatness, final coverage and wall time per
/// iteration of each backend and method.
void write_benchmark_comparison(const fs::path& out_dir, const std::vector<std::string>& backends,
                                const std::vector<std::map<std::string, std::vector<BenchmarkEpisode>>>& results) {
  std::vector<std::vector<std::string>> rows;
  for (size_t b = 0; b < backends.size(); ++b)
    for (const auto& [method, episodes] : results[b]) {
      std::vector<double> rnis, highs, coverages, walls;
      int reached = 0, most_intersecting = 0;
      double largest_strain = 0;
      for (const auto& e : episodes) {
        const auto r = rni(e.global);
        if (r) ++reached, rnis.push_back(*r);
        highs.push_back(highest(e.global));
        coverages.push_back(last_finite(e.coverage));
        walls.insert(walls.end(), e.wall_per_iteration_s.begin(), e.wall_per_iteration_s.end());
        most_intersecting = std::max(most_intersecting, e.most_intersecting_pairs);
        largest_strain = std::max(largest_strain, e.largest_strain);
      }
      rows.push_back({backends[b], method, std::to_string(reached) + " / " + std::to_string(episodes.size()),
                      number(mean(rnis)) + " ± " + number(sample_sd(rnis)), number(mean(highs), 1),
                      number(mean(coverages), 1), number(median(walls), 2), std::to_string(most_intersecting),
                      number(100 * largest_strain, 1)});
    }
  // The last two columns: the states the solver produced (clothloop inspect), worst over the
  // episodes, so a comparison of flattening also shows which backend kept the cloth valid.
  write_table(out_dir / "benchmark_comparison",
              {"backend", "method", "reached 50 % global", "RNI (mean ± SD, reached)", "highest global (%)",
               "final coverage (%)", "median wall s / iteration", "intersecting triangle pairs (most)",
               "link strain (largest, %)"},
              rows);
}

void write_comparison_plots(const fs::path& out_dir, const std::vector<std::string>& backends,
                            const std::vector<std::map<std::string, std::vector<BenchmarkEpisode>>>& results) {
  std::map<std::string, std::vector<PlotSeries>> by_plot;  // "<method>_<experiment>" -> series
  for (size_t b = 0; b < backends.size(); ++b)
    for (const auto& [method, episodes] : results[b])
      for (const auto& e : episodes) {
        by_plot[method + "_" + e.experiment].push_back({backends[b] + " global", e.global, false});
        by_plot[method + "_" + e.experiment].push_back({backends[b] + " local", e.local, true});
      }
  fs::create_directories(out_dir / "plots");
  for (const auto& [name, series] : by_plot)
    write_line_plot(out_dir / "plots" / (name + ".png"), name + ": bullet against mass-spring",
                    "normalised flatness (%)", series);
}

void write_report(const fs::path& out_dir, const CompareOptions& o, bool with_benchmark) {
  std::string md = "# Bullet against the paper-style mass-spring simulator\n\n";
  md += "Suite `" + o.suite + "`, backends " + o.backends + (with_benchmark ? ", methods " + o.methods : "") +
        ".\n\n## Physical checks\n\nThe reference experiments of docs/simulation.md on each backend "
        "(the same scene, cloth and solver settings).\n\n" +
        read_file(out_dir / "physical_checks.md");
  if (with_benchmark) {
    md += "\n## Benchmark\n\nThe same stored initial states flattened on each backend; flatness is normalised "
          "with the suite's calibration for both, so the numbers compare. RNI: iterations to reach 50 % "
          "normalised global flatness (episodes that never did are left out and counted beside it).\n\n" +
          read_file(out_dir / "benchmark_comparison.md") +
          "\nPer-experiment curves: `plots/`. Each backend's own tables: `<backend>/report.md`.\n";
  }
  write_file_atomically(out_dir / "report.md", md);
}

void run_compare(const CompareOptions& o, bool quiet) {
  const fs::path suite_dir = o.suite, out_dir = o.out;
  const fs::path scene = suite_dir / "scene.yaml";
  if (!fs::exists(scene)) throw InputError(scene.string() + ": benchmark scene not found");
  refuse_overwriting_inputs(suite_inputs(suite_dir), {}, {out_dir});
  const auto backends = split_list(o.backends), methods = split_list(o.methods);
  if (backends.empty()) throw InputError("--backends: no backend given");
  for (const auto& b : backends) parse_choice<SimBackend>(b, "--backends");
  fs::create_directories(out_dir);

  std::vector<PhysicalChecks> checks;
  for (const auto& b : backends) checks.push_back(backend_checks(scene, parse_choice<SimBackend>(b, "--backends"), out_dir));
  write_checks_table(out_dir, checks);
  if (!o.checks_only) {
    std::vector<std::map<std::string, std::vector<BenchmarkEpisode>>> results;
    for (const auto& b : backends) {
      run_bench(o, b, out_dir / b, quiet);
      results.push_back(read_episodes(out_dir / b, methods));
    }
    write_benchmark_comparison(out_dir, backends, results);
    write_comparison_plots(out_dir, backends, results);
  }
  write_report(out_dir, o, !o.checks_only);
  spdlog::info("compare: wrote {}", (out_dir / "report.md").string());
}

}  // namespace

void add_compare_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("compare", "Compare the Bullet and the mass-spring backend: physical checks and the "
                                            "benchmark on both, side by side (resumable)");
  auto o = std::make_shared<CompareOptions>();
  cmd->add_option("--suite", o->suite, "Benchmark suite folder (scene.yaml, calibration, exp*.ply)")->capture_default_str();
  cmd->add_option("--methods", o->methods, "Comma-separated planner methods for the benchmark")->capture_default_str();
  cmd->add_option("--backends", o->backends, "Comma-separated backends")->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "Episodes in parallel (default: one per core)")->check(CLI::Range(1, 64));
  cmd->add_flag("--checks-only", o->checks_only, "Only the physical checks, no benchmark");
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->callback([o, &global] {
    configure_logging(global);
    run_compare(*o, global.quiet);
  });
}

}  // namespace clothloop::app
