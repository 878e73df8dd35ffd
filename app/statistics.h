// Statistics for the benchmark (docs/benchmark.md "Statistics"): RNI is a time to event with
// censoring (an episode that never reaches 50 % within max_iterations is censored there), so it
// is summarised by a Kaplan–Meier curve, its median and its restricted mean, and methods run on
// the same configurations are compared pairwise. Plain C++, no dependencies; every random
// choice comes from a seeded std::mt19937_64 (fully specified by the standard), so results are
// bit-identical across runs and platforms.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace clothloop::app {

/// One time-to-event observation: `time` in iterations; `event` false = censored at `time`
/// (still not at the level when the episode ended).
struct Observation {
  double time = 0;
  bool event = true;
};

/// One step of the Kaplan–Meier estimate, at a time where at least one event happened.
struct SurvivalStep {
  double time = 0;     ///< iterations
  int at_risk = 0;     ///< episodes not yet at the level and not censored before `time`
  int events = 0;      ///< episodes reaching the level at `time`
  double survival = 1; ///< S(time): fraction still below the level just after `time`
  double se = 0;       ///< Greenwood standard error of S(time)
};

/// Kaplan–Meier estimate S(t) = Π_{t_i ≤ t} (1 − d_i / n_i), with Greenwood's variance
/// Var S = S² Σ d_i / (n_i (n_i − d_i)). Censorings tied with events count as after them.
std::vector<SurvivalStep> kaplan_meier(const std::vector<Observation>& observations);

/// S(t) of a Kaplan–Meier estimate (1 before the first step).
double survival_at(const std::vector<SurvivalStep>& km, double t);

/// The median time: the first step time with S ≤ 0.5; nothing when S stays above 0.5.
std::optional<double> km_median(const std::vector<SurvivalStep>& km);

/// Restricted mean ∫_0^tau S(t) dt: the mean time to the event when times beyond `tau` count
/// as `tau`. With every censoring at tau (episodes end at max_iterations) it equals the mean of
/// min(time, tau).
double restricted_mean(const std::vector<SurvivalStep>& km, double tau);

/// A two-sided interval; `high` is +infinity when it is unbounded (a median not reached).
struct Interval {
  double low = 0, high = 0;
};

/// Percentile bootstrap: `statistic` of `resamples` resamples (with replacement) of the indices
/// 0..n−1, seeded with `seed`; the (1 − level)/2 and (1 + level)/2 quantiles. A statistic may
/// return +infinity (e.g. an unreached median); quantiles are taken over the ordered values.
Interval bootstrap_interval(std::size_t n, const std::function<double(const std::vector<std::size_t>&)>& statistic,
                            int resamples = 2000, double level = 0.95, std::uint64_t seed = 1);

/// The median of a sample of observations (Kaplan–Meier), +infinity when not reached.
double median_time(const std::vector<Observation>& observations);

/// Exact two-sided sign test p-value for `positive` against `negative` differences (ties left
/// out): P(|X − m/2| ≥ |positive − m/2|), X ~ Binomial(m = positive + negative, 1/2).
double sign_test_p(int positive, int negative);

}  // namespace clothloop::app
