#include "app/calibration_io.h"

#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "app/depth_camera.h"
#include "app/scene_camera.h"
#include "app/scene_perception.h"
#include "clothloop/core/errors.h"
#include "clothloop/perception/perceive.h"
#include "clothloop/sim/simulator.h"
#include "default_calibration_json.h"  // generated: kDefaultCalibrationJson

namespace clothloop::app {
namespace {

/// The indexes of one state, measured exactly as an episode measures them (the scene's sensor
/// noise, table plane and parameter set, via scene_perception_options and DepthCamera::sense),
/// so the calibrated ranges normalise the episodes' readings (paper §4.2).
Flatness measure(const Scene& scene, const ClothState& state, DepthCamera& depth_camera, std::uint64_t noise_seed) {
  const PerceptionOptions options = scene_perception_options(scene, WrinkleMethod::geometry);
  return perceive(depth_camera.sense(state.mesh, noise_seed), depth_camera.camera(), options).flatness;
}

/// Of two readings of one index, the one farther from the flat cloth's reading `flat`.
double more_crumpled(double flat, double a, double b) { return std::abs(b - flat) > std::abs(a - flat) ? b : a; }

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
  // Noise seeds apart from the episodes' (scene seed × 7919 + iteration), so a calibration does
  // not read the very noise pattern of an episode's first image.
  const std::uint64_t noise_seed = scene.sim.seed * 104729u + 1u;
  const Flatness flat = measure(scene, sim->state(), depth_camera, noise_seed);
  spdlog::info("flat cloth: global {:.4f}, local {:.1f}, coverage {:.4f}", flat.global.raw, flat.local->raw,
               flat.coverage.raw);
  // Each index's most crumpled reading over the states after each drop, not only after the
  // last: one drop can land the cloth nearly flat again, whatever came before it. Starting
  // from the flat readings, no drops leave an empty range, which calibration_from refuses.
  Flatness crumpled = flat;
  int drop = 0;
  crumple(*sim, scene, drops, scene.sim.seed, {}, [&](const ClothSimulator& s) {
    ++drop;
    const Flatness f = measure(scene, s.state(), depth_camera, noise_seed + std::uint64_t(drop));
    spdlog::info("after grasp-and-drop {}: global {:.4f}, local {:.1f}, coverage {:.4f}", drop, f.global.raw,
                 f.local->raw, f.coverage.raw);
    crumpled.global.raw = more_crumpled(flat.global.raw, crumpled.global.raw, f.global.raw);
    crumpled.local->raw = more_crumpled(flat.local->raw, crumpled.local->raw, f.local->raw);
    crumpled.coverage.raw = more_crumpled(flat.coverage.raw, crumpled.coverage.raw, f.coverage.raw);
  });
  spdlog::info("most crumpled over {} grasp-and-drops: global {:.4f}, local {:.1f}, coverage {:.4f}", drops,
               crumpled.global.raw, crumpled.local->raw, crumpled.coverage.raw);
  return calibration_from(flat, crumpled, scene.cloth.size[0] * scene.cloth.size[1]);
}

Calibration calibration_from(const Flatness& flat, const Flatness& crumpled, double flat_area_m2) {
  // A crumple that reads like the flat cloth (too few drops, or a camera that misses the
  // cloth) gives a range of zero width: refuse it here rather than write a file that every
  // later read refuses (read_calibration).
  const auto check = [](const char* index, double flat_value, double crumpled_value) {
    if (flat_value == crumpled_value)
      throw InputError(fmt::format("calibrate: the crumpled cloth reads the same {} as the flat one ({:.6g}), so "
                                   "its calibration range would be empty; crumple more (--drops) or check that the "
                                   "camera sees the cloth",
                                   index, flat_value));
  };
  check("global flatness", flat.global.raw, crumpled.global.raw);
  if (flat.local && crumpled.local) check("local flatness", flat.local->raw, crumpled.local->raw);
  check("coverage", flat.coverage.raw, crumpled.coverage.raw);
  Calibration c;
  c.global = CalibrationRange{flat.global.raw, crumpled.global.raw};
  if (flat.local && crumpled.local) c.local = CalibrationRange{flat.local->raw, crumpled.local->raw};
  c.coverage = CalibrationRange{flat.coverage.raw, crumpled.coverage.raw};
  c.flat_area_m2 = flat_area_m2;
  return c;
}

}  // namespace clothloop::app
