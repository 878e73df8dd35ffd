// Crumpled initial states for episodes: grasp-and-drop (paper §4.1, sim/simulator.h crumple),
// optionally continued until the episode's own first image reads crumpled enough.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>

#include "clothloop/core/scene.h"
#include "clothloop/perception/calibration.h"
#include "clothloop/perception/wrinkle.h"
#include "clothloop/sim/cloth_state.h"

namespace clothloop::app {

/// A crumpled state and how it was made.
struct CrumpleResult {
  ClothState state;
  int drops = 0;                         ///< grasp-and-drops made in all
  double sim_time_s = 0;                 ///< simulated time of the whole crumple (s)
  std::optional<Flatness> first_image;   ///< what an episode's first image of the state reads (if measured)
  std::optional<double> until_flatness;  ///< the target given (normalised global flatness, %)
  bool reached = true;                   ///< the first image reads at most until_flatness
};

/// The seed of grasp-and-drop `drop` (1, 2, …) beyond the requested ones: the crumple's seed
/// mixed with the drop's number, so extra drops are fixed by the seed alone.
std::uint64_t extra_drop_seed(std::uint64_t seed, int drop);

/// Crumples the scene's flat cloth with `drops` grasp-and-drops driven by `seed`. With
/// `until_flatness`, keeps dropping (one drop at a time, extra_drop_seed) while the first image
/// an episode of `scene` would take of the cloth (its sensor noise, perception and
/// `calibration`) reads normalised global flatness above it, up to `max_drops` in all.
/// With a calibration that has a global range, first_image is measured in any case.
/// InputError if until_flatness is given and the calibration has no global range.
CrumpleResult crumple_state(const Scene& scene, int drops, std::uint64_t seed, std::optional<double> until_flatness,
                            int max_drops, const Calibration& calibration);

/// {"seed", "drops", "sim_time_s", "first_image": flatness | null, "until_flatness": % | null,
///  "reached"}.
nlohmann::json crumple_report_json(const CrumpleResult& result, std::uint64_t seed);

}  // namespace clothloop::app
