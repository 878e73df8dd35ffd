#include "app/report.h"

#include <fmt/format.h>

#include "clothloop/core/files.h"

namespace clothloop::app {
namespace {

std::string cell(const nlohmann::json& index, const char* key) {
  const auto& v = index.is_object() ? index[key] : nlohmann::json();
  return v.is_number() ? fmt::format("{:.3f}", v.get<double>()) : "–";
}

}  // namespace

void write_episode_report(const std::filesystem::path& path, const Scene& scene, const EpisodeOptions& options,
                          const EpisodeResult& result) {
  std::string md = "# Flattening episode\n\n";
  md += fmt::format("- scene: `{}`\n- perception / planner: **{}**, pulls executed as `{}`\n", scene.source,
                    options.method, scene.planner.mode);
  md += fmt::format("- actions: {} (halted: {})\n- simulated time: {:.1f} s; wall time: {:.1f} s\n\n", result.actions,
                    result.halt_reason, result.sim_time_s, result.wall_s);
  if (!result.log.empty()) {
    const auto& start = result.log.front()["flatness"];
    const auto& end = result.log.back()["flatness"];
    md += "| index | start raw | end raw | start % | end % |\n|---|---|---|---|---|\n";
    for (const char* index : {"global", "local", "coverage"})
      md += fmt::format("| {} | {} | {} | {} | {} |\n", index, cell(start[index], "raw"), cell(end[index], "raw"),
                        cell(start[index], "normalised"), cell(end[index], "normalised"));
    md += fmt::format("\nCoverage of the true mesh: {:.3f} → {:.3f}.\n", result.log.front()["coverage_mesh"].get<double>(),
                      result.log.back()["coverage_mesh"].get<double>());
  }
  md += "\nNormalised flatness: 100 % × (max − value)/(max − min) with the scene's calibration (paper §4.2);"
        " – where the scene is not calibrated.\n\n![flatness per iteration](flatness.png)\n\n";
  md += "Files: `log.jsonl` (one record per iteration), `summary.json`, `final.ply`, `flatness.png`";
  md += options.video ? ", `video.mp4`.\n" : ".\n";
  write_file_atomically(path, md);
}

}  // namespace clothloop::app
