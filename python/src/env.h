// FlattenEnv: the flattening episode (app/episode.h) as a Gymnasium-style environment. It runs
// the episode's own stages (app::observe, app::execute_pull, app::target_reached, the scene's
// perception options and depth camera), so a Python loop over it does what `clothloop run` does.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "app/depth_camera.h"
#include "app/episode.h"
#include "convert.h"

namespace clothloop::python {

/// The flatness index a reward follows.
enum class RewardIndex { coverage, global, local };

/// One simulated cloth on the scene's table seen by the scene's depth camera. Not thread-safe:
/// one thread at a time per environment.
class FlattenEnv {
 public:
  FlattenEnv(const PyScene& scene, const std::string& backend, int max_steps, const std::string& reward);
  ~FlattenEnv();  // in env.cpp, where Video is complete
  FlattenEnv(const FlattenEnv&) = delete;
  FlattenEnv& operator=(const FlattenEnv&) = delete;

  /// Starts an episode (see docs/python.md). `seed` drives crumpling, sensor noise and the
  /// random planner; unset: the scene's sim.seed on the first reset, then one more each reset.
  /// `options`: "state" (path or ClothState) or "drops" (grasp-and-drops of the flat cloth).
  py::tuple reset(std::optional<std::uint64_t> seed, const py::object& options);
  /// One pull, then settling. Returns (obs, reward, terminated, truncated, info).
  py::tuple step(const py::object& action);

  PyClothState get_state() const;
  /// Restores `state` exactly: the simulator is made afresh from it (so two branches from one
  /// state have identical futures) and the camera looks again.
  py::tuple set_state(const PyClothState& state);

  py::array_t<std::uint8_t> render();
  void start_video(const std::filesystem::path& path);
  void stop_video();

  py::array_t<double> action_low() const;
  py::array_t<double> action_high() const;
  py::dict observation_shapes() const;
  const PyScene& scene() const { return scene_; }
  int steps() const { return steps_; }
  int max_steps() const { return max_steps_; }
  /// The perception of the current observation, for clothloop.plan().
  PyPerception perception() const;

 private:
  struct Video;
  /// Renders and perceives the current state (GIL released by the caller).
  void look();
  py::dict observation() const;
  py::dict info() const;
  /// The reward index's normalised value (%); InputError if the scene lacks its calibration.
  double reward_value(const Flatness& flatness) const;
  Action parse_action(const py::object& action) const;
  void require_episode() const;

  PyScene scene_;
  int max_steps_;
  RewardIndex reward_;
  Camera camera_;
  std::unique_ptr<app::DepthCamera> depth_camera_;
  PerceptionOptions perception_options_;
  Scene episode_scene_;  ///< scene_ with sim.seed = the episode's seed
  std::unique_ptr<ClothSimulator> sim_;
  double time_offset_s_ = 0.0;  ///< simulated time of the state the simulator was made from
  std::optional<std::uint64_t> last_seed_;
  std::optional<int> crumple_drops_;  ///< drops the last reset made (none: it started from a given state)
  bool crumple_reached_ = true;       ///< ... and whether they reached options['until_flatness']
  app::EpisodeObservation obs_;
  cv::Mat3b rgb_;
  int steps_ = 0;
  bool settled_ = true;
  std::optional<double> drag_distance_m_;
  bool needs_reset_ = true;
  double core_wall_s_ = 0.0;  ///< wall time of the last reset/step/set_state inside C++, without the GIL (s)
  std::unique_ptr<Video> video_;
};

}  // namespace clothloop::python
