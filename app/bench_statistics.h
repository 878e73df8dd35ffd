// The benchmark's statistics over many configurations (docs/benchmark.md "Statistics"): the
// Kaplan–Meier curve of RNI per method, median and restricted mean RNI with 95 % bootstrap
// intervals, stability with intervals, and the paired comparison of two methods on the same
// configurations, ending in one sentence on the paper's ranking.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "app/benchmark_tables.h"
#include "app/statistics.h"

namespace clothloop::app {

/// Per method, over its episodes in experiment order.
struct MethodStatistics {
  std::string method;
  std::vector<Observation> rni;     ///< iterations to 50 % normalised global flatness; censored = not reached
  std::vector<double> stability;    ///< Table 2's index per episode
  int reached = 0;                  ///< episodes with an event
  double median = 0;                ///< Kaplan–Meier median RNI (iterations; +inf when not reached)
  Interval median_ci;               ///< 95 % percentile bootstrap
  double restricted_mean = 0;       ///< ∫_0^tau S dt (iterations)
  Interval restricted_mean_ci;
  double stability_mean = 0;
  Interval stability_ci;
};

/// The paired comparison `a` − `b` on configurations both methods ran.
struct PairedComparison {
  std::string a, b;
  double restricted_mean_difference = 0;  ///< iterations; negative = `a` reaches 50 % sooner
  Interval restricted_mean_ci;            ///< paired bootstrap over configurations
  int a_sooner = 0, b_sooner = 0, undecided = 0;  ///< per configuration (censoring-aware, Gehan's rule)
  double sign_test_p = 1;
  double stability_difference = 0;        ///< negative = `a` steadier
  Interval stability_ci;
};

struct BenchmarkStatistics {
  double tau = 0;  ///< restriction time: the longest episode (max_iterations), iterations
  std::vector<MethodStatistics> methods;
  std::vector<PairedComparison> pairs;  ///< every method against the first, in list order
  std::string verdict;                  ///< one sentence on the paper's ranking (empty without geometry and clustering)
};

/// The statistics of complete experiments (every method ran on each), `episodes` grouped by
/// method in `methods` order, experiments in the same order within each. Deterministic: the
/// bootstrap is seeded with `seed`.
BenchmarkStatistics benchmark_statistics(const std::vector<BenchmarkEpisode>& episodes,
                                         const std::vector<std::string>& methods, int resamples = 2000,
                                         std::uint64_t seed = 1);

/// Writes statistics.csv/.md, km_rni_global.png (Figure 6 at scale: fraction of episodes at
/// 50 % against iteration, per method) and appends the statistics to report.md.
void write_benchmark_statistics(const std::filesystem::path& out_dir, const BenchmarkStatistics& statistics);

}  // namespace clothloop::app
