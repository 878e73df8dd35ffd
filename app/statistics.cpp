#include "app/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace clothloop::app {

std::vector<SurvivalStep> kaplan_meier(const std::vector<Observation>& observations) {
  std::vector<Observation> sorted = observations;
  // By time; at a tie, events before censorings (the usual convention: a censored episode was
  // still at risk at that time).
  std::sort(sorted.begin(), sorted.end(), [](const Observation& a, const Observation& b) {
    return a.time < b.time || (a.time == b.time && a.event && !b.event);
  });
  std::vector<SurvivalStep> steps;
  double s = 1, greenwood = 0;
  std::size_t i = 0;
  while (i < sorted.size()) {
    const double t = sorted[i].time;
    const int at_risk = int(sorted.size() - i);
    int events = 0;
    while (i < sorted.size() && sorted[i].time == t) events += sorted[i++].event ? 1 : 0;
    if (events == 0) continue;
    s *= 1.0 - double(events) / at_risk;
    // Greenwood's sum is undefined once every episode at risk had the event (S = 0 then).
    if (at_risk > events) greenwood += double(events) / (double(at_risk) * (at_risk - events));
    steps.push_back({t, at_risk, events, s, s * std::sqrt(greenwood)});
  }
  return steps;
}

double survival_at(const std::vector<SurvivalStep>& km, double t) {
  double s = 1;
  for (const auto& step : km)
    if (step.time <= t) s = step.survival;
  return s;
}

std::optional<double> km_median(const std::vector<SurvivalStep>& km) {
  for (const auto& step : km)
    if (step.survival <= 0.5) return step.time;
  return std::nullopt;
}

double restricted_mean(const std::vector<SurvivalStep>& km, double tau) {
  double area = 0, s = 1, from = 0;
  for (const auto& step : km) {
    if (step.time >= tau) break;
    area += s * (step.time - from);
    s = step.survival, from = step.time;
  }
  return area + s * (tau - from);
}

Interval bootstrap_interval(std::size_t n, const std::function<double(const std::vector<std::size_t>&)>& statistic,
                            int resamples, double level, std::uint64_t seed) {
  if (n == 0 || resamples < 1) return {NAN, NAN};
  std::mt19937_64 rng(seed);
  std::vector<double> values;
  std::vector<std::size_t> sample(n);
  for (int b = 0; b < resamples; ++b) {
    // rng() % n, not std::uniform_int_distribution (implementation-defined): the same draws on
    // every platform; the modulo bias is below 2^-40 for any suite size.
    for (auto& k : sample) k = std::size_t(rng() % n);
    values.push_back(statistic(sample));
  }
  std::sort(values.begin(), values.end());
  auto quantile = [&](double q) {
    const double position = q * double(values.size() - 1);
    const auto k = std::size_t(std::floor(position));
    if (k + 1 >= values.size()) return values.back();
    const double fraction = position - double(k);
    if (fraction == 0) return values[k];
    if (!std::isfinite(values[k + 1])) return values[k + 1];  // never interpolate towards infinity
    return values[k] + fraction * (values[k + 1] - values[k]);
  };
  return {quantile((1 - level) / 2), quantile((1 + level) / 2)};
}

double median_time(const std::vector<Observation>& observations) {
  const auto m = km_median(kaplan_meier(observations));
  return m ? *m : std::numeric_limits<double>::infinity();
}

double sign_test_p(int positive, int negative) {
  const int m = positive + negative;
  if (m == 0) return 1.0;
  const double centre = m / 2.0, distance = std::abs(positive - centre);
  // Sum the binomial probabilities in log space (exact enough for any suite size).
  double p = 0;
  for (int k = 0; k <= m; ++k)
    if (std::abs(k - centre) >= distance - 1e-9)
      p += std::exp(std::lgamma(m + 1.0) - std::lgamma(k + 1.0) - std::lgamma(m - k + 1.0) - m * std::log(2.0));
  return std::min(1.0, p);
}

}  // namespace clothloop::app
