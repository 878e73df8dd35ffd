// Scene files: every field optional, and every mistake named by file, line and key.
#include <gtest/gtest.h>

#include "clothloop/core/errors.h"
#include "clothloop/core/scene.h"

namespace clothloop {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    parse_scene(yaml, "scene.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, EmptyFileGivesTheDocumentedDefaults) {
  const Scene scene = parse_scene("", "empty.yaml");
  EXPECT_EQ(scene.cloth.resolution[0], 40);
  EXPECT_DOUBLE_EQ(scene.cloth.mass, 0.1);
  EXPECT_DOUBLE_EQ(scene.table.friction, 0.8);
  EXPECT_EQ(scene.sim.backend, SimBackend::bullet);
  EXPECT_FALSE(scene.planner.halt_global_flatness.has_value());
}

TEST(Scene, EmbeddedDefaultSceneParsesAndMatchesTheStructDefaults) {
  const Scene embedded = default_scene();
  const Scene defaults;
  EXPECT_EQ(embedded.cloth.resolution, defaults.cloth.resolution);
  EXPECT_DOUBLE_EQ(embedded.cloth.bend, defaults.cloth.bend);
  EXPECT_EQ(embedded.cloth.material, defaults.cloth.material);
  EXPECT_DOUBLE_EQ(embedded.cloth.fabric.stretch_stiffness, defaults.cloth.fabric.stretch_stiffness);
  EXPECT_DOUBLE_EQ(embedded.cloth.fabric.shear_stiffness, defaults.cloth.fabric.shear_stiffness);
  EXPECT_DOUBLE_EQ(embedded.cloth.fabric.bending_rigidity, defaults.cloth.fabric.bending_rigidity);
  EXPECT_DOUBLE_EQ(embedded.cloth.fabric.internal_damping, defaults.cloth.fabric.internal_damping);
  EXPECT_DOUBLE_EQ(embedded.cloth.fabric.air_drag, defaults.cloth.fabric.air_drag);
  EXPECT_DOUBLE_EQ(embedded.cloth.damping, defaults.cloth.damping);
  EXPECT_DOUBLE_EQ(embedded.sim.timestep, defaults.sim.timestep);
  EXPECT_DOUBLE_EQ(embedded.planner.force_max, defaults.planner.force_max);
  EXPECT_EQ(embedded.camera.noise, defaults.camera.noise);
  EXPECT_EQ(embedded.camera.depth_source, defaults.camera.depth_source);
}

TEST(Scene, ReadsGivenValues) {
  const Scene scene = parse_scene("cloth: {resolution: [16, 20], mass: 0.2}\ntable: {tilt_deg: 20}\n"
                                  "planner: {halt_global_flatness: 80}\n", "s.yaml");
  EXPECT_EQ(scene.cloth.resolution[1], 20);
  EXPECT_DOUBLE_EQ(scene.cloth.mass, 0.2);
  EXPECT_DOUBLE_EQ(scene.table.tilt_deg, 20);
  EXPECT_DOUBLE_EQ(scene.planner.halt_global_flatness.value(), 80);
}

TEST(Scene, MalformedYamlNamesFileAndLine) {
  const std::string e = error_of("cloth:\n  mass: [0.1\n");
  EXPECT_NE(e.find("scene.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("malformed"), std::string::npos) << e;
}

TEST(Scene, UnknownKeyIsNamedWithItsLine) {
  const std::string e = error_of("cloth:\n  mass: 0.1\n  colour: red\n");
  EXPECT_NE(e.find("scene.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("colour"), std::string::npos) << e;
  EXPECT_NE(error_of("gravity: 9.81\n").find("gravity"), std::string::npos);
}

TEST(Scene, WrongTypeIsNamed) {
  const std::string e = error_of("table:\n  friction: lots\n");
  EXPECT_NE(e.find("scene.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("friction"), std::string::npos) << e;
}

TEST(Scene, OutOfRangeValuesAreRejected) {
  EXPECT_NE(error_of("cloth: {resolution: [1, 40]}").find("resolution"), std::string::npos);
  EXPECT_NE(error_of("cloth: {mass: 0}").find("mass"), std::string::npos);
  EXPECT_NE(error_of("cloth: {mass: -1}").find("mass"), std::string::npos);
  EXPECT_NE(error_of("table: {friction: -0.1}").find("friction"), std::string::npos);
  EXPECT_NE(error_of("sim: {timestep: 0}").find("timestep"), std::string::npos);
  EXPECT_NE(error_of("sim: {timestep: -0.01}").find("timestep"), std::string::npos);
  EXPECT_NE(error_of("planner: {force_min: 5, force_max: 1}").find("force_max"), std::string::npos);
  EXPECT_NE(error_of("sim: {backend: physx}").find("backend"), std::string::npos);
  EXPECT_NE(error_of("camera: {depth_source: lidar}").find("depth_source"), std::string::npos);
  EXPECT_EQ(parse_scene("camera: {depth_source: points}", "s.yaml").camera.depth_source, DepthSource::points);
}

TEST(SceneOverrides, SetKeysAndMeetTheFilesOwnChecks) {
  const std::string file = "planner: {max_iterations: 40, pull_sizing: strength}\ncloth: {mass: 0.2}\n";
  std::string merged;
  const Scene scene = parse_scene_with_overrides(
      file, "s.yaml", {parse_scene_override("planner.pull_sizing=slack", "--set"), {"planner", "pull_max", "0.09"},
                       {"camera", "width", "320"}},
      &merged);
  EXPECT_EQ(scene.planner.pull_sizing, PullSizing::slack);
  EXPECT_DOUBLE_EQ(scene.planner.pull_max, 0.09);
  EXPECT_EQ(scene.planner.max_iterations, 40);  // the file's other keys stay
  EXPECT_DOUBLE_EQ(scene.cloth.mass, 0.2);
  EXPECT_EQ(scene.camera.width, 320);  // a section the file lacks
  EXPECT_EQ(scene.source, "s.yaml with overrides");
  EXPECT_EQ(parse_scene(merged, "again").planner.pull_sizing, PullSizing::slack);

  auto error = [&](const SceneOverride& o) {
    try {
      parse_scene_with_overrides(file, "s.yaml", {o});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error({"planner", "pull_sizing", "sideways"}).find("pull_sizing"), std::string::npos);
  EXPECT_NE(error({"planner", "max_iteration", "3"}).find("max_iteration"), std::string::npos);
  EXPECT_NE(error({"planner", "max_iterations", "[1, 2"}).find("planner.max_iterations"), std::string::npos);
  EXPECT_NE(error({"planner", "lookahead_distances", "[&a 1, *a]"}).find("anchors"), std::string::npos);
  EXPECT_NE(error({"planner", "max_iterations", "-3"}).find("s.yaml with overrides"), std::string::npos);
}

TEST(SceneOverrides, AssignmentsAreSectionDotKeyEqualsValue) {
  const SceneOverride o = parse_scene_override("planner.pull_max=0.1=x", "--set");
  EXPECT_EQ(o.section, "planner");
  EXPECT_EQ(o.key, "pull_max");
  EXPECT_EQ(o.value_yaml, "0.1=x");  // the first '=' splits
  for (const char* bad : {"planner", "planner.pull_max", ".pull_max=1", "planner.=1", "pull_max=0.1"})
    EXPECT_THROW(parse_scene_override(bad, "--set"), InputError) << bad;
}

TEST(SceneChoices, OneNameTablePerChoiceForYamlAndCommandLine) {
  // Every name reads back as its value, and the YAML reads the same names.
  for (const char* name : {"geometry", "clustering", "random", "corner"}) {
    const auto method = choice_named<PlannerMethod>(name);
    ASSERT_TRUE(method) << name;
    EXPECT_EQ(name_of(*method), name);
    EXPECT_EQ(parse_scene(std::string("planner: {method: ") + name + "}", "s.yaml").planner.method, *method);
  }
  EXPECT_EQ(parse_scene("planner: {mode: force}", "s.yaml").planner.mode, PullMode::force);
  EXPECT_EQ(parse_scene("camera: {noise: kinect}", "s.yaml").camera.noise, SensorNoise::kinect);
  EXPECT_FALSE(choice_named<PullMode>("Drag"));  // names are exact
  EXPECT_EQ(choice_names<PlannerMethod>(), "geometry, clustering, random, corner or lookahead");
  // A wrong name: the key, its line and the names allowed (YAML), or where it came from (CLI).
  const std::string e = error_of("planner:\n  method: magic\n");
  EXPECT_NE(e.find("scene.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("'method' must be geometry, clustering, random, corner or lookahead"), std::string::npos) << e;
  try {
    parse_choice<SensorNoise>("kinnect", "--noise");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()), "--noise: must be none or kinect, not 'kinnect'");
  }
}

}  // namespace
}  // namespace clothloop

namespace clothloop {
namespace {

TEST(SceneFabric, PresetSetsTheMaterialAndKeysOverrideIt) {
  const Scene denim = parse_scene("cloth: {material: denim}\n", "s.yaml");
  EXPECT_DOUBLE_EQ(denim.cloth.fabric.bending_rigidity, find_fabric_preset("denim")->material.bending_rigidity);
  EXPECT_GT(denim.cloth.fabric.bending_rigidity, Scene().cloth.fabric.bending_rigidity);
  const Scene custom = parse_scene("cloth: {material: silk, bending_rigidity: 2.0e-6}\n", "s.yaml");
  EXPECT_DOUBLE_EQ(custom.cloth.fabric.bending_rigidity, 2e-6);
  EXPECT_DOUBLE_EQ(custom.cloth.fabric.stretch_stiffness, find_fabric_preset("silk")->material.stretch_stiffness);
}

TEST(SceneFabric, UnknownPresetAndUnphysicalValuesAreNamed) {
  auto error_of = [](const std::string& yaml) {
    try {
      parse_scene(yaml, "s.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string preset = error_of("cloth:\n  material: tweed\n");
  EXPECT_NE(preset.find("s.yaml:2"), std::string::npos) << preset;
  EXPECT_NE(preset.find("denim"), std::string::npos) << preset;  // lists the presets
  EXPECT_NE(error_of("cloth: {bending_rigidity: -1}\n").find("bending_rigidity"), std::string::npos);
  EXPECT_NE(error_of("cloth: {shear_stiffness: 5000, stretch_stiffness: 100}\n").find("shear_stiffness"), std::string::npos);
  EXPECT_NE(error_of("cloth: {air_drag: .nan}\n").find("air_drag"), std::string::npos);
}

}  // namespace
}  // namespace clothloop
