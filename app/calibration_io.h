// Where a scene's calibration (flatness normalisation ranges) comes from, and how it is made.
#pragma once

#include <filesystem>

#include "clothloop/core/scene.h"
#include "clothloop/perception/calibration.h"
#include "clothloop/perception/wrinkle.h"

namespace clothloop::app {

/// The calibration file beside a scene file: `<scene stem>.calibration.json`.
std::filesystem::path calibration_beside(const std::filesystem::path& scene_path);

/// The calibration to use: `explicit_path` if given; else the file beside the scene file; for
/// the embedded default scene the embedded scenes/default.calibration.json. An absent file
/// gives an empty calibration (raw values only).
Calibration calibration_for(const std::filesystem::path& scene_path, const std::filesystem::path& explicit_path);

/// Paper §4.2: min = each index on the flat cloth at rest; max = after 20 grasp-and-drops.
/// (The paper drops "the flattest region"; we drop random nodes, driven by the scene seed.)
Calibration calibrate(const Scene& scene, int drops = 20);

/// The calibration of these two readings: each index from its flat to its crumpled value.
/// InputError naming the index if the two read the same (a range of zero width).
Calibration calibration_from(const Flatness& flat, const Flatness& crumpled, double flat_area_m2);

}  // namespace clothloop::app
