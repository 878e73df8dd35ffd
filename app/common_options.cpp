#include "app/common_options.h"

#include <spawn.h>
#include <spdlog/spdlog.h>

#include <filesystem>

#include "clothloop/core/errors.h"
#include "clothloop/sim/constraints.h"

extern char** environ;

namespace clothloop::app {

void add_scene_option(CLI::App* cmd, std::string& scene_path) {
  cmd->add_option("--scene", scene_path, "Scene YAML (default: the embedded default scene)");
}

void add_state_options(CLI::App* cmd, StateOptions& options, bool required) {
  auto* state = cmd->add_option("--state", options.path, "Initial state: .ply (ours or any mesh), .obj, or .txt particle grid");
  if (required) state->required();
  cmd->add_option("--up", options.up, "Up axis of the state file (x, y or z)")->check(CLI::IsMember({"x", "y", "z"}));
  cmd->add_option("--scale", options.scale, "Scale the state's coordinates by this factor")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--place", options.place, "Recentre the state on the table and rest its lowest node on it");
  cmd->add_option("--constraints", options.constraints,
                  "Spring constraint file for the state's particles (rows 'a b rest_length kind'; "
                  "default: springs derived from the grid or mesh)");
}

void add_backend_option(CLI::App* cmd, std::string& backend) {
  cmd->add_option("--backend", backend, "Simulator: bullet or massspring (default: sim.backend of the scene)")
      ->check(CLI::IsMember({"bullet", "massspring"}));
}

Scene load_scene_option(const std::string& scene_path, const std::string& backend) {
  Scene scene = scene_or_default(scene_path);
  if (!backend.empty()) scene.sim.backend = backend;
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

int start_self(const std::vector<std::string>& args) {
  const std::string exe = std::filesystem::read_symlink("/proc/self/exe").string();
  std::vector<std::string> all{exe};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error("cannot start " + exe);
  return pid;
}

void configure_logging(const GlobalOptions& global) {
  spdlog::set_pattern("%v");
  spdlog::set_level(global.quiet ? spdlog::level::err : global.verbose ? spdlog::level::debug : spdlog::level::info);
}

}  // namespace clothloop::app
