#include "app/episode.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <opencv2/imgproc.hpp>

#include "app/depth_camera.h"
#include "app/episode_log.h"
#include "app/episode_recorder.h"
#include "app/lookahead.h"
#include "app/plots.h"
#include "app/scene_perception.h"
#include "app/scene_camera.h"
#include "clothloop/core/depth_image.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "clothloop/core/table.h"
#include "clothloop/perception/perceive.h"
#include "clothloop/perception/perception_json.h"
#include "clothloop/planner/planner.h"
#include "clothloop/render/height_panel.h"
#include "clothloop/render/overlay.h"
#include "clothloop/render/renderer.h"
#include "clothloop/render/video.h"
#include "clothloop/sim/simulator.h"

namespace clothloop::app {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// The overlay of an observation: ranked wrinkle curves and the planned pull.
Overlay make_overlay(const EpisodeObservation& o, const std::optional<Action>& action, int iteration) {
  Overlay overlay;
  const std::vector<Wrinkle>& wrinkles = o.perception.wrinkles;
  for (size_t k = 0; k < wrinkles.size() && k < 10; ++k) {
    OverlayCurve curve;
    curve.rank = int(k) + 1;
    const Wrinkle& w = wrinkles[k];
    if (w.ridge_px.size() >= 2) {
      for (const auto& p : w.ridge_px) curve.points_px.emplace_back(p.x(), p.y());
    } else {
      curve.points_px = {{w.endpoints_px[0].x(), w.endpoints_px[0].y()}, {w.endpoints_px[1].x(), w.endpoints_px[1].y()}};
    }
    overlay.curves.push_back(curve);
  }
  if (action) {
    overlay.grasp_px = cv::Point2d(action->grasp_px.x(), action->grasp_px.y());
    overlay.pull_end_px = cv::Point2d(action->pull_end_px.x(), action->pull_end_px.y());
  }
  const auto& g = o.perception.flatness.global;
  overlay.caption = "iteration " + std::to_string(iteration) + "  global flatness " +
                    (g.normalised ? std::to_string(int(std::lround(*g.normalised))) + " %" : "(raw " + std::to_string(g.raw) + ")");
  return overlay;
}

/// The overlay on the perceived heights, coloured on the video's fixed height scale.
cv::Mat3b overlay_image(const EpisodeObservation& o, const Overlay& overlay) {
  cv::Mat3b image = height_colour_map(o.perception.height_map.height_mm);
  draw_overlay(image, overlay);
  return image;
}

/// Frames of the episode video: RGB | height above the table (fixed scale, colour bar) |
/// overlay of the last plan, at a fixed rate of simulated time, half resolution.
class EpisodeVideo {
 public:
  EpisodeVideo(const std::filesystem::path& path, const Camera& camera, const Plane& table_in_world)
      : recorder_(path, kFps, cv::Size(3 * (camera.width / 2), camera.height / 2)),
        camera_(camera),
        table_(table_in_world) {
    clock_.fps = kFps;
  }
  void set_overlay(const cv::Mat3b& overlay) { cv::resize(overlay, overlay_, {}, 0.5, 0.5, cv::INTER_AREA); }
  /// Adds `count` copies of the current view.
  void add(const RenderResult& view, int count) {
    cv::Mat3b rgb, depth;
    cv::resize(view.rgb, rgb, {}, 0.5, 0.5, cv::INTER_AREA);
    const cv::Mat1f height_mm = heights_above_table(view.depth, camera_, table_.normal, table_.offset);
    cv::resize(height_colour_map(height_mm), depth, {}, 0.5, 0.5, cv::INTER_AREA);
    const cv::Mat3b frame = side_by_side(rgb, depth, overlay_.empty() ? depth : overlay_);
    for (int k = 0; k < count; ++k) recorder_.add_frame(frame);
  }
  FrameClock& clock() { return clock_; }
  void finish() { recorder_.finish(); }

 private:
  static constexpr double kFps = 20.0;
  VideoRecorder recorder_;
  Camera camera_;
  Plane table_;  ///< the table top in the world frame
  FrameClock clock_;
  cv::Mat3b overlay_;
};

std::string iteration_name(const char* stem, int iteration, const char* extension) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%s_%03d%s", stem, iteration, extension);
  return buffer;
}

/// One episode's camera, simulator, perception and video; its stages, in the order of the
/// perception–action cycle (paper §3.1).
class EpisodeRun {
 public:
  EpisodeRun(const Scene& scene, const ClothState& initial, const EpisodeOptions& options)
      : scene_(scene),
        options_(options),
        camera_(scene_camera(scene)),
        depth_camera_(scene, camera_),
        sim_(make_simulator(scene, initial)),
        perception_options_(scene_perception_options(scene, wrinkle_method_of(options.method), options.calibration)) {
    if (options.method == PlannerMethod::lookahead)
      lookahead_.emplace(scene, perception_options_, scene.planner.lookahead_threads);
    if (options.video) start_video();
    if (options.record)
      recorder_.emplace(options.out_dir / "episode.h5", camera_,
                        RecordingInfo{std::string(name_of(options.method)), scene.source, scene.sim.seed});
  }

  /// Render and perceive the current state.
  EpisodeObservation observe(int iteration, EpisodeRecord& record) {
    const auto t = Clock::now();
    EpisodeObservation o = app::observe(sim_->state(), depth_camera_, perception_options_,
                                 sensor_noise_seed(scene_.sim.seed, iteration), record.wall_s.render);
    record.wall_s.perceive = seconds_since(t) - record.wall_s.render;
    record.iteration = iteration;
    record.flatness = o.perception.flatness;
    record.coverage_mesh = o.coverage_mesh;
    record.state = inspect_state(sim_->state());
    record.wrinkles = int(o.perception.wrinkles.size());
    if (recorder_) {  // what the recording needs of this moment, before the pull changes it
      observed_state_ = sim_->state();
      depth_camera_.picture(observed_state_.mesh).rgb.copyTo(observed_rgb_);
    }
    return o;
  }

  /// Halting (paper §3.1): flat enough, out of iterations, or nothing left to flatten; else the
  /// planner's pull. Sets `halt_reason` when there is none.
  std::optional<Action> decide(const EpisodeObservation& o, int iteration, EpisodeRecord& record,
                               std::string& halt_reason) {
    const auto t = Clock::now();
    std::optional<Action> action;
    if (target_reached(scene_, o.perception.flatness)) halt_reason = "target reached";
    else if (iteration >= scene_.planner.max_iterations) halt_reason = "max iterations";
    else if (lookahead_) action = look_ahead(o, iteration, record, halt_reason);
    else if (!(action = plan_action(scene_, options_.method, o.perception, iteration))) halt_reason = "no wrinkle";
    record.wall_s.plan = seconds_since(t);
    if (action) record.action = LoggedAction{*action, scene_.planner.mode};
    return action;
  }

  /// The iteration's images and, in the video, the planned pull held for half a second.
  void show(const EpisodeObservation& o, const std::optional<Action>& action, int iteration) {
    const Overlay overlay = make_overlay(o, action, iteration);
    if (options_.iteration_images) {
      write_depth_image(options_.out_dir / iteration_name("depth", iteration, ".png"), o.depth);
      write_image(options_.out_dir / iteration_name("overlay", iteration, ".png"), overlay_image(o, overlay));
    }
    if (video_) {
      video_->set_overlay(overlay_image(o, overlay));
      video_->add(depth_camera_.picture(sim_->state().mesh), 10);
    }
  }

  /// Executes the pull and lets the cloth settle; false if the simulator failed. A pull that
  /// tears the simulated cloth (SimulationError) ends the episode: the state before it is
  /// restored, so everything written stays valid, and the log says why.
  bool execute(const Action& action, EpisodeRecord& record, EpisodeResult& result) {
    if (lookahead_ && !video_) {
      // The look-ahead already executed this pull on its own copy of the state: that copy
      // becomes the episode's simulator (its outcome is exactly the prediction).
      adopt(lookahead_->take_chosen(), record, result);
      return true;
    }
    const ClothState before = sim_->state();
    const double time_before = sim_time();
    // With a video the pull runs again, frames recorded, on a fresh simulator from `before`,
    // as the look-ahead ran it: the same outcome (the simulated clock carries on).
    if (lookahead_) restart_simulator(before);
    try {
      auto t = Clock::now();
      const std::vector<int> grasped = nodes_to_grasp(before, action.grasp_xy, scene_.gripper.radius, scene_.cloth.thickness);
      const std::optional<double> dragged = execute_pull(*sim_, scene_, action, record_frame_);
      if (dragged) record.drag_distance_m = *dragged;
      record.outcome = grasp_outcome(before, sim_->state(), grasped, action, dragged);
      record.wall_s.execute = seconds_since(t);
      t = Clock::now();
      record.settled = settle(*sim_, scene_.sim, record_frame_).settled;
      record.wall_s.settle = seconds_since(t);
      ++result.actions;
      return true;
    } catch (const SimulationError& e) {
      restart_simulator(before);
      failed_at_time_ = time_before;
      result.halt_reason = std::string("simulation failed: ") + e.what();
      record.error = e.what();
      record.outcome.reset();
      spdlog::warn("iteration {}: {}; the episode ends with the state before this action", record.iteration, e.what());
      return false;
    }
  }

  /// Appends the record and rewrites log.jsonl (so a killed run leaves a valid log). The
  /// previous pull's outcome is completed with what this record observed after it.
  void log(const EpisodeObservation& o, EpisodeRecord record, EpisodeResult& result, bool halted) {
    if (!result.log.empty() && result.log.back().outcome)
      result.log.back().outcome->change = flatness_change(result.log.back().flatness, record.flatness);
    record.sim_time_s = sim_time();
    result.log.push_back(std::move(record));
    if (recorder_)
      recorder_->add(o.depth, observed_rgb_, o.perception.height_map.mask, observed_state_, result.log.back());
    write_episode_log(options_.out_dir / "log.jsonl", result.log);
    if (!options_.quiet) print_progress(result.log.back(), halted ? result.halt_reason : "");
  }

  /// final.ply, flatness.png, summary.json (written last: its presence marks the episode done).
  void finish(EpisodeResult& result, Clock::time_point start) {
    if (video_) video_->finish();
    if (recorder_) recorder_->finish(result.halt_reason);
    save_state(options_.out_dir / "final.ply", sim_->state());
    result.sim_time_s = sim_time();
    result.wall_s = seconds_since(start);
    write_flatness_plot(options_.out_dir / "flatness.png", result.log,
                        "flattening with " + std::string(name_of(options_.method)));
    write_file_atomically(options_.out_dir / "summary.json", episode_summary(scene_, options_, result).dump(2) + "\n");
  }

 private:
  /// The look-ahead's pull (its decision goes into the record); none, with the reason, when
  /// there is no wrinkle or the simulator failed on every candidate.
  std::optional<Action> look_ahead(const EpisodeObservation& o, int iteration, EpisodeRecord& record,
                                   std::string& halt_reason) {
    LookaheadDecision decision = lookahead_->decide(sim_->state(), o.perception, iteration);
    std::optional<Action> action;
    if (decision.candidates.empty()) halt_reason = "no wrinkle";
    else if (decision.chosen < 0) halt_reason = "simulation failed on every look-ahead candidate";
    else action = decision.candidates[size_t(decision.chosen)].action;
    record.lookahead = std::move(decision);
    return action;
  }

  /// The look-ahead's executed pull as this iteration's.
  void adopt(LookaheadExecution executed, EpisodeRecord& record, EpisodeResult& result) {
    time_offset_ += sim_->time();
    sim_ = std::move(executed.sim);
    record.drag_distance_m = executed.dragged;
    record.outcome = executed.outcome;
    record.settled = executed.settled;
    record.wall_s.execute = 0.0;  // spent in the decision (wall_s.plan)
    record.wall_s.settle = 0.0;
    ++result.actions;
  }

  /// A fresh simulator from `state`, its clock continuing the episode's.
  void restart_simulator(const ClothState& state) {
    time_offset_ += sim_->time();
    sim_ = make_simulator(scene_, state);
  }

  void start_video() {
    video_.emplace(options_.out_dir / "video.mp4", camera_, table_top_in_world(scene_));
    video_->clock().next_due_s = sim_time();
    record_frame_ = [this](const ClothSimulator& s) {
      const int due = video_->clock().frames_due(time_offset_ + s.time());
      if (due > 0) video_->add(depth_camera_.picture(s.state().mesh), due);
    };
  }

  double sim_time() const { return failed_at_time_ >= 0 ? failed_at_time_ : time_offset_ + sim_->time(); }

  static void print_progress(const EpisodeRecord& r, const std::string& halt_reason) {
    const Flatness& f = r.flatness;
    spdlog::info("iteration {:2d}: global {:.3f}{}  local {:.0f}  coverage {:.3f}  wrinkles {}{}", r.iteration,
                 f.global.raw, f.global.normalised ? fmt::format(" ({:.0f} %)", *f.global.normalised) : "",
                 f.local ? f.local->raw : 0.0, f.coverage.raw, r.wrinkles,
                 halt_reason.empty() ? "" : "  -> halt: " + halt_reason);
  }

  const Scene& scene_;
  const EpisodeOptions& options_;
  Camera camera_;
  DepthCamera depth_camera_;
  std::unique_ptr<ClothSimulator> sim_;
  PerceptionOptions perception_options_;
  std::optional<Lookahead> lookahead_;       ///< method lookahead
  std::optional<EpisodeVideo> video_;
  std::optional<EpisodeRecorder> recorder_;  ///< --record: episode.h5
  ClothState observed_state_;                ///< --record: the state the last observation saw
  cv::Mat3b observed_rgb_;                   ///< --record: its RGB picture
  StepObserver record_frame_;   ///< adds video frames while the simulator steps (empty: no video)
  double failed_at_time_ = -1;  ///< simulated time of a pull that failed (the simulator restarts)
  double time_offset_ = 0;      ///< simulated time before the current simulator was made (s)
};

}  // namespace

PullOutcome grasp_outcome(const ClothState& before, const ClothState& after, const std::vector<int>& grasped,
                          const Action& action, const std::optional<double>& dragged) {
  PullOutcome outcome;
  if (grasped.empty()) return outcome;
  Eigen::Vector3d travel = Eigen::Vector3d::Zero();
  for (int i : grasped) travel += after.mesh.positions[size_t(i)] - before.mesh.positions[size_t(i)];
  outcome.grasp_travel = travel.head<2>() / double(grasped.size());
  if (dragged) outcome.grasp_error_m = (outcome.grasp_travel - *dragged * action.direction).norm();
  return outcome;
}

EpisodeObservation observe(const ClothState& state, DepthCamera& depth_camera,
                           const PerceptionOptions& perception_options, std::uint64_t noise_seed, double& render_s) {
  EpisodeObservation o;
  const auto t0 = Clock::now();
  o.depth = depth_camera.sense(state.mesh, noise_seed);
  render_s = seconds_since(t0);
  // The same perception as calibrate (scene_perception_options): the local flatness index
  // always comes from the geometry-based analysis (paper §4.2), so every method is measured
  // the same way; the clustering method plans on its own wrinkles.
  o.perception = perceive(o.depth, depth_camera.camera(), perception_options);
  o.coverage_mesh = coverage_from_mesh(state.mesh, perception_options.flat_area_m2);
  return o;
}

std::optional<Action> plan_action(const Scene& scene, PlannerMethod method, const Perception& perception,
                                  int iteration) {
  const HeightMap& map = perception.height_map;
  switch (method) {
    case PlannerMethod::random: return plan_random(map, scene.planner, scene.sim.seed * 1000003u + unsigned(iteration));
    case PlannerMethod::corner: return plan_corner(map, scene.planner);
    // Without the simulator (e.g. FlattenEnv's "anything left to pull?") the look-ahead's
    // candidates reduce to the geometry heuristic's pull; episodes use app/lookahead.h.
    case PlannerMethod::lookahead: return plan_heuristic(map, perception.wrinkles, scene.planner, PlannerMethod::geometry);
    case PlannerMethod::geometry:
    case PlannerMethod::clustering: break;
  }
  return plan_heuristic(map, perception.wrinkles, scene.planner, method);
}

bool target_reached(const Scene& scene, const Flatness& flatness) {
  const FlatnessValue& global = flatness.global;
  const auto& target = scene.planner.halt_global_flatness;
  return target && global.normalised && *global.normalised >= *target;
}

std::optional<double> execute_pull(ClothSimulator& sim, const Scene& scene, const Action& action,
                                   const StepObserver& observer) {
  const double thickness = scene.cloth.thickness;
  if (scene.planner.mode == PullMode::force) {
    const Eigen::Vector3d force(action.force * action.direction.x(), action.force * action.direction.y(), 0);
    execute_force(sim, scene.gripper, thickness, action.grasp_xy, force, scene.gripper.force_duration, observer);
    return std::nullopt;
  }
  // The drag shortened so the gripper stops kWorkspaceMargin inside the table top: like a robot
  // at a real table, the executor never pulls the cloth off it (the planner does not know the
  // table's extent; it keeps the same margin inside the table the camera sees).
  const Eigen::Vector2d& from = action.grasp_xy;
  const double distance = Table(scene.table).distance_inside({from.x(), from.y(), 0.0},
                                                             {action.direction.x(), action.direction.y(), 0.0},
                                                             action.distance);
  execute_drag(sim, scene.gripper, thickness, from, action.lift.value_or(scene.gripper.lift_height),
               distance * action.direction, observer);
  return distance;
}

EpisodeResult run_episode(const Scene& scene, const ClothState& initial, const EpisodeOptions& options) {
  const auto start = Clock::now();
  std::filesystem::create_directories(options.out_dir);
  remove_stale_temporaries(options.out_dir);  // e.g. the partial video of a killed run
  EpisodeRun run(scene, initial, options);
  EpisodeResult result;
  for (int iteration = 0;; ++iteration) {
    EpisodeRecord record;
    EpisodeObservation o = run.observe(iteration, record);
    const std::optional<Action> action = run.decide(o, iteration, record, result.halt_reason);
    run.show(o, action, iteration);
    // The analyses' images (curvatures, shapes, masks, clusters: about 10 MB at 640 × 480) are
    // not needed by the pull, the settle or the log: the wrinkles and flatness are kept apart.
    o.perception.geometry.reset();
    o.perception.clustering.reset();
    const bool pulled = action && run.execute(*action, record, result);
    run.log(o, std::move(record), result, !pulled);
    if (!pulled) break;
  }
  run.finish(result, start);
  return result;
}

nlohmann::json episode_summary(const Scene& scene, const EpisodeOptions& options, const EpisodeResult& result) {
  nlohmann::json summary = {{"method", std::string(name_of(options.method))},
                            {"scene", scene.source},
                            {"iterations", result.actions},
                            {"halt_reason", result.halt_reason},
                            {"sim_time_s", result.sim_time_s},
                            {"wall_s", result.wall_s}};
  if (!options.planner_sets.empty()) summary["planner_sets"] = options.planner_sets;
  if (!result.log.empty()) {
    summary["start"] = flatness_json(result.log.front().flatness);
    summary["end"] = flatness_json(result.log.back().flatness);
    summary["coverage_mesh_start"] = result.log.front().coverage_mesh;
    summary["coverage_mesh_end"] = result.log.back().coverage_mesh;
  }
  const PullTally pulls = tally_pulls(result.log);
  summary["pulls"] = {{"improved", pulls.improved}, {"wasted", pulls.wasted},   {"setback", pulls.setback},
                      {"harmful", pulls.harmful},   {"unknown", pulls.unknown}};
  return summary;
}

}  // namespace clothloop::app
