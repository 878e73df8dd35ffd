#include "app/common_options.h"

#include <spdlog/spdlog.h>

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
}

ClothState load_state_option(const StateOptions& options, const Scene& scene) {
  return load_state(options.path, ImportOptions{options.up[0], options.scale, options.place}, scene.cloth.mass,
                    scene.cloth.thickness);
}

void configure_logging(const GlobalOptions& global) {
  spdlog::set_pattern("%v");
  spdlog::set_level(global.quiet ? spdlog::level::err : global.verbose ? spdlog::level::debug : spdlog::level::info);
}

}  // namespace clothloop::app
