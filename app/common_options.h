// Options several subcommands share: the scene, the input state and its import options.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "app/commands.h"
#include "clothloop/core/scene.h"
#include "clothloop/sim/cloth_state.h"

namespace clothloop::app {

/// `--state S [--up x|y|z] [--scale S] [--place]` (docs/design.md "File formats").
struct StateOptions {
  std::string path;
  std::string up = "z";
  double scale = 1.0;
  bool place = false;
  std::string constraints;  ///< optional spring constraint file (docs/massspring.md)
};

void add_scene_option(CLI::App* cmd, std::string& scene_path);
/// `--backend bullet|massspring`: overrides the scene's sim.backend (empty: keep it).
void add_backend_option(CLI::App* cmd, std::string& backend);
/// `--set planner.KEY=VALUE` (repeatable): planner settings changed for this run. Only the
/// planner's: states and calibrations belong to a scene's cloth, table, camera and simulator.
void add_planner_set_option(CLI::App* cmd, std::vector<std::string>& assignments);
/// The scene at `scene_path` (or the embedded default) with the --backend override and the
/// `--set` assignments applied (InputError naming the key for a bad one).
Scene load_scene_option(const std::string& scene_path, const std::string& backend,
                        const std::vector<std::string>& planner_sets = {});
void add_state_options(CLI::App* cmd, StateOptions& options, bool required);
/// `--record`: the episode also writes episode.h5 (app/episode_recorder.h).
void add_record_option(CLI::App* cmd, bool& record);
/// Loads the state with the scene's cloth mass and thickness for files that lack them, and
/// its springs from --constraints when given.
ClothState load_state_option(const StateOptions& options, const Scene& scene);
/// `--until-flatness P [--max-drops M]` (app/crumpling.h): keep dropping `what` until the
/// episode's first image reads at most P % normalised global flatness, at most M drops in all.
/// `until_flatness` stays negative when the option is not given.
void add_until_flatness_options(CLI::App* cmd, double& until_flatness, int& max_drops, const std::string& what);
/// A CLI check: the value is a finite number in [low, high] (CLI11's own range checks let
/// "nan" through).
CLI::Validator finite_range(double low, double high);
/// A CLI check: the value names a Choice (scene.h's name table), e.g. choice_of<PlannerMethod>().
template <typename Choice>
CLI::Validator choice_of() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return choice_named<Choice>(text) ? "" : "'" + text + "' must be " + choice_names<Choice>();
      },
      choice_names<Choice>());
}
/// A CLI check for seeds: a whole number in [0, 2^64 - 1] (no sign, no wrap-around).
CLI::Validator seed_value();
/// The input files a state option names (the state and its constraint file; empty if none).
std::vector<std::string> state_inputs(const StateOptions& options);
/// The input files of a benchmark suite folder: scene.yaml, its calibration, the exp*.ply.
std::vector<std::filesystem::path> suite_inputs(const std::filesystem::path& suite);
/// The exp<N>.ply initial states of a suite, ordered by N; InputError for an exp*.ply
/// whose N is not a whole number, or for none at all.
std::vector<std::filesystem::path> suite_states(const std::filesystem::path& suite);
/// Starts this program again as a child process with `args` (after the program name); returns
/// its pid. The child is killed when this process dies (PR_SET_PDEATHSIG), so a killed
/// benchmark leaves no episode running. Throws std::runtime_error if it cannot be started.
int start_self(const std::vector<std::string>& args);
/// Sets the spdlog level from --quiet / --verbose.
void configure_logging(const GlobalOptions& global);

}  // namespace clothloop::app
