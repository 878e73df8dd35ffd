// The benchmark's measures (paper §4.3, Tables 1–2) and its output files.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/pull_outcome.h"

namespace clothloop::app {

/// One finished episode of the benchmark, read back from its log.
struct BenchmarkEpisode {
  std::string method, experiment;
  std::vector<double> global, local, coverage;  ///< normalised (%) per iteration; NaN = none
  std::vector<double> wall_per_iteration_s;
  /// Physical validity of the simulated states the episode saw (each before its pull, and the
  /// last): most intersecting triangle pairs, largest |structural link strain| (relative).
  int most_intersecting_pairs = 0;
  double largest_strain = 0;
  PullTally pulls;  ///< the episode's pulls by effect on normalised global flatness
};

/// The "pulls by effect" table (issue 15): per method, how many pulls improved normalised
/// global flatness, were wasted (|Δ| < 1 point), set it back or were harmful (Δ < −5 points),
/// and the median grasp error of the drags.
std::vector<std::vector<std::string>> pull_effect_rows(const std::vector<BenchmarkEpisode>& episodes,
                                                       const std::vector<std::string>& methods);
extern const std::vector<std::string> kPullEffectHeader;

/// Mean and sample standard deviation (NaN for too few values).
double mean(const std::vector<double>& values);
double sample_sd(const std::vector<double>& values);
/// `v` with `digits` decimals, "–" when not finite.
std::string number(double v, int digits = 2);
/// A table as `stem`.csv and `stem`.md (written atomically): header, then rows of cells.
void write_table(const std::filesystem::path& stem, const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows);

BenchmarkEpisode read_benchmark_episode(const std::string& method, const std::string& experiment,
                                        const std::filesystem::path& episode_dir);

/// Reached number of iterations: the first iteration whose value is ≥ `level` %; nothing
/// if never (censored: reported as the episode's length with a "+").
std::optional<int> rni(const std::vector<double>& values, double level = 50.0);

/// Stability (Table 2): standard deviation of the per-iteration differences of the values.
double stability(const std::vector<double>& values);

double highest(const std::vector<double>& values);

/// Writes table1 (RNI), table2 (stability), highest (CSV and Markdown), one Figure-6-style
/// plot per experiment, and report.md beside the paper's figures, into `out_dir`.
void write_benchmark_outputs(const std::filesystem::path& out_dir, const std::vector<BenchmarkEpisode>& episodes,
                             const std::vector<std::string>& methods, double wall_s);

}  // namespace clothloop::app
