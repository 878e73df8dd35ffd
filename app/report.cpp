#include "app/report.h"

#include <fmt/format.h>

#include "app/episode_log.h"
#include "clothloop/core/files.h"

namespace clothloop::app {
namespace {

std::string cell(const std::optional<double>& value) { return value ? fmt::format("{:.3f}", *value) : "–"; }

/// One row of the start/end table: an index's raw and normalised values.
std::string row(const char* name, const std::optional<FlatnessValue>& start, const std::optional<FlatnessValue>& end) {
  const auto raw = [](const std::optional<FlatnessValue>& v) { return v ? std::optional<double>(v->raw) : std::nullopt; };
  const auto normalised = [](const std::optional<FlatnessValue>& v) { return v ? v->normalised : std::nullopt; };
  return fmt::format("| {} | {} | {} | {} | {} |\n", name, cell(raw(start)), cell(raw(end)), cell(normalised(start)),
                     cell(normalised(end)));
}

}  // namespace

void write_episode_report(const std::filesystem::path& path, const Scene& scene, const EpisodeOptions& options,
                          const EpisodeResult& result) {
  std::string md = "# Flattening episode\n\n";
  md += fmt::format("- scene: `{}`\n- perception / planner: **{}**, pulls executed as `{}`\n", scene.source,
                    name_of(options.method), name_of(scene.planner.mode));
  for (const std::string& set : options.planner_sets) md += fmt::format("- set: `{}`\n", set);
  md += fmt::format("- actions: {} (halted: {})\n- simulated time: {:.1f} s; wall time: {:.1f} s\n\n", result.actions,
                    result.halt_reason, result.sim_time_s, result.wall_s);
  if (!result.log.empty()) {
    const Flatness& start = result.log.front().flatness;
    const Flatness& end = result.log.back().flatness;
    md += "| index | start raw | end raw | start % | end % |\n|---|---|---|---|---|\n";
    md += row("global", start.global, end.global) + row("local", start.local, end.local) +
          row("coverage", start.coverage, end.coverage);
    md += fmt::format("\nCoverage of the true mesh: {:.3f} → {:.3f}.\n", result.log.front().coverage_mesh,
                      result.log.back().coverage_mesh);
    const PullTally pulls = tally_pulls(result.log);
    md += fmt::format("\nPulls by their effect on normalised global flatness: {} improved, {} wasted (|Δ| < {:g} "
                      "point), {} set back, {} harmful (Δ < −{:g} points), {} unknown (not calibrated).\n",
                      pulls.improved, pulls.wasted, kWastedPullPoints, pulls.setback, pulls.harmful,
                      kHarmfulPullPoints, pulls.unknown);
  }
  md += "\nNormalised flatness: 100 % × (max − value)/(max − min) with the scene's calibration (paper §4.2);"
        " – where the scene is not calibrated.\n\n![flatness per iteration](flatness.png)\n\n";
  md += "Files: `log.jsonl` (one record per iteration), `summary.json`, `final.ply`, `flatness.png`";
  md += options.video ? ", `video.mp4`.\n" : ".\n";
  write_file_atomically(path, md);
}

}  // namespace clothloop::app
