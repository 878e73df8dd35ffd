#include "app/calibration_io.h"

#include <spdlog/spdlog.h>

#include "app/depth_camera.h"
#include "app/scene_camera.h"
#include "clothloop/perception/flatness.h"
#include "clothloop/perception/geometry.h"
#include "clothloop/perception/height_map.h"
#include "clothloop/render/renderer.h"
#include "clothloop/sim/simulator.h"
#include "default_calibration_json.h"  // generated: kDefaultCalibrationJson

namespace clothloop::app {
namespace {

struct Indexes {
  double global, local, coverage;
};

Indexes measure(const Scene& scene, const ClothState& state, DepthCamera& depth_camera) {
  const RenderResult& view = depth_camera.observe(state.mesh);
  HeightMapOptions options;
  options.plane_source = TablePlaneSource::from_pose;
  const HeightMap map = make_height_map(view.depth, depth_camera.camera(), options);
  const double flat_area = scene.cloth.size[0] * scene.cloth.size[1];
  return {global_wrinkledness(map), analyse_geometry(map).local_wrinkledness, coverage_from_mask(map, flat_area)};
}

}  // namespace

std::filesystem::path calibration_beside(const std::filesystem::path& scene_path) {
  return scene_path.parent_path() / (scene_path.stem().string() + ".calibration.json");
}

Calibration calibration_for(const std::filesystem::path& scene_path, const std::filesystem::path& explicit_path) {
  if (!explicit_path.empty()) return read_calibration(explicit_path);
  if (!scene_path.empty()) {
    const auto beside = calibration_beside(scene_path);
    return std::filesystem::exists(beside) ? read_calibration(beside) : Calibration{};
  }
  const std::string embedded(kDefaultCalibrationJson);
  if (embedded.find('{') == std::string::npos) return {};
  return parse_calibration(embedded, "<embedded scenes/default.calibration.json>");
}

Calibration calibrate(const Scene& scene, int drops) {
  DepthCamera depth_camera(scene, scene_camera(scene));
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  const Indexes flat = measure(scene, sim->state(), depth_camera);
  spdlog::info("flat cloth: global {:.4f}, local {:.1f}, coverage {:.4f}", flat.global, flat.local, flat.coverage);
  crumple(*sim, scene, drops, scene.sim.seed);
  const Indexes crumpled = measure(scene, sim->state(), depth_camera);
  spdlog::info("after {} grasp-and-drops: global {:.4f}, local {:.1f}, coverage {:.4f}", drops, crumpled.global,
               crumpled.local, crumpled.coverage);
  Calibration c;
  c.global = CalibrationRange{flat.global, crumpled.global};
  c.local = CalibrationRange{flat.local, crumpled.local};
  c.coverage = CalibrationRange{flat.coverage, crumpled.coverage};
  c.flat_area_m2 = scene.cloth.size[0] * scene.cloth.size[1];
  return c;
}

}  // namespace clothloop::app
