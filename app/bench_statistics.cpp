#include "app/bench_statistics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>

#include "app/plots.h"
#include "clothloop/core/files.h"

namespace clothloop::app {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::vector<Observation> pick(const std::vector<Observation>& all, const std::vector<std::size_t>& sample) {
  std::vector<Observation> out;
  for (auto k : sample) out.push_back(all[k]);
  return out;
}

double mean_of(const std::vector<double>& values, const std::vector<std::size_t>& sample) {
  double s = 0;
  int n = 0;
  for (auto k : sample)
    if (std::isfinite(values[k])) s += values[k], ++n;
  return n ? s / n : NAN;
}

/// Gehan's rule for one configuration: −1 when `a` provably reached 50 % sooner (an event
/// before `b`'s time, event or censoring), +1 when `b` did, 0 when censoring hides the order.
int sooner(const Observation& a, const Observation& b) {
  if (a.event && a.time < b.time) return -1;
  if (b.event && b.time < a.time) return 1;
  return 0;
}

MethodStatistics method_statistics(const std::string& method, const std::vector<const BenchmarkEpisode*>& episodes,
                                   double tau, int resamples, std::uint64_t seed) {
  MethodStatistics m;
  m.method = method;
  for (const auto* e : episodes) {
    const auto r = rni(e->global);
    // Not reached: censored at tau, also for an episode that stopped early (no wrinkle found):
    // its flatness stays where it stopped, so it would not have reached 50 % within tau either.
    m.rni.push_back(r ? Observation{double(*r), true} : Observation{tau, false});
    m.reached += r ? 1 : 0;
    m.stability.push_back(stability(e->global));
  }
  const std::size_t n = m.rni.size();
  m.median = median_time(m.rni);
  m.median_ci = bootstrap_interval(n, [&](const auto& s) { return median_time(pick(m.rni, s)); }, resamples, 0.95, seed);
  m.restricted_mean = restricted_mean(kaplan_meier(m.rni), tau);
  m.restricted_mean_ci = bootstrap_interval(
      n, [&](const auto& s) { return restricted_mean(kaplan_meier(pick(m.rni, s)), tau); }, resamples, 0.95, seed);
  std::vector<std::size_t> all(n);
  for (std::size_t k = 0; k < n; ++k) all[k] = k;
  m.stability_mean = mean_of(m.stability, all);
  m.stability_ci = bootstrap_interval(n, [&](const auto& s) { return mean_of(m.stability, s); }, resamples, 0.95, seed);
  return m;
}

PairedComparison compare(const MethodStatistics& a, const MethodStatistics& b, double tau, int resamples,
                         std::uint64_t seed) {
  PairedComparison p;
  p.a = a.method, p.b = b.method;
  const std::size_t n = a.rni.size();
  // Resampling configurations (both methods' episodes of a configuration together) keeps the
  // pairing: the interval is that of the difference on the same initial states.
  auto rmst_difference = [&](const std::vector<std::size_t>& s) {
    return restricted_mean(kaplan_meier(pick(a.rni, s)), tau) - restricted_mean(kaplan_meier(pick(b.rni, s)), tau);
  };
  std::vector<double> stability_differences;
  for (std::size_t k = 0; k < n; ++k) {
    const int order = sooner(a.rni[k], b.rni[k]);
    (order < 0 ? p.a_sooner : order > 0 ? p.b_sooner : p.undecided) += 1;
    stability_differences.push_back(a.stability[k] - b.stability[k]);
  }
  std::vector<std::size_t> all(n);
  for (std::size_t k = 0; k < n; ++k) all[k] = k;
  p.restricted_mean_difference = rmst_difference(all);
  p.restricted_mean_ci = bootstrap_interval(n, rmst_difference, resamples, 0.95, seed);
  p.sign_test_p = sign_test_p(p.a_sooner, p.b_sooner);
  p.stability_difference = mean_of(stability_differences, all);
  p.stability_ci = bootstrap_interval(n, [&](const auto& s) { return mean_of(stability_differences, s); }, resamples,
                                      0.95, seed);
  return p;
}

/// "holds" when the whole interval is on the paper's side (negative: geometry better), else
/// "is reversed" when it is wholly on the other side, else not resolved.
std::string side(const Interval& ci) {
  if (ci.high < 0) return "holds";
  if (ci.low > 0) return "is reversed";
  return "is not resolved";
}

std::string verdict(const BenchmarkStatistics& s) {
  for (const auto& p : s.pairs) {
    if (!(p.a == "geometry" && p.b == "clustering") && !(p.a == "clustering" && p.b == "geometry")) continue;
    const double flip = p.a == "geometry" ? 1 : -1;  // express as geometry − clustering
    const Interval rmst{std::min(flip * p.restricted_mean_ci.low, flip * p.restricted_mean_ci.high),
                        std::max(flip * p.restricted_mean_ci.low, flip * p.restricted_mean_ci.high)};
    const Interval stab{std::min(flip * p.stability_ci.low, flip * p.stability_ci.high),
                        std::max(flip * p.stability_ci.low, flip * p.stability_ci.high)};
    return fmt::format(
        "At n = {} configurations, geometry minus clustering is {:+.2f} iterations in restricted mean RNI (95 % CI "
        "[{:.2f}, {:.2f}]) and {:+.2f} in stability (95 % CI [{:.2f}, {:.2f}]): the paper's ranking on speed "
        "(geometry faster) {} and on steadiness (geometry steadier) {} at this n.",
        s.methods.front().rni.size(), flip * p.restricted_mean_difference, rmst.low, rmst.high,
        flip * p.stability_difference, stab.low, stab.high, side(rmst), side(stab));
  }
  return "";
}

std::string interval(const Interval& ci, int digits = 2) {
  auto bound = [&](double v) { return std::isinf(v) ? std::string("∞") : number(v, digits); };
  return fmt::format("[{}, {}]", bound(ci.low), bound(ci.high));
}

}  // namespace

BenchmarkStatistics benchmark_statistics(const std::vector<BenchmarkEpisode>& episodes,
                                         const std::vector<std::string>& methods, int resamples, std::uint64_t seed) {
  BenchmarkStatistics s;
  std::map<std::string, std::vector<const BenchmarkEpisode*>> by_method;
  for (const auto& e : episodes) {
    by_method[e.method].push_back(&e);
    s.tau = std::max(s.tau, double(e.global.size()) - 1);
  }
  for (const auto& m : methods) s.methods.push_back(method_statistics(m, by_method[m], s.tau, resamples, seed));
  for (std::size_t k = 1; k < s.methods.size(); ++k)
    s.pairs.push_back(compare(s.methods[0], s.methods[k], s.tau, resamples, seed));
  s.verdict = verdict(s);
  return s;
}

void write_benchmark_statistics(const std::filesystem::path& out_dir, const BenchmarkStatistics& s) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : s.methods)
    rows.push_back({m.method, std::to_string(m.rni.size()), std::to_string(m.reached),
                    std::isinf(m.median) ? fmt::format("{:.0f}+", s.tau) : number(m.median, 0), interval(m.median_ci, 0),
                    number(m.restricted_mean), interval(m.restricted_mean_ci), number(m.stability_mean),
                    interval(m.stability_ci)});
  write_table(out_dir / "statistics",
              {"method", "n", "reached 50 %", "median RNI", "95 % CI", fmt::format("restricted mean RNI (tau {:.0f})", s.tau),
               "95 % CI", "stability", "95 % CI"},
              rows);
  std::vector<std::vector<std::string>> pair_rows;
  for (const auto& p : s.pairs)
    pair_rows.push_back({p.a + " − " + p.b, number(p.restricted_mean_difference), interval(p.restricted_mean_ci),
                         fmt::format("{} / {} / {}", p.a_sooner, p.b_sooner, p.undecided), number(p.sign_test_p, 3),
                         number(p.stability_difference), interval(p.stability_ci)});
  write_table(out_dir / "paired",
              {"pair", "restricted mean RNI difference", "95 % CI", "sooner (first / second / undecided)",
               "sign test p", "stability difference", "95 % CI"},
              pair_rows);

  // Figure 6 at scale: 1 − S(t), the fraction at 50 %, at every iteration (RNI is a whole
  // number, so the curve is exact at the integers).
  std::vector<PlotSeries> curves;
  for (const auto& m : s.methods) {
    const auto km = kaplan_meier(m.rni);
    std::vector<double> reached;
    for (int t = 0; t <= int(s.tau); ++t) reached.push_back(100 * (1 - survival_at(km, t)));
    curves.push_back({m.method, reached, false});
  }
  write_line_plot(out_dir / "km_rni_global.png", "Kaplan–Meier: episodes at 50 % normalised global flatness",
                  "episodes at 50 % (%)", curves);

  std::string md = "\n## Statistics over configurations (docs/benchmark.md \"Statistics\")\n\n";
  auto include = [&](const char* name) {
    std::ifstream in(out_dir / name);
    md += std::string(std::istreambuf_iterator<char>(in), {}) + "\n";
  };
  include("statistics.md");
  include("paired.md");
  if (!s.verdict.empty()) md += s.verdict + "\n\n";
  md += "![Kaplan–Meier](km_rni_global.png)\n";
  std::ifstream report(out_dir / "report.md");
  write_file_atomically(out_dir / "report.md", std::string(std::istreambuf_iterator<char>(report), {}) + md);
}

}  // namespace clothloop::app
