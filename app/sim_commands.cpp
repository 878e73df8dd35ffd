// `clothloop crumple` and `clothloop simulate`: headless stepping of the cloth.
#include <spdlog/spdlog.h>

#include <chrono>

#include "app/commands.h"
#include "app/calibration_io.h"
#include "app/common_options.h"
#include "app/crumpling.h"
#include "app/state_report_json.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "clothloop/sim/simulator.h"
#include "clothloop/sim/state_report.h"

#include <fmt/format.h>

namespace clothloop::app {
namespace {

void add_inspect_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("inspect", "Report a state's self-intersections, largest strain and residual speed");
  auto scene_path = std::make_shared<std::string>();
  auto state = std::make_shared<StateOptions>();
  auto json_out = std::make_shared<std::string>();
  add_scene_option(cmd, *scene_path);
  add_state_options(cmd, *state, true);
  cmd->add_option("--json", *json_out, "Also write the report as JSON here");
  cmd->callback([=, &global] {
    configure_logging(global);
    refuse_overwriting_inputs({*scene_path, state->path, state->constraints}, {*json_out});
    const Scene scene = load_scene_option(*scene_path, "");
    const StateReport r = inspect_state(load_state_option(*state, scene));
    fmt::print("{}: {} nodes, {} faces\n"
               "  intersecting triangle pairs: {}\n"
               "  largest structural strain:   {:.2f} % ({})\n"
               "  largest stretch:             {:.2f} % ({} links over {:.0f} %)\n"
               "  largest compression:         {:.2f} % ({} links over {:.0f} %)\n"
               "  node speed:                  max {:.4f} m/s, mean {:.4f} m/s\n",
               state->path, r.nodes, r.faces, r.intersecting_triangle_pairs, 100 * r.max_strain,
               r.max_strain_signed >= 0 ? "stretched" : "compressed", 100 * r.max_stretch, r.stretched_links,
               100 * kReportedStrain, 100 * r.max_compression, r.compressed_links, 100 * kReportedStrain, r.max_speed,
               r.mean_speed);
    if (!json_out->empty()) write_file_atomically(*json_out, state_report_json(r).dump(2) + "\n");
  });
}

}  // namespace

void add_sim_commands(CLI::App& app, const GlobalOptions& global) {
  {
    auto* cmd = app.add_subcommand("crumple", "Crumple the scene's flat cloth by grasp-and-drop and save the state");
    auto scene_path = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto drops = std::make_shared<int>(-1);
    auto seed = std::make_shared<std::uint64_t>(0);
    auto has_seed = std::make_shared<bool>(false);
    auto backend = std::make_shared<std::string>();
    auto until = std::make_shared<double>(-1);
    auto max_drops = std::make_shared<int>(20);
    auto calibration = std::make_shared<std::string>();
    auto report = std::make_shared<std::string>();
    add_scene_option(cmd, *scene_path);
    add_backend_option(cmd, *backend);
    cmd->add_option("--drops", *drops, "Number of grasp-and-drops (default: crumple.drops of the scene)")
        ->check(CLI::Range(0, 20));
    cmd->add_option("--seed", *seed, "Random seed (default: sim.seed of the scene)")
        ->check(seed_value())
        ->each([has_seed](const std::string&) { *has_seed = true; });
    cmd->add_option("--out", *out, "Output state (.ply)")->required();
    add_until_flatness_options(cmd, *until, *max_drops, "the cloth");
    cmd->add_option("--calibration", *calibration, "With --until-flatness: calibration JSON (default: beside the scene)")
        ->needs("--until-flatness");
    cmd->add_option("--report", *report, "Write the drops made and the first image's flatness as JSON here");
    cmd->callback([=, &global] {
      configure_logging(global);
      refuse_overwriting_inputs({*scene_path, *calibration}, {*out, *report});
      const Scene scene = load_scene_option(*scene_path, *backend);
      const int k = *drops >= 0 ? *drops : scene.crumple.drops;
      if (*until >= 0 && *max_drops < k)
        throw InputError(fmt::format("--max-drops ({}) is below --drops ({})", *max_drops, k));
      const std::uint64_t s = *has_seed ? *seed : scene.sim.seed;
      const auto start = std::chrono::steady_clock::now();
      const CrumpleResult r =
          crumple_state(scene, k, s, *until >= 0 ? std::optional<double>(*until) : std::nullopt, *max_drops,
                        *until >= 0 || !report->empty() ? calibration_for(*scene_path, *calibration) : Calibration{});
      // The report before the state: a state on disk always has its report (suite make resumes by states).
      if (!report->empty()) write_file_atomically(*report, crumple_report_json(r, s).dump(2) + "\n");
      save_state(*out, r.state);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      spdlog::info("crumpled with {} drops (seed {}): {:.2f} s simulated in {:.2f} s; wrote {}", r.drops, s,
                   r.sim_time_s, wall, *out);
    });
  }
  {
    auto* cmd = app.add_subcommand("simulate", "Step the cloth for a given simulated time and save the state");
    auto scene_path = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto duration = std::make_shared<double>(0);
    auto state = std::make_shared<StateOptions>();
    auto backend = std::make_shared<std::string>();
    add_scene_option(cmd, *scene_path);
    add_backend_option(cmd, *backend);
    add_state_options(cmd, *state, false);
    cmd->add_option("--time", *duration, "Simulated time to step (s)")->required()->check(finite_range(0, 3600));
    cmd->add_option("--out", *out, "Output state (.ply)")->required();
    cmd->callback([=, &global] {
      configure_logging(global);
      refuse_overwriting_inputs({*scene_path, state->path, state->constraints}, {*out});
      const Scene scene = load_scene_option(*scene_path, *backend);
      // Without a state: the scene's flat cloth 5 cm above the table.
      const ClothState initial = state->path.empty() ? flat_cloth(scene, 0.05) : load_state_option(*state, scene);
      const auto start = std::chrono::steady_clock::now();
      auto sim = make_simulator(scene, initial);
      run_for(*sim, *duration);
      save_state(*out, sim->state());
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      spdlog::info("simulated {:.3f} s in {:.2f} s ({:.2f} ms/step); wrote {}", sim->time(), wall,
                   1000 * wall / std::max(1.0, sim->time() / sim->timestep()), *out);
    });
  }
  add_inspect_command(app, global);
}

}  // namespace clothloop::app
