#include "app/benchmark_tables.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "app/plots.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"

namespace clothloop::app {
double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / double(v.size());
}

double sample_sd(const std::vector<double>& v) {
  if (v.size() < 2) return NAN;
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

std::string number(double v, int digits) { return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "–"; }

namespace {

/// A CSV cell (RFC 4180): quoted when it holds a comma, a quote or a line break.
std::string csv_cell(const std::string& cell) {
  if (cell.find_first_of(",\"\n") == std::string::npos) return cell;
  std::string quoted;
  quoted.reserve(cell.size() + 2);
  quoted.push_back('"');
  for (char c : cell) {
    if (c == '"') quoted.push_back('"');  // a quote is doubled
    quoted.push_back(c);
  }
  quoted.push_back('"');
  return quoted;
}

}  // namespace

void write_table(const std::filesystem::path& stem, const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows) {
  std::string csv, md = "|";
  for (size_t k = 0; k < header.size(); ++k) {
    if (k) csv += ',';
    csv += csv_cell(header[k]);
    md += " " + header[k] + " |";
  }
  csv += "\n";
  md += "\n|";
  for (size_t k = 0; k < header.size(); ++k) md += "---|";
  md += "\n";
  for (const auto& row : rows) {
    md += "|";
    for (size_t k = 0; k < row.size(); ++k) {
      if (k) csv += ',';
      csv += csv_cell(row[k]);
      md += " " + row[k] + " |";
    }
    csv += "\n";
    md += "\n";
  }
  write_file_atomically(stem.string() + ".csv", csv);
  write_file_atomically(stem.string() + ".md", md);
}

BenchmarkEpisode read_benchmark_episode(const std::string& method, const std::string& experiment,
                                        const std::filesystem::path& episode_dir) {
  BenchmarkEpisode e{method, experiment, {}, {}, {}, {}, 0, 0.0, {}};
  const std::vector<EpisodeRecord> log = read_episode_log(episode_dir / "log.jsonl");
  e.global = flatness_series(log, FlatnessIndex::global, true);
  e.local = flatness_series(log, FlatnessIndex::local, true);
  e.coverage = flatness_series(log, FlatnessIndex::coverage, true);
  for (const auto& r : log) {
    if (r.action) e.wall_per_iteration_s.push_back(r.wall_s.total());
    e.most_intersecting_pairs = std::max(e.most_intersecting_pairs, r.state.intersecting_triangle_pairs);
    e.largest_strain = std::max(e.largest_strain, r.state.max_strain);
  }
  e.pulls = tally_pulls(log);
  return e;
}

const std::vector<std::string> kPullEffectHeader{"method",  "pulls",   "improved", "wasted",
                                                 "setback", "harmful", "median grasp error (mm)"};

std::vector<std::vector<std::string>> pull_effect_rows(const std::vector<BenchmarkEpisode>& episodes,
                                                       const std::vector<std::string>& methods) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : methods) {
    PullTally t;
    for (const auto& e : episodes)
      if (e.method == m) t.add(e.pulls);
    const auto share = [&](int n) {
      return t.pulls() > 0 ? fmt::format("{} ({:.0f} %)", n, 100.0 * n / t.pulls()) : std::to_string(n);
    };
    std::vector<double> errors = t.grasp_errors_m;
    std::sort(errors.begin(), errors.end());
    rows.push_back({m, std::to_string(t.pulls()), share(t.improved), share(t.wasted), share(t.setback),
                    share(t.harmful), errors.empty() ? "–" : number(1000 * errors[errors.size() / 2], 1)});
  }
  return rows;
}

std::optional<int> rni(const std::vector<double>& values, double level) {
  for (size_t i = 0; i < values.size(); ++i)
    if (std::isfinite(values[i]) && values[i] >= level) return int(i);
  return std::nullopt;
}

double stability(const std::vector<double>& values) {
  std::vector<double> differences;
  for (size_t i = 1; i < values.size(); ++i)
    if (std::isfinite(values[i]) && std::isfinite(values[i - 1])) differences.push_back(values[i] - values[i - 1]);
  return sample_sd(differences);
}

double highest(const std::vector<double>& values) {
  double best = NAN;
  for (double v : values)
    if (std::isfinite(v) && !(v <= best)) best = v;
  return best;
}

void write_benchmark_outputs(const std::filesystem::path& out_dir, const std::vector<BenchmarkEpisode>& episodes,
                             const std::vector<std::string>& methods, double wall_s) {
  std::vector<std::string> experiments;
  for (const auto& e : episodes)
    if (std::find(experiments.begin(), experiments.end(), e.experiment) == experiments.end())
      experiments.push_back(e.experiment);
  std::map<std::pair<std::string, std::string>, const BenchmarkEpisode*> by;
  for (const auto& e : episodes) by[{e.method, e.experiment}] = &e;

  // Table 1: RNI to 50 % global and local flatness; censored episodes count their length.
  std::vector<std::string> header{"experiment"};
  for (const auto& m : methods) header.push_back(m + " RNI global"), header.push_back(m + " RNI local");
  std::vector<std::vector<std::string>> rows;
  std::map<std::string, std::vector<double>> rni_global, rni_local, stab, high_global, high_local, walls;
  for (const auto& x : experiments) {
    std::vector<std::string> row{x};
    for (const auto& m : methods) {
      const BenchmarkEpisode& e = *by.at({m, x});
      const int limit = int(e.global.size()) - 1;
      for (auto [values, sink] : {std::pair{&e.global, &rni_global[m]}, std::pair{&e.local, &rni_local[m]}}) {
        const auto r = rni(*values);
        sink->push_back(r ? *r : limit);
        row.push_back(r ? std::to_string(*r) : std::to_string(limit) + "+");
      }
      stab[m].push_back(stability(e.global));
      high_global[m].push_back(highest(e.global));
      high_local[m].push_back(highest(e.local));
      walls[m].insert(walls[m].end(), e.wall_per_iteration_s.begin(), e.wall_per_iteration_s.end());
    }
    rows.push_back(row);
  }
  for (const auto& [label, f] : {std::pair<std::string, double (*)(const std::vector<double>&)>{"mean", mean},
                                 std::pair<std::string, double (*)(const std::vector<double>&)>{"SD", sample_sd}}) {
    std::vector<std::string> row{label};
    for (const auto& m : methods) row.push_back(number(f(rni_global[m]), 3)), row.push_back(number(f(rni_local[m]), 3));
    rows.push_back(row);
  }
  write_table(out_dir / "table1_rni", header, rows);

  // Table 2: stability; highest flatness.
  std::vector<std::string> header2{"experiment"}, header3{"experiment"};
  for (const auto& m : methods) header2.push_back(m), header3.push_back(m + " global"), header3.push_back(m + " local");
  std::vector<std::vector<std::string>> rows2, rows3;
  for (size_t k = 0; k < experiments.size(); ++k) {
    std::vector<std::string> r2{experiments[k]}, r3{experiments[k]};
    for (const auto& m : methods) {
      r2.push_back(number(stab[m][k]));
      r3.push_back(number(high_global[m][k], 1)), r3.push_back(number(high_local[m][k], 1));
    }
    rows2.push_back(r2), rows3.push_back(r3);
  }
  std::vector<std::string> mean2{"mean"};
  for (const auto& m : methods) mean2.push_back(number(mean(stab[m])));
  rows2.push_back(mean2);
  write_table(out_dir / "table2_stability", header2, rows2);
  write_table(out_dir / "highest_flatness", header3, rows3);
  write_table(out_dir / "pull_effects", kPullEffectHeader, pull_effect_rows(episodes, methods));

  // Figure 6: per experiment, global (solid) and local (dashed) flatness per method.
  for (const auto& x : experiments) {
    std::vector<PlotSeries> series;
    for (const auto& m : methods) {
      series.push_back({m + " global", by.at({m, x})->global, false});
      series.push_back({m + " local", by.at({m, x})->local, true});
    }
    write_line_plot(out_dir / (x + ".png"), "experiment " + x, "normalised flatness (%)", series);
  }

  std::string md = "# Benchmark\n\n";
  md += fmt::format("{} experiments × {} methods; wall time {:.0f} s.\n\n", experiments.size(), methods.size(), wall_s);
  auto include = [&](const char* name) {
    std::ifstream in(out_dir / name);
    md += std::string(std::istreambuf_iterator<char>(in), {}) + "\n";
  };
  md += "## Table 1: iterations to 50 % normalised flatness (RNI; n+ = not reached in n)\n\n";
  include("table1_rni.md");
  md += "Paper (Table 1, global): geometry 9.0 ± 4.071, clustering 11.625 ± 6.675.\n\n";
  md += "## Table 2: stability (SD of per-iteration differences of normalised global flatness)\n\n";
  include("table2_stability.md");
  md += "Paper (Table 2): geometry 5.23, clustering 9.10.\n\n## Highest flatness (%)\n\n";
  include("highest_flatness.md");
  md += fmt::format("## Pulls by effect on normalised global flatness (wasted: |Δ| < {:g} point; harmful: Δ < −{:g} "
                    "points)\n\n", kWastedPullPoints, kHarmfulPullPoints);
  include("pull_effects.md");
  md += "## Wall time per iteration (median, s)\n\n";
  for (const auto& m : methods) {
    auto w = walls[m];
    std::sort(w.begin(), w.end());
    md += fmt::format("- {}: {}\n", m, w.empty() ? "–" : number(w[w.size() / 2]));
  }
  md += "\nPaper: about 10 s of simulation per iteration.\n\n## Figure 6\n\n";
  for (const auto& x : experiments) md += "![" + x + "](" + x + ".png)\n";
  write_file_atomically(out_dir / "report.md", md);
}

}  // namespace clothloop::app
