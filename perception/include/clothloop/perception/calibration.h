// Calibration of the flatness indexes (paper §4.2): the value of each index for the flat
// cloth and after 20 grasp-and-drops, stored as JSON beside the scene.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace clothloop {

/// The calibrated range of one index. `min` is the value of the flat cloth (100 % flat), `max`
/// the value of the crumpled cloth (0 %). For coverage the flat value is the larger one
/// (min = 1.0 > max): normalise() handles both orders.
struct CalibrationRange {
  double min = 0.0;
  double max = 1.0;
};

/// Ranges per index; an absent range leaves that index un-normalised (null in JSON).
struct Calibration {
  std::optional<CalibrationRange> global;    ///< entropy (nats)
  std::optional<CalibrationRange> local;     ///< sum of geometry-wrinkle scores (mm·px)
  std::optional<CalibrationRange> coverage;  ///< ratio
  std::optional<double> flat_area_m2;        ///< area of the flat cloth (m²), for coverage
};

/// Normalised flatness 100 % × (max − value)/(max − min), clamped to [0, 100]. A degenerate
/// range (max == min, which read_calibration rejects) gives 100 for value == min, else 0.
double normalise(double value, double min, double max);

/// Reads calibration JSON:
/// {"global": {"min": 0.0, "max": 3.0}, "local": {...}, "coverage": {...}, "flat_area_m2": 0.25}
/// (every key optional, a range may be null). Throws InputError naming the file and the field.
Calibration read_calibration(const std::filesystem::path& path);

/// The same from JSON text; `source` names it in error messages.
Calibration parse_calibration(const std::string& text, const std::string& source);

/// Writes calibration JSON atomically.
void write_calibration(const std::filesystem::path& path, const Calibration& calibration);

}  // namespace clothloop
