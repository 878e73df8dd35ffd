// The benchmark's statistics against hand-computed values and, for the intervals, coverage on
// synthetic data whose true value is known.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "app/bench_statistics.h"
#include "app/statistics.h"

namespace clothloop::app {
namespace {

// Times 1, 2+, 3, 3, 5+, 6 (+ = censored). By hand:
//   t = 1: n = 6, d = 1 -> S = 5/6
//   t = 3: n = 4, d = 2 -> S = 5/6 · 2/4 = 5/12
//   t = 6: n = 1, d = 1 -> S = 0
// Greenwood at t = 3: S² (1/(6·5) + 2/(4·2)) = (25/144)(1/30 + 1/4).
std::vector<Observation> hand_example() {
  return {{1, true}, {2, false}, {3, true}, {3, true}, {5, false}, {6, true}};
}

TEST(KaplanMeier, MatchesAHandComputedExample) {
  const auto km = kaplan_meier(hand_example());
  ASSERT_EQ(km.size(), 3u);
  EXPECT_EQ(km[0].time, 1);
  EXPECT_EQ(km[0].at_risk, 6);
  EXPECT_DOUBLE_EQ(km[0].survival, 5.0 / 6);
  EXPECT_EQ(km[1].time, 3);
  EXPECT_EQ(km[1].at_risk, 4);
  EXPECT_EQ(km[1].events, 2);
  EXPECT_DOUBLE_EQ(km[1].survival, 5.0 / 12);
  EXPECT_NEAR(km[1].se, std::sqrt(25.0 / 144 * (1.0 / 30 + 1.0 / 4)), 1e-12);
  EXPECT_DOUBLE_EQ(km[2].survival, 0);
  EXPECT_DOUBLE_EQ(survival_at(km, 0.5), 1);
  EXPECT_DOUBLE_EQ(survival_at(km, 4), 5.0 / 12);
  // The median: the first time with S ≤ 1/2.
  EXPECT_EQ(*km_median(km), 3);
  // Restricted mean to tau = 4: 1·1 + (5/6)·2 + (5/12)·1 = 37/12.
  EXPECT_NEAR(restricted_mean(km, 4), 37.0 / 12, 1e-12);
}

TEST(KaplanMeier, CensoringTiedWithAnEventCountsAsAfterIt) {
  // 2, 2+: the censored episode is still at risk at 2, so S(2) = 1/2, not 0.
  const auto km = kaplan_meier({{2, false}, {2, true}});
  ASSERT_EQ(km.size(), 1u);
  EXPECT_EQ(km[0].at_risk, 2);
  EXPECT_DOUBLE_EQ(km[0].survival, 0.5);
}

TEST(KaplanMeier, WithoutCensoringIsTheEmpiricalCurveWithBinomialError) {
  // Uncensored: S(t) is the fraction above t and Greenwood reduces to sqrt(S(1 − S)/n).
  const auto km = kaplan_meier({{1, true}, {2, true}, {2, true}, {4, true}, {7, true}});
  EXPECT_DOUBLE_EQ(survival_at(km, 2), 2.0 / 5);
  EXPECT_NEAR(km[1].se, std::sqrt(0.4 * 0.6 / 5), 1e-12);
  // Restricted mean past the last time is the plain mean.
  EXPECT_NEAR(restricted_mean(km, 10), (1 + 2 + 2 + 4 + 7) / 5.0, 1e-12);
}

TEST(KaplanMeier, MedianIsUnreachedWhenMostAreCensored) {
  const std::vector<Observation> most_censored{{3, true}, {9, false}, {9, false}};
  EXPECT_FALSE(km_median(kaplan_meier(most_censored)).has_value());
  EXPECT_TRUE(std::isinf(median_time(most_censored)));
  // Common censoring at tau: the restricted mean is the mean of min(time, tau).
  EXPECT_NEAR(restricted_mean(kaplan_meier(most_censored), 9), (3 + 9 + 9) / 3.0, 1e-12);
}

TEST(KaplanMeier, GreenwoodIntervalCoversTheTrueSurvival) {
  // Exponential times (rate 1) censored by uniform(0, 3) censoring: S(1) = e^-1. The 95 %
  // Greenwood interval S ± 1.96 se must cover it in about 95 % of 400 replicates.
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> time(1.0);
  std::uniform_real_distribution<double> censor(0.0, 3.0);
  int covered = 0;
  const int replicates = 400;
  for (int r = 0; r < replicates; ++r) {
    std::vector<Observation> sample;
    for (int i = 0; i < 60; ++i) {
      const double t = time(rng), c = censor(rng);
      sample.push_back({std::min(t, c), t <= c});
    }
    const auto km = kaplan_meier(sample);
    double s = 1, se = 0;
    for (const auto& step : km)
      if (step.time <= 1) s = step.survival, se = step.se;
    covered += std::abs(s - std::exp(-1.0)) <= 1.96 * se ? 1 : 0;
  }
  EXPECT_GT(covered, int(0.90 * replicates));
  EXPECT_LT(covered, int(0.99 * replicates));
}

TEST(Bootstrap, IsDeterministicAndOrdersItsBounds) {
  const std::vector<double> x{3, 1, 4, 1, 5, 9, 2, 6};
  auto mean_of = [&](const std::vector<std::size_t>& s) {
    double m = 0;
    for (auto k : s) m += x[k];
    return m / double(s.size());
  };
  const Interval a = bootstrap_interval(x.size(), mean_of, 500, 0.95, 3);
  const Interval b = bootstrap_interval(x.size(), mean_of, 500, 0.95, 3);
  EXPECT_EQ(a.low, b.low);
  EXPECT_EQ(a.high, b.high);
  EXPECT_LT(a.low, 3.875);  // the sample mean lies inside
  EXPECT_GT(a.high, 3.875);
  // A constant statistic has a zero-width interval.
  const Interval c = bootstrap_interval(x.size(), [](const auto&) { return 2.5; }, 100);
  EXPECT_EQ(c.low, 2.5);
  EXPECT_EQ(c.high, 2.5);
}

TEST(Bootstrap, PercentileIntervalOfTheMeanCoversTheTrueMean) {
  // Uniform(0, 10) samples of 40, true mean 5: the 95 % interval covers it in about 95 % of
  // 300 replicates (the percentile bootstrap runs slightly narrow at this n: ≥ 88 %).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  int covered = 0;
  const int replicates = 300;
  for (int r = 0; r < replicates; ++r) {
    std::vector<double> x(40);
    for (auto& v : x) v = u(rng);
    const Interval ci = bootstrap_interval(
        x.size(),
        [&](const std::vector<std::size_t>& s) {
          double m = 0;
          for (auto k : s) m += x[k];
          return m / double(s.size());
        },
        400, 0.95, std::uint64_t(r));
    covered += ci.low <= 5 && 5 <= ci.high ? 1 : 0;
  }
  EXPECT_GT(covered, int(0.88 * replicates));
  EXPECT_LT(covered, int(0.99 * replicates));
}

TEST(Bootstrap, UnreachedMediansMakeTheUpperBoundInfinite) {
  // Half of the episodes never reach the level: many resamples have no median.
  const std::vector<Observation> obs{{2, true}, {3, true}, {10, false}, {10, false}};
  const Interval ci = bootstrap_interval(obs.size(), [&](const std::vector<std::size_t>& s) {
    std::vector<Observation> pick;
    for (auto k : s) pick.push_back(obs[k]);
    return median_time(pick);
  });
  EXPECT_TRUE(std::isinf(ci.high));
  EXPECT_EQ(ci.low, 2);
}

TEST(SignTest, MatchesTheBinomialByHand) {
  // 5 of 6 one way: P = 2 (C(6,5) + C(6,6)) / 64 = 14/64.
  EXPECT_NEAR(sign_test_p(5, 1), 14.0 / 64, 1e-12);
  EXPECT_NEAR(sign_test_p(3, 3), 1.0, 1e-12);
  EXPECT_NEAR(sign_test_p(0, 4), 2.0 / 16, 1e-12);
}

BenchmarkEpisode episode(const std::string& method, const std::string& experiment, std::vector<double> global) {
  return {method, experiment, global, global, global, {}, 0, 0.0, {}};
}

TEST(BenchmarkStatistics, PairedComparisonSeesTheFasterMethod) {
  // Five configurations, 4 iterations each (tau 3). "fast" reaches 50 % at 1 in all; "slow" at
  // 3 in four and never in one: restricted means 1 and (3·4 + 3)/5 = 3.
  std::vector<BenchmarkEpisode> episodes;
  for (int k = 0; k < 5; ++k) episodes.push_back(episode("fast", "exp" + std::to_string(k), {0, 60, 70, 80}));
  for (int k = 0; k < 5; ++k)
    episodes.push_back(episode("slow", "exp" + std::to_string(k), k == 4 ? std::vector<double>{0, 10, 20, 30}
                                                                           : std::vector<double>{0, 10, 20, 55}));
  const auto s = benchmark_statistics(episodes, {"fast", "slow"}, 500);
  EXPECT_EQ(s.tau, 3);
  ASSERT_EQ(s.methods.size(), 2u);
  EXPECT_EQ(s.methods[0].reached, 5);
  EXPECT_EQ(s.methods[1].reached, 4);
  EXPECT_NEAR(s.methods[0].restricted_mean, 1, 1e-12);
  EXPECT_NEAR(s.methods[1].restricted_mean, 3, 1e-12);
  EXPECT_EQ(s.methods[1].median, 3);
  ASSERT_EQ(s.pairs.size(), 1u);
  EXPECT_NEAR(s.pairs[0].restricted_mean_difference, -2, 1e-12);
  EXPECT_EQ(s.pairs[0].a_sooner, 5);
  EXPECT_EQ(s.pairs[0].b_sooner, 0);
  EXPECT_LT(s.pairs[0].restricted_mean_ci.high, 0);
  EXPECT_TRUE(s.verdict.empty());  // no geometry / clustering pair
}

TEST(BenchmarkStatistics, VerdictSaysTheRankingHoldsWhenEveryIntervalIsOnThePapersSide) {
  // Geometry: 50 % at iteration 1 and steady steps (stability 0); clustering: 50 % at 3 after
  // a relapse (steps +10, −10, +55). Listed clustering first: the verdict is still geometry − clustering.
  std::vector<BenchmarkEpisode> episodes;
  for (int k = 0; k < 4; ++k) episodes.push_back(episode("clustering", "exp" + std::to_string(k), {0, 10, 0, 55}));
  for (int k = 0; k < 4; ++k) episodes.push_back(episode("geometry", "exp" + std::to_string(k), {0, 50, 100, 150}));
  const auto s = benchmark_statistics(episodes, {"clustering", "geometry"}, 200);
  EXPECT_NE(s.verdict.find("-2.00 iterations"), std::string::npos) << s.verdict;
  EXPECT_NE(s.verdict.find("speed (geometry faster) holds"), std::string::npos) << s.verdict;
  EXPECT_NE(s.verdict.find("steadiness (geometry steadier) holds"), std::string::npos) << s.verdict;
}

TEST(BenchmarkStatistics, AnEpisodeThatStoppedEarlyIsCensoredAtTheBudget) {
  // "short" stopped after 1 iteration below 50 % (no wrinkle found): censored at tau = 3, not
  // at 1, so it counts as "not reached within the budget".
  const std::vector<BenchmarkEpisode> episodes{episode("a", "exp1", {0, 20, 60, 70}), episode("a", "exp2", {0, 10})};
  const auto s = benchmark_statistics(episodes, {"a"}, 100);
  ASSERT_EQ(s.methods[0].rni.size(), 2u);
  EXPECT_EQ(s.methods[0].rni[1].time, 3);
  EXPECT_FALSE(s.methods[0].rni[1].event);
  EXPECT_NEAR(s.methods[0].restricted_mean, (2 + 3) / 2.0, 1e-12);
}

TEST(BenchmarkStatistics, VerdictNamesAnUnresolvedRanking) {
  // Identical methods: every difference is zero, neither ranking holds.
  std::vector<BenchmarkEpisode> episodes;
  for (const char* m : {"geometry", "clustering"})
    for (int k = 0; k < 4; ++k) episodes.push_back(episode(m, "exp" + std::to_string(k), {0, 30, 40 + 10.0 * k, 90}));
  const auto s = benchmark_statistics(episodes, {"geometry", "clustering"}, 200);
  EXPECT_NE(s.verdict.find("speed (geometry faster) is not resolved"), std::string::npos) << s.verdict;
  EXPECT_NE(s.verdict.find("steadiness (geometry steadier) is not resolved"), std::string::npos) << s.verdict;
}

}  // namespace
}  // namespace clothloop::app
