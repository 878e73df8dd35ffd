// Scene overrides: `section.key` values written into a scene's YAML text, which is then parsed
// by parse_scene like any scene file, so an override meets exactly the checks (and messages)
// the same key would meet in the file. Used by the command line's `--set` and by Python's
// Scene.with_overrides.
#include <yaml-cpp/yaml.h>

#include "clothloop/core/errors.h"
#include "clothloop/core/scene.h"
#include "strict_yaml.h"

namespace clothloop {

SceneOverride parse_scene_override(const std::string& assignment, const std::string& option) {
  const auto equals = assignment.find('=');
  const auto dot = assignment.find('.');
  if (equals == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 >= equals)
    throw InputError(option + ": '" + assignment + "' is not SECTION.KEY=VALUE (e.g. planner.pull_sizing=slack)");
  return {assignment.substr(0, dot), assignment.substr(dot + 1, equals - dot - 1), assignment.substr(equals + 1)};
}

namespace {

/// The value as strictly as a scene file's text (no aliases, no second document, …).
YAML::Node value_of(const SceneOverride& o, const std::string& source) {
  return core_detail::load_strict_yaml(o.value_yaml, source + ": " + (o.key.empty() ? o.section : o.section + "." + o.key));
}

}  // namespace

Scene parse_scene_with_overrides(const std::string& yaml_text, const std::string& source,
                                 const std::vector<SceneOverride>& overrides, std::string* merged_yaml) {
  const std::string suffix = " with overrides";
  const bool named = source.size() >= suffix.size() &&
                     source.compare(source.size() - suffix.size(), suffix.size(), suffix) == 0;
  const std::string merged_source = named ? source : source + suffix;
  YAML::Node root = core_detail::load_strict_yaml(yaml_text, source);
  if (!root.IsMap()) root = YAML::Node(YAML::NodeType::Map);
  for (const SceneOverride& o : overrides) {
    const YAML::Node value = value_of(o, merged_source);
    if (o.key.empty()) {
      root[o.section] = value;  // not a section: parse_scene names it
      continue;
    }
    if (!root[o.section].IsMap()) root[o.section] = YAML::Node(YAML::NodeType::Map);
    root[o.section][o.key] = value;
  }
  YAML::Emitter out;
  out << root;
  const std::string text = std::string(out.c_str()) + "\n";
  if (merged_yaml) *merged_yaml = text;
  return parse_scene(text, merged_source);
}

}  // namespace clothloop
