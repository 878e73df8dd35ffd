// One flattening episode: the paper's perception–action cycle (§3.1) on a simulated cloth.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/depth_camera.h"
#include "app/episode_log.h"
#include "clothloop/core/scene.h"
#include "clothloop/perception/calibration.h"
#include "clothloop/perception/perceive.h"
#include "clothloop/planner/planner.h"
#include "clothloop/sim/cloth_state.h"
#include "clothloop/sim/simulator.h"

namespace clothloop::app {

struct EpisodeOptions {
  PlannerMethod method = PlannerMethod::geometry;
  std::filesystem::path out_dir;       ///< log.jsonl, summary.json, final.ply, … go here
  bool video = false;                  ///< write video.mp4 of the whole episode
  bool iteration_images = false;       ///< write depth_NNN.png and overlay_NNN.png per iteration
  bool record = false;                 ///< write episode.h5 (app/episode_recorder.h)
  Calibration calibration;             ///< normalisation ranges (empty: raw values only)
  bool quiet = false;                  ///< no per-iteration progress lines
  /// The `--set planner.KEY=VALUE` the scene was changed by (already applied to the scene;
  /// recorded in summary.json and report.md so an episode folder says what ran).
  std::vector<std::string> planner_sets;
};

/// What an episode did, for summaries, reports and the benchmark.
struct EpisodeResult {
  std::vector<EpisodeRecord> log;   ///< one record per iteration, as log.jsonl holds them
  int actions = 0;
  std::string halt_reason;          ///< target reached | no wrinkle | max iterations
  double wall_s = 0.0;
  double sim_time_s = 0.0;
};

// The stages of one iteration, public so that other drivers of the loop (the Python module,
// python/) run exactly what run_episode runs instead of assembling the pipeline again.

/// What the camera saw and what perception made of it.
struct EpisodeObservation {
  cv::Mat1f depth;                ///< what the sensor read (m, NaN = no reading), scene noise included
  Perception perception;          ///< height map, wrinkles of the episode's method, flatness
  double coverage_mesh = 0.0;     ///< ground truth from the simulated mesh (ratio to the flat area)
};

/// The sensor-noise seed of an episode's iteration: every iteration draws its own noise, and
/// the same (scene seed, iteration) always the same.
inline std::uint64_t sensor_noise_seed(std::uint64_t scene_seed, int iteration) {
  return scene_seed * 7919u + unsigned(iteration);
}

/// Renders `state` with the scene's sensor (DepthCamera::sense, noise drawn with `noise_seed`)
/// and perceives it with `perception_options`. `render_s` receives the wall time of the render.
EpisodeObservation observe(const ClothState& state, DepthCamera& depth_camera,
                           const PerceptionOptions& perception_options, std::uint64_t noise_seed, double& render_s);

/// The pull `method` plans on `perception` at `iteration` (random: seeded by the scene seed and
/// the iteration); nothing when there is nothing to pull (no wrinkle, no cloth).
std::optional<Action> plan_action(const Scene& scene, PlannerMethod method, const Perception& perception,
                                  int iteration);

/// The scene's halting rule on flatness: normalised global flatness ≥ planner.halt_global_flatness
/// (false when that is unset or the flatness is not normalised).
bool target_reached(const Scene& scene, const Flatness& flatness);

/// Executes `action` as the scene's planner.mode says (drag: the distance shortened to stop
/// kWorkspaceMargin inside the table top; force: action.force for gripper.force_duration). Does
/// not settle. Returns the drag distance executed (m), nothing for a force. Throws
/// SimulationError if the cloth blew up.
std::optional<double> execute_pull(ClothSimulator& sim, const Scene& scene, const Action& action,
                                   const StepObserver& observer = {});

/// Where the cloth under the gripper went: the grasped nodes' centroid from grasp (`before`)
/// to release (`after`), against the commanded drag (`dragged` m along the action's direction).
PullOutcome grasp_outcome(const ClothState& before, const ClothState& after, const std::vector<int>& grasped,
                          const Action& action, const std::optional<double>& dragged);

/// Runs the loop render → perceive → flatness → halt? → plan → execute → settle from `initial`
/// and writes log.jsonl (rewritten atomically after every iteration), final.ply,
/// summary.json, flatness.png and, if asked, video.mp4 into options.out_dir.
EpisodeResult run_episode(const Scene& scene, const ClothState& initial, const EpisodeOptions& options);

/// summary.json of an episode.
nlohmann::json episode_summary(const Scene& scene, const EpisodeOptions& options, const EpisodeResult& result);

}  // namespace clothloop::app
