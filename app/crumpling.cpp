#include "app/crumpling.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "app/depth_camera.h"
#include "app/episode.h"
#include "app/scene_camera.h"
#include "app/scene_perception.h"
#include "app/seed_mixing.h"
#include "clothloop/core/errors.h"
#include "clothloop/perception/perception_json.h"
#include "clothloop/sim/simulator.h"

namespace clothloop::app {

std::uint64_t extra_drop_seed(std::uint64_t seed, int drop) {
  return splitmix64(seed ^ splitmix64(std::uint64_t(drop)));
}

CrumpleResult crumple_state(const Scene& scene, int drops, std::uint64_t seed, std::optional<double> until_flatness,
                            int max_drops, const Calibration& calibration) {
  if (until_flatness && !calibration.global)
    throw InputError("--until-flatness: the scene has no calibration with a global flatness range "
                     "(run `clothloop calibrate` or pass --calibration)");
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  // How each drop's settling ended, at debug level (as `clothloop crumple -v` always showed).
  const auto drop = [&](int count, std::uint64_t drop_seed) {
    for (const SettleResult& r : crumple(*sim, scene, count, drop_seed))
      spdlog::debug("drop: {} after {:.2f} s (largest speed {:.4f} m/s)", r.settled ? "settled" : "not settled",
                    r.duration_s, r.max_speed);
  };
  drop(drops, seed);
  CrumpleResult result;
  result.drops = drops;
  result.until_flatness = until_flatness;
  if (calibration.global) {
    // Exactly the episode's first observation: its camera, noise seed, perception and
    // calibration (episode.h), so the reading is the one the episode's log will start from.
    DepthCamera depth_camera(scene, scene_camera(scene));
    const PerceptionOptions options = scene_perception_options(scene, WrinkleMethod::geometry, calibration);
    const auto first_image = [&] {
      double render_s = 0;
      return observe(sim->state(), depth_camera, options, sensor_noise_seed(scene.sim.seed, 0), render_s)
          .perception.flatness;
    };
    result.first_image = first_image();
    const auto too_flat = [&] { return until_flatness && *result.first_image->global.normalised > *until_flatness; };
    while (too_flat() && result.drops < max_drops) {
      ++result.drops;
      drop(1, extra_drop_seed(seed, result.drops - drops));
      result.first_image = first_image();
      spdlog::debug("extra drop {}: normalised global flatness {:.1f} %", result.drops,
                    *result.first_image->global.normalised);
    }
    result.reached = !too_flat();
    if (!result.reached)
      spdlog::warn("crumple (seed {}): still {:.1f} % normalised global flatness after {} drops (target {:.1f} %)",
                   seed, *result.first_image->global.normalised, result.drops, *until_flatness);
  }
  result.state = sim->state();
  result.sim_time_s = sim->time();
  return result;
}

nlohmann::json crumple_report_json(const CrumpleResult& result, std::uint64_t seed) {
  return {{"seed", seed},
          {"drops", result.drops},
          {"sim_time_s", result.sim_time_s},
          {"first_image", result.first_image ? flatness_json(*result.first_image) : nlohmann::json()},
          {"until_flatness", result.until_flatness ? nlohmann::json(*result.until_flatness) : nlohmann::json()},
          {"reached", result.reached}};
}

}  // namespace clothloop::app
