#include "app/common_options.h"

#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <csignal>
#include <filesystem>

#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "clothloop/sim/constraints.h"


namespace clothloop::app {

void add_scene_option(CLI::App* cmd, std::string& scene_path) {
  cmd->add_option("--scene", scene_path, "Scene YAML (default: the embedded default scene)");
}

void add_state_options(CLI::App* cmd, StateOptions& options, bool required) {
  auto* state = cmd->add_option("--state", options.path, "Initial state: .ply (ours or any mesh), .obj, or .txt particle grid");
  if (required) state->required();
  cmd->add_option("--up", options.up, "Up axis of the state file (x, y or z)")->check(CLI::IsMember({"x", "y", "z"}));
  cmd->add_option("--scale", options.scale, "Scale the state's coordinates by this factor (in [1e-6, 1e6])")
      ->check(finite_range(1e-6, 1e6));
  cmd->add_flag("--place", options.place, "Recentre the state on the table and rest its lowest node on it");
  cmd->add_option("--constraints", options.constraints,
                  "Spring constraint file for the state's particles (rows 'a b rest_length kind'; "
                  "default: springs derived from the grid or mesh)")
      ->needs(state);  // springs join the particles of a state; without one they would be ignored
}

void add_backend_option(CLI::App* cmd, std::string& backend) {
  cmd->add_option("--backend", backend, "Simulator: " + choice_names<SimBackend>() + " (default: sim.backend of the scene)")
      ->check(choice_of<SimBackend>());
}

void add_record_option(CLI::App* cmd, bool& record) {
  cmd->add_flag("--record", record,
                "Also write episode.h5: depth, RGB, mask, node positions, pulls and flatness of every iteration "
                "(HDF5; docs/flattening.md \"Recorded episodes\")");
}

void add_planner_set_option(CLI::App* cmd, std::vector<std::string>& assignments) {
  cmd->add_option("--set", assignments,
                  "planner.KEY=VALUE: change a planner setting for this run (repeatable; docs/scenes.md)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

Scene load_scene_option(const std::string& scene_path, const std::string& backend,
                        const std::vector<std::string>& planner_sets) {
  std::vector<SceneOverride> overrides;
  for (const std::string& assignment : planner_sets) {
    overrides.push_back(parse_scene_override(assignment, "--set"));
    if (overrides.back().section != "planner")
      throw InputError("--set: '" + assignment + "': only planner.* keys can be set (a state and its calibration "
                       "belong to the scene's cloth, table, camera and simulator)");
  }
  Scene scene = overrides.empty() ? scene_or_default(scene_path)
                : scene_path.empty()
                    ? parse_scene_with_overrides(default_scene_yaml(), "<default scene>", overrides)
                    : parse_scene_with_overrides(read_file(scene_path), scene_path, overrides);
  if (!backend.empty()) scene.sim.backend = parse_choice<SimBackend>(backend, "--backend");
  return scene;
}

ClothState load_state_option(const StateOptions& options, const Scene& scene) {
  ClothState state = load_state(options.path, ImportOptions{options.up[0], options.scale, options.place},
                                scene.cloth.mass, scene.cloth.thickness);
  if (!options.constraints.empty()) {
    if (options.path.empty()) throw InputError("--constraints needs --state (the particles the springs join)");
    state.constraints = load_constraints(options.constraints, int(state.size()));
  }
  return state;
}

void add_until_flatness_options(CLI::App* cmd, double& until_flatness, int& max_drops, const std::string& what) {
  auto* until = cmd->add_option("--until-flatness", until_flatness,
                                "Drop " + what + " again (after its drops) until the episode's first image of it "
                                "reads at most this normalised global flatness (%; needs the scene's calibration)")
                    ->check(finite_range(0, 100));
  cmd->add_option("--max-drops", max_drops, "With --until-flatness: most drops of " + what + " in all")
      ->capture_default_str()
      ->check(CLI::Range(1, 100))
      ->needs(until);
}

CLI::Validator finite_range(double low, double high) {
  const std::string range = "[" + fmt::format("{:g}", low) + ", " + fmt::format("{:g}", high) + "]";
  return CLI::Validator(
      [low, high, range](std::string& text) -> std::string {
        double value = 0;
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
          return "'" + text + "' is not a finite number";
        if (value < low || value > high) return "'" + text + "' is outside " + range;
        return "";
      },
      "FINITE in " + range);
}

CLI::Validator seed_value() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::uint64_t value = 0;  // from_chars: no sign accepted, out of range reported
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (error != std::errc() || end != text.data() + text.size())
          return "seed '" + text + "' must be a whole number in [0, 18446744073709551615]";
        return "";
      },
      "UINT64");
}

std::vector<std::string> state_inputs(const StateOptions& options) { return {options.path, options.constraints}; }

std::vector<std::filesystem::path> suite_inputs(const std::filesystem::path& suite) {
  std::vector<std::filesystem::path> inputs{suite / "scene.yaml", suite / "scene.calibration.json"};
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(suite, error))
    if (entry.path().extension() == ".ply") inputs.push_back(entry.path());
  return inputs;
}

std::vector<std::filesystem::path> suite_states(const std::filesystem::path& suite) {
  std::vector<std::pair<long long, std::filesystem::path>> numbered;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(suite, error)) {
    const std::string stem = entry.path().stem().string();
    if (entry.path().extension() != ".ply" || stem.rfind("exp", 0) != 0) continue;
    long long n = -1;
    const auto [end, parse_error] = std::from_chars(stem.data() + 3, stem.data() + stem.size(), n);
    if (parse_error != std::errc() || end != stem.data() + stem.size() || n < 0)
      throw InputError(entry.path().string() + ": suite states are named exp<N>.ply, N a whole number");
    numbered.emplace_back(n, entry.path());
  }
  if (numbered.empty()) throw InputError(suite.string() + ": no exp*.ply initial states");
  std::sort(numbered.begin(), numbered.end());
  std::vector<std::filesystem::path> states;
  for (auto& [n, path] : numbered) states.push_back(path);
  return states;
}

int start_self(const std::vector<std::string>& args) {
  const std::string exe = std::filesystem::read_symlink("/proc/self/exe").string();
  std::vector<std::string> all{exe};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("cannot start " + exe);
  if (pid == 0) {
    // The child: only async-signal-safe calls until exec. Die with the parent; if the parent
    // is already gone (it died before prctl took effect), the signal would never come: exit.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(1);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

void configure_logging(const GlobalOptions& global) {
  spdlog::set_pattern("%v");
  spdlog::set_level(global.quiet ? spdlog::level::err : global.verbose ? spdlog::level::debug : spdlog::level::info);
}

}  // namespace clothloop::app
