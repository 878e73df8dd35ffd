#include "clothloop/core/scene.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <type_traits>

#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "default_scene_yaml.h"  // generated: kDefaultSceneYaml
#include "strict_yaml.h"

namespace clothloop {
namespace {

/// One name table per choice: the only place its names are spelled.
template <typename Choice>
struct NameTable;
template <>
struct NameTable<SensorNoise> {
  static constexpr std::pair<SensorNoise, const char*> entries[] = {{SensorNoise::none, "none"},
                                                                    {SensorNoise::kinect, "kinect"}};
};
template <>
struct NameTable<DepthSource> {
  static constexpr std::pair<DepthSource, const char*> entries[] = {{DepthSource::mesh, "mesh"},
                                                                    {DepthSource::points, "points"}};
};
template <>
struct NameTable<PlannerMethod> {
  static constexpr std::pair<PlannerMethod, const char*> entries[] = {{PlannerMethod::geometry, "geometry"},
                                                                      {PlannerMethod::clustering, "clustering"},
                                                                      {PlannerMethod::random, "random"},
                                                                      {PlannerMethod::corner, "corner"},
                                                                      {PlannerMethod::lookahead, "lookahead"}};
};
template <>
struct NameTable<PullMode> {
  static constexpr std::pair<PullMode, const char*> entries[] = {{PullMode::drag, "drag"}, {PullMode::force, "force"}};
};

template <>
struct NameTable<PullSizing> {
  static constexpr std::pair<PullSizing, const char*> entries[] = {{PullSizing::strength, "strength"},
                                                                   {PullSizing::slack, "slack"}};
};
template <>
struct NameTable<SimBackend> {
  static constexpr std::pair<SimBackend, const char*> entries[] = {{SimBackend::bullet, "bullet"},
                                                                   {SimBackend::massspring, "massspring"}};
};
template <>
struct NameTable<TableContact> {
  static constexpr std::pair<TableContact, const char*> entries[] = {{TableContact::coulomb, "coulomb"},
                                                                     {TableContact::bullet, "bullet"}};
};
template <>
struct NameTable<SettleRule> {
  static constexpr std::pair<SettleRule, const char*> entries[] = {{SettleRule::means, "means"},
                                                                   {SettleRule::pairs, "pairs"}};
};
template <>
struct NameTable<MassSpringIntegrator> {
  static constexpr std::pair<MassSpringIntegrator, const char*> entries[] = {
      {MassSpringIntegrator::implicit_euler, "implicit"}, {MassSpringIntegrator::symplectic_euler, "explicit"}};
};

template <typename Choice>
std::string_view table_name(Choice value) {
  for (const auto& [v, name] : NameTable<Choice>::entries)
    if (v == value) return name;
  return "?";
}

/// Reads one YAML mapping, remembering which keys were used so unknown ones are reported.
class Section {
 public:
  Section(const std::string& source, const YAML::Node& node, std::string name)
      : source_(source), node_(node), name_(std::move(name)) {
    if (node_ && !node_.IsMap()) fail(node_, "must be a mapping");
  }

  template <typename T>
  void read(const char* key, T& value) {
    used_.insert(key);
    if (!node_) return;
    const YAML::Node child = node_[key];
    if (!child || child.IsNull()) return;
    try {
      value = child.as<T>();
    } catch (const YAML::Exception&) {
      fail(child, std::string("'") + key + "' has the wrong type");
    }
    if (!finite(value)) fail(child, std::string("'") + key + "' must be finite (not .nan or .inf)");
  }

  template <typename T>
  void read(const char* key, std::optional<T>& value) {
    used_.insert(key);
    if (!node_) return;
    const YAML::Node child = node_[key];
    if (!child || child.IsNull()) {
      value.reset();
      return;
    }
    T v{};
    read(key, v);
    value = v;
  }

  /// A choice by its name (NameTable); an unknown name fails at once, naming the key, its
  /// line and the names allowed.
  template <typename Choice>
  void read_choice(const char* key, Choice& value) {
    std::string text(name_of(value));
    read(key, text);
    const std::optional<Choice> parsed = choice_named<Choice>(text);
    check(key, parsed.has_value(), "must be " + choice_names<Choice>());
    value = *parsed;
  }

  void mark_known(const char* key) { used_.insert(key); }

  /// Fails if `ok` is false, naming the key and its line.
  void check(const char* key, bool ok, const std::string& rule) const {
    if (ok) return;
    const YAML::Node child = node_ ? node_[key] : YAML::Node();
    fail(child ? child : node_, std::string("'") + key + "' " + rule);
  }

  void reject_unknown_keys() const {
    if (!node_) return;
    for (const auto& entry : node_) {
      const std::string key = core_detail::key_of(entry.first, source_);
      if (!used_.count(key)) fail(entry.first, "unknown key '" + key + "'");
    }
  }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& what) const {
    const int line = at ? at.Mark().line + 1 : 0;
    throw InputError(source_ + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " +
                     name_ + ": " + what);
  }

 private:
  // Every number the scene holds must be finite, whatever range its key allows.
  template <typename T>
  static bool finite(const T& value) {
    if constexpr (std::is_floating_point_v<T>) return std::isfinite(value);
    else if constexpr (std::is_same_v<T, std::array<double, 2>>) return std::isfinite(value[0]) && std::isfinite(value[1]);
    else if constexpr (std::is_same_v<T, std::vector<double>>)
      return std::all_of(value.begin(), value.end(), [](double x) { return std::isfinite(x); });
    else return true;
  }

  const std::string& source_;
  YAML::Node node_;
  std::string name_;
  std::set<std::string> used_;
};

bool positive(double x) { return std::isfinite(x) && x > 0; }
bool in_unit(double x) { return std::isfinite(x) && x >= 0 && x <= 1; }
bool non_negative(double x) { return std::isfinite(x) && x >= 0; }
bool in_range(double x, double low, double high) { return std::isfinite(x) && x >= low && x <= high; }

/// cloth.material first (it sets every fabric value), then the keys that override it.
void read_fabric(Section& s, ClothParams& p) {
  s.read("material", p.material);
  const FabricPreset* preset = find_fabric_preset(p.material);
  s.check("material", preset != nullptr, "must be one of " + fabric_preset_names());
  p.fabric = preset->material;
  FabricMaterial& f = p.fabric;
  s.read("stretch_stiffness", f.stretch_stiffness);
  s.read("shear_stiffness", f.shear_stiffness);
  s.read("bending_rigidity", f.bending_rigidity);
  s.read("internal_damping", f.internal_damping);
  s.read("air_drag", f.air_drag);
}

void check_fabric(const Section& s, const FabricMaterial& f) {
  s.check("stretch_stiffness", positive(f.stretch_stiffness) && f.stretch_stiffness <= 1e7,
          "must be in (0, 1e7] N/m");
  s.check("shear_stiffness", non_negative(f.shear_stiffness) && f.shear_stiffness < f.stretch_stiffness,
          "must be in [0, stretch_stiffness) N/m");
  s.check("bending_rigidity", non_negative(f.bending_rigidity) && f.bending_rigidity <= 0.1,
          "must be in [0, 0.1] N·m");
  s.check("internal_damping", non_negative(f.internal_damping) && f.internal_damping <= 10,
          "must be in [0, 10] s");
  s.check("air_drag", non_negative(f.air_drag) && f.air_drag <= 10, "must be in [0, 10] (drag coefficient)");
}

void read_cloth(Section s, ClothParams& p) {
  s.read("size", p.size);
  s.read("resolution", p.resolution);
  s.read("mass", p.mass);
  s.read("thickness", p.thickness);
  read_fabric(s, p);
  s.read("stretch", p.stretch);
  s.read("shear", p.shear);
  s.read("bend", p.bend);
  s.read("damping", p.damping);
  s.read("friction", p.friction);
  s.read("self_collision", p.self_collision);
  s.read("crossing_guard", p.crossing_guard);
  s.reject_unknown_keys();
  // Physical bounds, so an absurd cloth is refused here rather than found as a blow-up.
  s.check("size", in_range(p.size[0], 0.01, 10) && in_range(p.size[1], 0.01, 10),
          "must be two lengths in [0.01, 10] m");
  s.check("resolution", p.resolution[0] >= 2 && p.resolution[1] >= 2 && p.resolution[0] <= 400 &&
                            p.resolution[1] <= 400, "must be two node counts in [2, 400]");
  s.check("mass", in_range(p.mass, 0.001, 100), "must be in [0.001, 100] kg");
  s.check("thickness", positive(p.thickness) && p.thickness <= 0.05, "must be in (0, 0.05] m");
  check_fabric(s, p.fabric);
  s.check("stretch", !p.stretch || (positive(*p.stretch) && *p.stretch <= 1), "must be in (0, 1]");
  s.check("shear", !p.shear || in_unit(*p.shear), "must be in [0, 1]");
  s.check("bend", in_unit(p.bend), "must be in [0, 1]");
  s.check("damping", non_negative(p.damping) && p.damping <= 100, "must be in [0, 100] 1/s");
  s.check("friction", non_negative(p.friction) && p.friction <= 10, "must be in [0, 10]");
}

void read_table(Section s, TableParams& p) {
  s.read("size", p.size);
  s.read("friction", p.friction);
  s.read("tilt_deg", p.tilt_deg);
  s.reject_unknown_keys();
  s.check("size", in_range(p.size[0], 0.05, 100) && in_range(p.size[1], 0.05, 100),
          "must be two lengths in [0.05, 100] m");
  s.check("friction", non_negative(p.friction) && p.friction <= 10, "must be in [0, 10]");
  s.check("tilt_deg", std::isfinite(p.tilt_deg) && std::abs(p.tilt_deg) <= 60, "must be in [-60, 60] degrees");
}

void read_sim(Section s, SimParams& p) {
  s.read_choice("backend", p.backend);
  s.read_choice("contact", p.contact);
  s.read("timestep", p.timestep);
  s.read("solver_iterations", p.solver_iterations);
  s.read("settle_speed", p.settle_speed);
  s.read("settle_window", p.settle_window);
  s.read_choice("settle_rule", p.settle_rule);
  s.read("settle_max_time", p.settle_max_time);
  s.read("seed", p.seed);
  s.reject_unknown_keys();
  s.check("timestep", positive(p.timestep) && p.timestep <= 0.02, "must be in (0, 0.02] s");
  s.check("solver_iterations", p.solver_iterations >= 1 && p.solver_iterations <= 200, "must be in [1, 200]");
  s.check("settle_speed", positive(p.settle_speed), "must be > 0 (m/s)");
  s.check("settle_window", non_negative(p.settle_window), "must be ≥ 0 (s)");
  s.check("settle_max_time", non_negative(p.settle_max_time) && p.settle_max_time <= 600, "must be in [0, 600] s");
}

void read_massspring(Section s, MassSpringParams& p) {
  s.read("structural_stiffness", p.structural_stiffness);
  s.read("shear_stiffness", p.shear_stiffness);
  s.read("bending_stiffness", p.bending_stiffness);
  s.read("structural_limit", p.structural_limit);
  s.read("shear_limit", p.shear_limit);
  s.read("bending_limit", p.bending_limit);
  s.read("limit_iterations", p.limit_iterations);
  s.read("contact_passes", p.contact_passes);
  s.read_choice("integrator", p.integrator);
  s.read("substeps", p.substeps);
  s.read("cg_iterations", p.cg_iterations);
  s.read("cg_tolerance", p.cg_tolerance);
  s.reject_unknown_keys();
  const auto stiffness = [](double k) { return std::isfinite(k) && k >= 0 && k <= 1e6; };
  const auto optional_stiffness = [&](const std::optional<double>& k) { return !k || stiffness(*k); };
  s.check("structural_stiffness", optional_stiffness(p.structural_stiffness) &&
              (!p.structural_stiffness || *p.structural_stiffness > 0), "must be in (0, 1e6] N/m");
  s.check("shear_stiffness", optional_stiffness(p.shear_stiffness), "must be in [0, 1e6] N/m");
  s.check("bending_stiffness", optional_stiffness(p.bending_stiffness), "must be in [0, 1e6] N/m");
  const auto band = [](double limit) { return std::isfinite(limit) && limit >= 0.001 && limit <= 1; };
  s.check("structural_limit", band(p.structural_limit), "must be in [0.001, 1] (fraction of the rest length)");
  s.check("shear_limit", band(p.shear_limit), "must be in [0.001, 1] (fraction of the rest length)");
  s.check("bending_limit", band(p.bending_limit), "must be in [0.001, 1] (fraction of the rest length)");
  s.check("limit_iterations", p.limit_iterations >= 0 && p.limit_iterations <= 1000, "must be in [0, 1000]");
  s.check("contact_passes", p.contact_passes >= 1 && p.contact_passes <= 10, "must be in [1, 10]");
  s.check("substeps", p.substeps >= 0 && p.substeps <= 10000, "must be in [0, 10000] (0 = automatic)");
  s.check("cg_iterations", p.cg_iterations >= 1 && p.cg_iterations <= 10000, "must be in [1, 10000]");
  s.check("cg_tolerance", positive(p.cg_tolerance) && p.cg_tolerance < 1, "must be in (0, 1)");
}

void read_gripper(Section s, GripperParams& p) {
  s.read("radius", p.radius);
  s.read("speed", p.speed);
  s.read("force_duration", p.force_duration);
  s.read("lift_height", p.lift_height);
  s.reject_unknown_keys();
  s.check("radius", positive(p.radius) && p.radius <= 0.5, "must be in (0, 0.5] m");
  s.check("speed", positive(p.speed) && p.speed <= 10, "must be in (0, 10] m/s");
  s.check("force_duration", positive(p.force_duration) && p.force_duration <= 10, "must be in (0, 10] s");
  s.check("lift_height", non_negative(p.lift_height) && p.lift_height <= 1, "must be in [0, 1] m");
}

void read_camera(Section s, CameraParams& p) {
  s.read("distance", p.distance);
  s.read("width", p.width);
  s.read("height", p.height);
  s.read("fx", p.fx);
  s.read("fy", p.fy);
  s.read_choice("noise", p.noise);
  s.read_choice("depth_source", p.depth_source);
  s.reject_unknown_keys();
  s.check("distance", positive(p.distance) && p.distance <= 10, "must be in (0, 10] m");
  s.check("width", p.width >= 16 && p.width <= 4096, "must be in [16, 4096] px");
  s.check("height", p.height >= 16 && p.height <= 4096, "must be in [16, 4096] px");
  s.check("fx", in_range(p.fx, 1, 1e5), "must be in [1, 1e5] px");
  s.check("fy", in_range(p.fy, 1, 1e5), "must be in [1, 1e5] px");
}

void read_crumple(Section s, CrumpleParams& p) {
  s.read("drops", p.drops);
  s.read("lift_height", p.lift_height);
  s.read("lateral", p.lateral);
  s.reject_unknown_keys();
  s.check("drops", p.drops >= 0 && p.drops <= 20, "must be in [0, 20]");
  s.check("lift_height", positive(p.lift_height[0]) && p.lift_height[1] >= p.lift_height[0] &&
                             p.lift_height[1] <= 2, "must be [low, high] with 0 < low ≤ high ≤ 2 m");
  s.check("lateral", non_negative(p.lateral) && p.lateral <= 1, "must be in [0, 1] m");
}

void read_planner(Section s, PlannerParams& p) {
  s.read_choice("method", p.method);
  s.read_choice("mode", p.mode);
  s.read_choice("pull_sizing", p.pull_sizing);
  s.read("force_min", p.force_min);
  s.read("force_max", p.force_max);
  s.read("score_for_max", p.score_for_max);
  s.read("pull_min", p.pull_min);
  s.read("pull_max", p.pull_max);
  s.read("max_iterations", p.max_iterations);
  s.read("halt_global_flatness", p.halt_global_flatness);
  s.read("lookahead_candidates", p.lookahead_candidates);
  s.read("lookahead_distances", p.lookahead_distances);
  s.read("lookahead_threads", p.lookahead_threads);
  s.reject_unknown_keys();
  s.check("force_min", positive(p.force_min), "must be > 0 (N)");
  s.check("score_for_max", positive(p.score_for_max), "must be > 0");
  s.check("pull_min", positive(p.pull_min) && p.pull_min <= 1, "must be in (0, 1] m");
  s.check("pull_max", std::isfinite(p.pull_max) && p.pull_max >= p.pull_min && p.pull_max <= 1,
          "must be ≥ pull_min and ≤ 1 m");
  s.check("force_max", std::isfinite(p.force_max) && p.force_max >= p.force_min && p.force_max <= 1000,
          "must be ≥ force_min and ≤ 1000 N");
  s.check("max_iterations", p.max_iterations >= 0 && p.max_iterations <= 10000, "must be in [0, 10000]");
  s.check("halt_global_flatness", !p.halt_global_flatness ||
              (*p.halt_global_flatness >= 0 && *p.halt_global_flatness <= 100), "must be in [0, 100] %");
  s.check("lookahead_candidates", p.lookahead_candidates >= 1 && p.lookahead_candidates <= 10, "must be in [1, 10]");
  const auto& d = p.lookahead_distances;
  s.check("lookahead_distances", !d.empty() && d.size() <= 8 && std::all_of(d.begin(), d.end(), [](double f) {
            return f > 0 && f <= 4;
          }), "must be a list of 1 to 8 factors of the heuristic's drag distance, each in (0, 4]");
  s.check("lookahead_threads", p.lookahead_threads >= 1 && p.lookahead_threads <= 64, "must be in [1, 64]");
}

}  // namespace

std::string_view name_of(SensorNoise value) { return table_name(value); }
std::string_view name_of(DepthSource value) { return table_name(value); }
std::string_view name_of(PlannerMethod value) { return table_name(value); }
std::string_view name_of(PullMode value) { return table_name(value); }
std::string_view name_of(PullSizing value) { return table_name(value); }
std::string_view name_of(SimBackend value) { return table_name(value); }
std::string_view name_of(TableContact value) { return table_name(value); }
std::string_view name_of(SettleRule value) { return table_name(value); }
std::string_view name_of(MassSpringIntegrator value) { return table_name(value); }

template <typename Choice>
std::optional<Choice> choice_named(std::string_view name) {
  for (const auto& [value, n] : NameTable<Choice>::entries)
    if (name == n) return value;
  return std::nullopt;
}

template <typename Choice>
std::string choice_names() {
  const auto& entries = NameTable<Choice>::entries;
  const size_t n = std::size(entries);
  std::string text;
  for (size_t k = 0; k < n; ++k) text += (k == 0 ? "" : k + 1 == n ? " or " : ", ") + std::string(entries[k].second);
  return text;
}

template <typename Choice>
Choice parse_choice(std::string_view name, const std::string& where) {
  if (const auto value = choice_named<Choice>(name)) return *value;
  throw InputError(where + ": must be " + choice_names<Choice>() + ", not '" + std::string(name) + "'");
}

#define CLOTHLOOP_CHOICE(Choice)                                                 \
  template std::optional<Choice> choice_named<Choice>(std::string_view);         \
  template std::string choice_names<Choice>();                                   \
  template Choice parse_choice<Choice>(std::string_view, const std::string&);
CLOTHLOOP_CHOICE(SensorNoise)
CLOTHLOOP_CHOICE(DepthSource)
CLOTHLOOP_CHOICE(PlannerMethod)
CLOTHLOOP_CHOICE(PullMode)
CLOTHLOOP_CHOICE(PullSizing)
CLOTHLOOP_CHOICE(SimBackend)
CLOTHLOOP_CHOICE(TableContact)
CLOTHLOOP_CHOICE(SettleRule)
CLOTHLOOP_CHOICE(MassSpringIntegrator)
#undef CLOTHLOOP_CHOICE

Scene parse_scene(const std::string& yaml_text, const std::string& source) {
  // Duplicated keys or sections, aliases and non-scalar keys are refused here.
  const YAML::Node root = core_detail::load_strict_yaml(yaml_text, source);
  Scene scene;
  scene.source = source;
  if (root.IsNull()) return scene;
  Section top(source, root, "scene");
  auto section = [&](const char* key) {
    top.mark_known(key);
    return Section(source, root[key], key);
  };
  read_cloth(section("cloth"), scene.cloth);
  read_table(section("table"), scene.table);
  read_sim(section("sim"), scene.sim);
  read_massspring(section("massspring"), scene.massspring);
  read_gripper(section("gripper"), scene.gripper);
  read_camera(section("camera"), scene.camera);
  read_crumple(section("crumple"), scene.crumple);
  read_planner(section("planner"), scene.planner);
  top.reject_unknown_keys();
  return scene;
}

Scene load_scene(const std::filesystem::path& path) { return parse_scene(read_file(path), path.string()); }

const std::string& default_scene_yaml() {
  static const std::string text(kDefaultSceneYaml);
  return text;
}

Scene default_scene() { return parse_scene(default_scene_yaml(), "<default scene>"); }

Scene scene_or_default(const std::filesystem::path& path) {
  return path.empty() ? default_scene() : load_scene(path);
}

}  // namespace clothloop
