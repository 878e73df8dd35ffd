// `clothloop bench`: every method from the same stored initial states (paper §4), episodes in
// parallel processes, resumable, then the paper's tables and Figure-6-style plots.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <numeric>

#include "app/benchmark_tables.h"
#include "app/calibration_io.h"
#include "app/commands.h"
#include "app/common_options.h"
#include "app/method_variants.h"
#include "app/plots.h"
#include "app/process_pool.h"
#include "app/shards.h"
#include "app/slurm.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"

namespace clothloop::app {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  for (char c : text) {
    if (c == separator) {
      if (!part.empty()) parts.push_back(part);
      part.clear();
    } else {
      part += c;
    }
  }
  if (!part.empty()) parts.push_back(part);
  return parts;
}

/// The `clothloop flatten` process of one episode (run_process_pool: one process each).
ProcessJob episode_job(const BenchEpisode& e, const fs::path& scene, const BenchRun& run) {
  const MethodVariant variant = parse_method_variant(e.method, "--methods");
  std::vector<std::string> args{"--quiet", "flatten", "--scene", scene.string(), "--state", e.state.string(),
                                "--method", std::string(name_of(variant.method)), "--out", e.out.string()};
  for (const std::string& set : variant.planner_sets) args.insert(args.end(), {"--set", set});
  if (!run.calibration.empty()) args.insert(args.end(), {"--calibration", run.calibration.string()});
  if (!run.backend.empty()) args.insert(args.end(), {"--backend", run.backend});
  if (run.record) args.push_back("--record");
  return {args, "episode " + e.method + " / " + e.experiment};
}

void show_progress(size_t done, size_t total, bool terminal) {
  if (terminal) {
    const int width = 30, filled = int(width * done / std::max<size_t>(total, 1));
    fprintf(stderr, "\r[%s%s] %zu/%zu episodes", std::string(size_t(filled), '#').c_str(),
            std::string(size_t(width - filled), '.').c_str(), done, total);
    if (done == total) fprintf(stderr, "\n");
  }
}

}  // namespace

void add_bench_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("bench", "Run every method on the benchmark's stored initial states (resumable) "
                                          "and write the paper's tables and plots");
  auto suite = std::make_shared<std::string>("scenes/benchmark");
  auto methods = std::make_shared<std::string>("geometry,clustering");
  auto jobs = std::make_shared<int>(int(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN))));
  auto out = std::make_shared<std::string>();
  auto calibration_drops = std::make_shared<int>(20);
  auto backend = std::make_shared<std::string>();
  auto record = std::make_shared<bool>(false);
  add_backend_option(cmd, *backend);
  add_record_option(cmd, *record);
  cmd->add_option("--calibration-drops", *calibration_drops,
                  "Grasp-and-drops when the suite has no scene.calibration.json")->capture_default_str()->check(CLI::Range(1, 100));
  cmd->add_option("--suite", *suite, "Folder with scene.yaml, its calibration and the exp*.ply states")->capture_default_str();
  cmd->add_option("--methods", *methods,
                  "Comma-separated methods; METHOD:KEY=VALUE[:KEY=VALUE] changes planner settings (a variant)")
      ->capture_default_str();
  cmd->add_option("--jobs", *jobs, "Episodes in parallel (default: one per core)")->check(CLI::Range(1, 64));
  cmd->add_option("--out", *out, "Output folder (required unless --report)");
  // Sharding and Slurm (docs/benchmark.md "Sharding and Slurm").
  auto shard = std::make_shared<std::string>();
  auto report = std::make_shared<std::string>();
  auto slurm = std::make_shared<SlurmOptions>();
  cmd->add_option("--shard", *shard, "Run only share K of N of the episodes (K/N) into --out; no tables");
  cmd->add_option("--report", *report, "Write the tables of whatever has finished in this bench folder and exit");
  add_slurm_options(cmd, *slurm);
  cmd->callback([=, &global] {
    configure_logging(global);
    if (!report->empty()) {
      const std::size_t missing = write_bench_report(*report);
      if (missing > 0) throw std::runtime_error(std::to_string(missing) + " episodes not finished (report.md lists them)");
      spdlog::info("bench: report of every episode in {}", *report);
      return;
    }
    if (out->empty()) throw InputError("bench: --out is required (or --report DIR)");
    const Shard share = shard->empty() ? Shard{} : parse_shard(*shard);
    const fs::path suite_dir = *suite, out_dir = *out;
    const fs::path scene = suite_dir / "scene.yaml";
    if (!fs::exists(scene)) throw InputError(scene.string() + ": benchmark scene not found");
    refuse_overwriting_inputs(suite_inputs(suite_dir), {}, {out_dir});
    // Temporaries of a killed earlier run (tables, plots, calibration) are its own to clear.
    if (fs::exists(out_dir)) remove_stale_temporaries(out_dir);
    // The suite's calibration, or one made now (and kept with the results, so a resumed run
    // normalises the same way).
    fs::path calibration = suite_dir / "scene.calibration.json";
    if (!fs::exists(calibration)) {
      calibration = out_dir / "calibration.json";
      if (!fs::exists(calibration)) {
        spdlog::info("bench: the suite is not calibrated; calibrating with {} grasp-and-drops", *calibration_drops);
        write_calibration(calibration, calibrate(load_scene_option(scene.string(), *backend), *calibration_drops));
      }
    }
    const auto method_list = split(*methods, ',');
    if (method_list.empty()) throw InputError("--methods: no method given");
    for (const auto& m : method_list)  // a variant's settings meet the scene's checks before any episode runs
      load_scene_option(scene.string(), *backend, parse_method_variant(m, "--methods").planner_sets);

    BenchRun run = describe_bench_run(suite_dir, calibration, method_list, *backend);
    run.record = *record;
    record_bench_run(out_dir, run);
    if (slurm->use) return submit_slurm(out_dir, run, *slurm, global.quiet);

    // Finished episodes (summary.json, written last and atomically) are kept and skipped.
    std::vector<BenchEpisode> pending, all;
    const auto episodes = bench_episodes(run, out_dir);
    for (std::size_t k = 0; k < episodes.size(); ++k)
      if (in_shard(k, share)) {
        all.push_back(episodes[k]);
        if (!finished(episodes[k])) pending.push_back(episodes[k]);
      }
    const size_t total = all.size();
    size_t done = total - pending.size();
    spdlog::info("bench: {} episodes, {} already finished, {} jobs", total, done, *jobs);
    const bool terminal = isatty(STDERR_FILENO) && !global.quiet;
    const auto start = std::chrono::steady_clock::now();
    std::vector<ProcessJob> episode_jobs;
    for (const BenchEpisode& e : pending) {
      fs::remove_all(e.out);  // an unfinished earlier attempt starts again from scratch
      episode_jobs.push_back(episode_job(e, scene, run));
    }
    show_progress(done, total, terminal);
    const int failures =
        run_process_pool(episode_jobs, *jobs, [&](std::size_t, int) { show_progress(++done, total, terminal); });
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (failures > 0) throw std::runtime_error(std::to_string(failures) + " episodes failed; rerun to retry them");

    if (share.count > 1) {
      spdlog::info("bench: shard {}/{} finished in {:.0f} s; tables: clothloop bench --report {}", share.index,
                   share.count, wall, out_dir.string());
      return;
    }
    write_bench_report(out_dir, wall);
    spdlog::info("bench: finished in {:.0f} s; tables and plots in {}", wall, out_dir.string());
  });
}

}  // namespace clothloop::app
