// Plots through gnuplot (PNG), written atomically.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "app/episode_log.h"

namespace clothloop::app {

/// One line of a plot: y values per iteration (NaN = no value).
struct PlotSeries {
  std::string title;
  std::vector<double> values;
  bool dashed = false;
};

/// Line plot of `series` against the iteration number. Throws std::runtime_error if gnuplot fails.
void write_line_plot(const std::filesystem::path& path, const std::string& title, const std::string& y_label,
                     const std::vector<PlotSeries>& series);

/// Figure-6-style plot of an episode log: normalised global and local flatness and coverage
/// (raw values when the scene is not calibrated).
void write_flatness_plot(const std::filesystem::path& path, const std::vector<EpisodeRecord>& log,
                         const std::string& title);

/// The flatness indexes of paper §4.2 plus coverage.
enum class FlatnessIndex { global, local, coverage };

/// Values of one flatness index over a log; `normalised` picks the normalised value (NaN where
/// there is none).
std::vector<double> flatness_series(const std::vector<EpisodeRecord>& log, FlatnessIndex index, bool normalised);

}  // namespace clothloop::app
