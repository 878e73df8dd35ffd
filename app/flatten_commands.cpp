// `clothloop flatten`, `clothloop run` (the main job) and `clothloop calibrate`.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "app/calibration_io.h"
#include "app/commands.h"
#include "app/common_options.h"
#include "app/episode.h"
#include "app/report.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "clothloop/sim/simulator.h"

namespace clothloop::app {
namespace {

std::string percent(const FlatnessValue& value) {
  return value.normalised ? std::to_string(int(std::lround(*value.normalised))) + " %"
                          : fmt::format("{:.3f} (raw)", value.raw);
}
std::string percent(const std::optional<FlatnessValue>& value) { return value ? percent(*value) : "-"; }

void print_summary(const EpisodeResult& r, const std::filesystem::path& out) {
  const Flatness& start = r.log.front().flatness;
  const Flatness& end = r.log.back().flatness;
  spdlog::info("flattened in {} actions ({}): global flatness {} -> {}, local {} -> {}, coverage {:.3f} -> {:.3f}",
               r.actions, r.halt_reason, percent(start.global), percent(end.global), percent(start.local),
               percent(end.local), start.coverage.raw, end.coverage.raw);
  spdlog::info("{:.1f} s simulated in {:.1f} s wall; results in {}", r.sim_time_s, r.wall_s, out.string());
}

/// The scene's cloth crumpled with its own drops and seed.
ClothState crumpled_cloth(const Scene& scene) {
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  crumple(*sim, scene, scene.crumple.drops, scene.sim.seed);
  return sim->state();
}

/// `flatten`: one episode from a state file (or the scene's crumpled cloth).
struct FlattenOptions {
  std::string scene_path, method, out, calibration, backend;
  std::vector<std::string> planner_sets;  ///< --set planner.KEY=VALUE
  StateOptions state;
  bool video = false, images = false, record = false;
};

void flatten(const FlattenOptions& o, const GlobalOptions& global) {
  refuse_overwriting_inputs({o.scene_path, o.state.path, o.state.constraints, o.calibration,
                             o.scene_path.empty() ? "" : calibration_beside(o.scene_path)},
                            {}, {o.out});
  const Scene scene = load_scene_option(o.scene_path, o.backend, o.planner_sets);
  EpisodeOptions options;
  options.method = o.method.empty() ? scene.planner.method : parse_choice<PlannerMethod>(o.method, "--method");
  options.out_dir = o.out;
  options.planner_sets = o.planner_sets;
  options.video = o.video;
  options.iteration_images = o.images;
  options.record = o.record;
  options.calibration = calibration_for(o.scene_path, o.calibration);
  options.quiet = global.quiet;
  // A folder run again is unfinished until this run finishes: its old summary and report
  // (what bench resumes by) go first, so a kill never leaves them beside a partial log.
  for (const char* finished : {"summary.json", "report.md"}) std::filesystem::remove(options.out_dir / finished);
  const ClothState initial = o.state.path.empty() ? crumpled_cloth(scene) : load_state_option(o.state, scene);
  const EpisodeResult result = run_episode(scene, initial, options);
  write_episode_report(options.out_dir / "report.md", scene, options, result);
  print_summary(result, options.out_dir);
}

void add_flatten_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("flatten", "Flatten a cloth state with one planner and write the episode");
  auto o = std::make_shared<FlattenOptions>();
  add_scene_option(cmd, o->scene_path);
  add_backend_option(cmd, o->backend);
  add_planner_set_option(cmd, o->planner_sets);
  add_state_options(cmd, o->state, false);
  cmd->add_option("--method", o->method, choice_names<PlannerMethod>() + " (default: planner.method)")
      ->check(choice_of<PlannerMethod>());
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--calibration", o->calibration, "Calibration JSON (default: beside the scene)");
  cmd->add_flag("--video", o->video, "Write video.mp4 of the episode");
  cmd->add_flag("--images", o->images, "Write the depth image and overlay of every iteration");
  add_record_option(cmd, o->record);
  cmd->callback([o, &global] {
    configure_logging(global);
    flatten(*o, global);
  });
}

/// `run`: the main job, crumple then flatten (geometry-based perception unless `--method`),
/// video included.
void run(const std::string& scene_path, const std::string& backend, const std::vector<std::string>& planner_sets,
         const std::string& method, const std::filesystem::path& dir, bool record, const GlobalOptions& global) {
  refuse_overwriting_inputs({scene_path, scene_path.empty() ? "" : calibration_beside(scene_path)}, {}, {dir});
  const Scene scene = load_scene_option(scene_path, backend, planner_sets);
  const auto start = std::chrono::steady_clock::now();
  const ClothState crumpled = crumpled_cloth(scene);
  save_state(dir / "crumpled.ply", crumpled);
  spdlog::info("crumpled with {} grasp-and-drops (seed {}) in {:.1f} s", scene.crumple.drops, scene.sim.seed,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  EpisodeOptions options;
  options.method = method.empty() ? PlannerMethod::geometry : parse_choice<PlannerMethod>(method, "--method");
  options.out_dir = dir;
  options.planner_sets = planner_sets;
  options.video = true;
  options.record = record;
  options.calibration = calibration_for(scene_path, "");
  options.quiet = global.quiet;
  if (!options.calibration.global) spdlog::warn("the scene is not calibrated: flatness is reported raw");
  else write_calibration(dir / "calibration.json", options.calibration);
  const EpisodeResult result = run_episode(scene, crumpled, options);
  write_episode_report(dir / "report.md", scene, options, result);
  print_summary(result, dir);
}

void add_run_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("run", "The main job: crumple the scene's cloth, flatten it with geometry-based "
                                        "perception, write video, log, plot, report and final state");
  auto scene_path = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>("out/run");
  auto backend = std::make_shared<std::string>();
  auto record = std::make_shared<bool>(false);
  auto method = std::make_shared<std::string>();
  auto planner_sets = std::make_shared<std::vector<std::string>>();
  add_scene_option(cmd, *scene_path);
  add_backend_option(cmd, *backend);
  add_planner_set_option(cmd, *planner_sets);
  cmd->add_option("--out", *out, "Output folder")->capture_default_str();
  cmd->add_option("--method", *method, choice_names<PlannerMethod>() + " (default: geometry)")
      ->check(choice_of<PlannerMethod>());
  add_record_option(cmd, *record);
  cmd->callback([=, &global] {
    configure_logging(global);
    run(*scene_path, *backend, *planner_sets, *method, *out, *record, global);
  });
}

/// `calibrate`: the flat and crumpled value of each flatness index, beside the scene.
void add_calibrate_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("calibrate", "Measure the flat and the crumpled value of each flatness index "
                                              "(paper §4.2) and store them beside the scene");
  auto scene_path = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto drops = std::make_shared<int>(20);
  auto backend = std::make_shared<std::string>();
  add_scene_option(cmd, *scene_path);
  add_backend_option(cmd, *backend);
  cmd->add_option("--out", *out, "Output JSON (default: <scene>.calibration.json beside the scene)");
  cmd->add_option("--drops", *drops, "Grasp-and-drops for the crumpled value")->capture_default_str()->check(CLI::Range(1, 100));
  cmd->callback([=, &global] {
    configure_logging(global);
    const Scene scene = load_scene_option(*scene_path, *backend);
    std::filesystem::path target = *out;
    if (target.empty()) {
      if (scene_path->empty()) throw InputError("calibrate: give --scene or --out (the default scene is embedded)");
      target = calibration_beside(*scene_path);
    }
    refuse_overwriting_inputs({*scene_path}, {target});
    write_calibration(target, calibrate(scene, *drops));
    spdlog::info("wrote {}", target.string());
  });
}

}  // namespace

void add_flatten_commands(CLI::App& app, const GlobalOptions& global) {
  add_flatten_command(app, global);
  add_run_command(app, global);
  add_calibrate_command(app, global);
}

}  // namespace clothloop::app
