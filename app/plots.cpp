#include "app/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "clothloop/core/files.h"

namespace clothloop::app {

std::vector<double> flatness_series(const std::vector<EpisodeRecord>& log, FlatnessIndex index, bool normalised) {
  std::vector<double> values;
  for (const auto& record : log) {
    const Flatness& f = record.flatness;
    const std::optional<FlatnessValue> v = index == FlatnessIndex::global ? f.global
                                           : index == FlatnessIndex::local ? f.local
                                                                           : f.coverage;
    values.push_back(!v ? NAN : !normalised ? v->raw : v->normalised.value_or(NAN));
  }
  return values;
}

void write_line_plot(const std::filesystem::path& path, const std::string& title, const std::string& y_label,
                     const std::vector<PlotSeries>& all_series) {
  // gnuplot refuses a line without a single point: leave such series out.
  std::vector<PlotSeries> series;
  for (const auto& s : all_series)
    if (std::any_of(s.values.begin(), s.values.end(), [](double v) { return std::isfinite(v); })) series.push_back(s);
  if (series.empty()) series.push_back({"(no values)", {0.0}, false});
  const std::filesystem::path data = temporary_beside(path.string() + ".dat");
  const std::filesystem::path script = temporary_beside(path.string() + ".gp");
  const std::filesystem::path image = temporary_beside(path);
  {
    std::ofstream out(data);
    size_t rows = 0;
    for (const auto& s : series) rows = std::max(rows, s.values.size());
    for (size_t i = 0; i < rows; ++i) {
      out << i;
      for (const auto& s : series) {
        const double v = i < s.values.size() ? s.values[i] : NAN;
        if (std::isfinite(v)) out << " " << v;
        else out << " NaN";
      }
      out << "\n";
    }
  }
  {
    std::ofstream gp(script);
    gp << "set terminal png size 900,540\nset output '" << image.string() << "'\n"
       << "set title \"" << title << "\" noenhanced\nset xlabel 'iteration'\nset ylabel \"" << y_label << "\"\n"
       << "set grid\nset key outside right\nset datafile missing 'NaN'\nplot ";
    for (size_t k = 0; k < series.size(); ++k)
      gp << (k ? ", " : "") << "'" << data.string() << "' using 1:" << k + 2 << " with linespoints title \""
         << series[k].title << "\" noenhanced" << (series[k].dashed ? " dashtype 2" : "");
    gp << "\n";
  }
  const std::string command = "gnuplot '" + script.string() + "' >/dev/null 2>&1";
  const int status = std::system(command.c_str());
  std::filesystem::remove(data);
  std::filesystem::remove(script);
  if (status != 0) {
    std::filesystem::remove(image);
    throw std::runtime_error("gnuplot failed to draw " + path.string());
  }
  commit_temporary(image, path);
}

void write_flatness_plot(const std::filesystem::path& path, const std::vector<EpisodeRecord>& log,
                         const std::string& title) {
  const auto global = flatness_series(log, FlatnessIndex::global, true);
  const bool calibrated = std::any_of(global.begin(), global.end(), [](double v) { return std::isfinite(v); });
  if (calibrated) {
    write_line_plot(path, title, "normalised flatness (%)",
                    {{"global flatness", global},
                     {"local flatness", flatness_series(log, FlatnessIndex::local, true)},
                     {"coverage", flatness_series(log, FlatnessIndex::coverage, true)}});
  } else {
    write_line_plot(path, title + " (uncalibrated: raw values)", "raw index",
                    {{"global wrinkledness (nats)", flatness_series(log, FlatnessIndex::global, false)},
                     {"coverage", flatness_series(log, FlatnessIndex::coverage, false)}});
  }
}

}  // namespace clothloop::app
