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

void check_method(const std::string& method) {
  if (method != "geometry" && method != "clustering" && method != "random" && method != "corner")
    throw InputError("--method must be geometry, clustering, random or corner, not '" + method + "'");
}

std::string percent(const nlohmann::json& value) {
  if (value.is_object() && value["normalised"].is_number())
    return std::to_string(int(std::lround(value["normalised"].get<double>()))) + " %";
  return value.is_object() && value["raw"].is_number() ? fmt::format("{:.3f} (raw)", value["raw"].get<double>()) : "-";
}

void print_summary(const EpisodeResult& r, const std::filesystem::path& out) {
  const auto& start = r.log.front()["flatness"];
  const auto& end = r.log.back()["flatness"];
  spdlog::info("flattened in {} actions ({}): global flatness {} -> {}, local {} -> {}, coverage {:.3f} -> {:.3f}",
               r.actions, r.halt_reason, percent(start["global"]), percent(end["global"]), percent(start["local"]),
               percent(end["local"]), start["coverage"]["raw"].get<double>(), end["coverage"]["raw"].get<double>());
  spdlog::info("{:.1f} s simulated in {:.1f} s wall; results in {}", r.sim_time_s, r.wall_s, out.string());
}

}  // namespace

void add_flatten_commands(CLI::App& app, const GlobalOptions& global) {
  {
    auto* cmd = app.add_subcommand("flatten", "Flatten a cloth state with one planner and write the episode");
    auto scene_path = std::make_shared<std::string>();
    auto state = std::make_shared<StateOptions>();
    auto method = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto calibration = std::make_shared<std::string>();
    auto video = std::make_shared<bool>(false);
    auto images = std::make_shared<bool>(false);
    auto backend = std::make_shared<std::string>();
    add_scene_option(cmd, *scene_path);
    add_backend_option(cmd, *backend);
    add_state_options(cmd, *state, false);
    cmd->add_option("--method", *method, "geometry | clustering | random | corner (default: planner.method)");
    cmd->add_option("--out", *out, "Output folder")->required();
    cmd->add_option("--calibration", *calibration, "Calibration JSON (default: beside the scene)");
    cmd->add_flag("--video", *video, "Write video.mp4 of the episode");
    cmd->add_flag("--images", *images, "Write the depth image and overlay of every iteration");
    cmd->callback([=, &global] {
      configure_logging(global);
      refuse_overwriting_inputs({*scene_path, state->path, state->constraints, *calibration,
                                 scene_path->empty() ? "" : calibration_beside(*scene_path)},
                                {}, {*out});
      const Scene scene = load_scene_option(*scene_path, *backend);
      EpisodeOptions options;
      options.method = method->empty() ? scene.planner.method : *method;
      check_method(options.method);
      options.out_dir = *out;
      options.video = *video;
      options.iteration_images = *images;
      options.calibration = calibration_for(*scene_path, *calibration);
      options.quiet = global.quiet;
      // A folder run again is unfinished until this run finishes: its old summary and report
      // (what bench resumes by) go first, so a kill never leaves them beside a partial log.
      for (const char* finished : {"summary.json", "report.md"}) std::filesystem::remove(options.out_dir / finished);
      // Without a state: the scene's cloth crumpled with its own drops and seed.
      ClothState initial;
      if (state->path.empty()) {
        auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
        crumple(*sim, scene, scene.crumple.drops, scene.sim.seed);
        initial = sim->state();
      } else {
        initial = load_state_option(*state, scene);
      }
      const EpisodeResult result = run_episode(scene, initial, options);
      write_episode_report(options.out_dir / "report.md", scene, options, result);
      print_summary(result, options.out_dir);
    });
  }
  {
    auto* cmd = app.add_subcommand("run", "The main job: crumple the scene's cloth, flatten it with geometry-based "
                                          "perception, write video, log, plot, report and final state");
    auto scene_path = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>("out/run");
    auto backend = std::make_shared<std::string>();
    add_scene_option(cmd, *scene_path);
    add_backend_option(cmd, *backend);
    cmd->add_option("--out", *out, "Output folder")->capture_default_str();
    cmd->callback([=, &global] {
      configure_logging(global);
      refuse_overwriting_inputs({*scene_path, scene_path->empty() ? "" : calibration_beside(*scene_path)}, {}, {*out});
      const Scene scene = load_scene_option(*scene_path, *backend);
      const std::filesystem::path dir = *out;
      const auto start = std::chrono::steady_clock::now();
      auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
      crumple(*sim, scene, scene.crumple.drops, scene.sim.seed);
      save_state(dir / "crumpled.ply", sim->state());
      spdlog::info("crumpled with {} grasp-and-drops (seed {}) in {:.1f} s", scene.crumple.drops, scene.sim.seed,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      EpisodeOptions options;
      options.method = "geometry";
      options.out_dir = dir;
      options.video = true;
      options.calibration = calibration_for(*scene_path, "");
      options.quiet = global.quiet;
      if (!options.calibration.global) spdlog::warn("the scene is not calibrated: flatness is reported raw");
      else write_calibration(dir / "calibration.json", options.calibration);
      const EpisodeResult result = run_episode(scene, sim->state(), options);
      write_episode_report(dir / "report.md", scene, options, result);
      print_summary(result, dir);
    });
  }
  {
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
}

}  // namespace clothloop::app
