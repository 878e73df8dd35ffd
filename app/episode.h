// One flattening episode: the paper's perception–action cycle (§3.1) on a simulated cloth.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/episode_log.h"
#include "clothloop/core/scene.h"
#include "clothloop/perception/calibration.h"
#include "clothloop/sim/cloth_state.h"

namespace clothloop::app {

struct EpisodeOptions {
  PlannerMethod method = PlannerMethod::geometry;
  std::filesystem::path out_dir;       ///< log.jsonl, summary.json, final.ply, … go here
  bool video = false;                  ///< write video.mp4 of the whole episode
  bool iteration_images = false;       ///< write depth_NNN.png and overlay_NNN.png per iteration
  Calibration calibration;             ///< normalisation ranges (empty: raw values only)
  bool quiet = false;                  ///< no per-iteration progress lines
};

/// What an episode did, for summaries, reports and the benchmark.
struct EpisodeResult {
  std::vector<EpisodeRecord> log;   ///< one record per iteration, as log.jsonl holds them
  int actions = 0;
  std::string halt_reason;          ///< target reached | no wrinkle | max iterations
  double wall_s = 0.0;
  double sim_time_s = 0.0;
};

/// Runs the loop render → perceive → flatness → halt? → plan → execute → settle from `initial`
/// and writes log.jsonl (rewritten atomically after every iteration), final.ply,
/// summary.json, flatness.png and, if asked, video.mp4 into options.out_dir.
EpisodeResult run_episode(const Scene& scene, const ClothState& initial, const EpisodeOptions& options);

/// summary.json of an episode.
nlohmann::json episode_summary(const Scene& scene, const EpisodeOptions& options, const EpisodeResult& result);

}  // namespace clothloop::app
