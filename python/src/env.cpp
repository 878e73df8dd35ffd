#include "env.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "app/crumpling.h"
#include "app/scene_camera.h"
#include "app/scene_perception.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/table.h"
#include "clothloop/render/video.h"

namespace clothloop::python {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

RewardIndex parse_reward(const std::string& name) {
  if (name == "coverage") return RewardIndex::coverage;
  if (name == "global") return RewardIndex::global;
  if (name == "local") return RewardIndex::local;
  throw InputError("reward: must be coverage, global or local, not '" + name + "'");
}

/// The action array's order and names, for messages: [x, y, dx, dy, distance].
constexpr const char* kActionFields[5] = {"grasp_xy[0]", "grasp_xy[1]", "direction[0]", "direction[1]", "distance"};

}  // namespace

/// Video of the environment: one OSMesa RGB frame per 1/20 s of simulated time, as the episode
/// video's first panel (app/episode.cpp) samples it.
struct FlattenEnv::Video {
  static constexpr double kFps = 20.0;
  Video(const std::filesystem::path& path, const Camera& camera)
      : recorder(path, kFps, cv::Size(camera.width, camera.height)) {
    clock.fps = kFps;
  }
  VideoRecorder recorder;
  FrameClock clock;
};

FlattenEnv::FlattenEnv(const PyScene& scene, const std::string& backend, int max_steps, const std::string& reward)
    : scene_(scene), max_steps_(max_steps), reward_(parse_reward(reward)) {
  if (max_steps < 1) throw InputError("max_steps: must be ≥ 1, not " + std::to_string(max_steps));
  scene_.scene.sim.backend = parse_choice<SimBackend>(backend, "backend");
  const Calibration& c = scene_.calibration;
  const bool calibrated = reward_ == RewardIndex::coverage ? bool(c.coverage)
                          : reward_ == RewardIndex::global ? bool(c.global)
                                                           : bool(c.local);
  if (!calibrated)
    throw InputError("reward: '" + reward + "' needs the scene's calibration of that index (" + scene_.scene.source +
                     " has none; run `clothloop calibrate` or pass Scene.with_calibration)");
  camera_ = app::scene_camera(scene_.scene);
  depth_camera_ = std::make_unique<app::DepthCamera>(scene_.scene, camera_);
  perception_options_ = app::scene_perception_options(
      scene_.scene, wrinkle_method_of(scene_.scene.planner.method), scene_.calibration);
  episode_scene_ = scene_.scene;
}

FlattenEnv::~FlattenEnv() = default;

void FlattenEnv::look() {
  double render_s = 0.0;
  obs_ = app::observe(sim_->state(), *depth_camera_, perception_options_,
                      app::sensor_noise_seed(episode_scene_.sim.seed, steps_), render_s);
  // The colour picture always comes from OSMesa (as the episode video's), whatever the depth source.
  depth_camera_->picture(sim_->state().mesh).rgb.copyTo(rgb_);
  if (video_) {
    const int due = video_->clock.frames_due(time_offset_s_ + sim_->time());
    for (int k = 0; k < due; ++k) video_->recorder.add_frame(rgb_);
  }
}

py::tuple FlattenEnv::reset(std::optional<std::uint64_t> seed, const py::object& options) {
  const std::uint64_t s = seed ? *seed : last_seed_ ? *last_seed_ + 1 : scene_.scene.sim.seed;
  std::optional<ClothState> given;
  std::optional<double> given_time;
  int drops = scene_.scene.crumple.drops;
  std::optional<double> until_flatness;
  std::optional<int> max_drops;
  if (!options.is_none()) {
    if (!py::isinstance<py::dict>(options)) throw InputError("options: must be a dict or None");
    for (const auto& [key, value] : options.cast<py::dict>()) {
      const std::string name = py::str(key);
      if (name == "state") {
        if (py::isinstance<PyClothState>(value)) {
          const auto& state = value.cast<const PyClothState&>();
          given = state.state;
          given_time = state.time_s;
        } else {
          given = load_state(path_of(value), ImportOptions{}, scene_.scene.cloth.mass, scene_.scene.cloth.thickness);
        }
      } else if (name == "drops") {
        if (!py::isinstance<py::int_>(value) || py::isinstance<py::bool_>(value))
          throw InputError("options['drops']: must be a whole number");
        drops = value.cast<int>();
        if (drops < 0 || drops > 20) throw InputError("options['drops']: must be in [0, 20], not " + std::to_string(drops));
      } else if (name == "until_flatness") {
        if (!(py::isinstance<py::int_>(value) || py::isinstance<py::float_>(value)) || py::isinstance<py::bool_>(value))
          throw InputError("options['until_flatness']: must be a number (normalised global flatness, %)");
        until_flatness = value.cast<double>();
        if (!(*until_flatness >= 0 && *until_flatness <= 100))
          throw InputError("options['until_flatness']: must be in [0, 100]");
      } else if (name == "max_drops") {
        if (!py::isinstance<py::int_>(value) || py::isinstance<py::bool_>(value))
          throw InputError("options['max_drops']: must be a whole number");
        max_drops = value.cast<int>();
        if (*max_drops < 1 || *max_drops > 100) throw InputError("options['max_drops']: must be in [1, 100]");
      } else {
        throw InputError("options: unknown key '" + name + "' (state, drops, until_flatness, max_drops)");
      }
    }
    const py::dict given_options = options.cast<py::dict>();
    if (given && (given_options.contains("drops") || until_flatness))
      throw InputError("options: give 'state' or 'drops' / 'until_flatness', not both");
    if (max_drops && !until_flatness) throw InputError("options['max_drops']: only with 'until_flatness'");
    if (max_drops && *max_drops < drops)
      throw InputError("options['max_drops']: below the drops (" + std::to_string(drops) + ")");
  }
  last_seed_ = s;
  episode_scene_ = scene_.scene;
  episode_scene_.sim.seed = s;
  needs_reset_ = true;
  {
    py::gil_scoped_release released;
    const auto start = Clock::now();
    if (!given) {
      // As `clothloop run` makes its start state: the flat cloth crumpled by its own simulator,
      // then a fresh simulator from the crumpled state.
      // With until_flatness, dropped again until the first observation reads at most that
      // (app/crumpling.h: the same reading as the observation below, for the geometry index).
      app::CrumpleResult crumpled = app::crumple_state(episode_scene_, drops, s, until_flatness,
                                                       max_drops.value_or(20),
                                                       until_flatness ? scene_.calibration : Calibration{});
      given = std::move(crumpled.state);
      given_time = 0.0;
      crumple_drops_ = crumpled.drops;
      crumple_reached_ = crumpled.reached;
    } else {
      crumple_drops_.reset();
    }
    sim_ = make_simulator(episode_scene_, *given);
    time_offset_s_ = given_time.value_or(0.0);
    steps_ = 0;
    settled_ = true;
    drag_distance_m_.reset();
    look();
    core_wall_s_ = seconds_since(start);
  }
  needs_reset_ = false;
  py::dict reset_info = info();
  if (crumple_drops_) reset_info["crumple"] = py::dict(py::arg("drops") = *crumple_drops_, py::arg("reached") = crumple_reached_);
  return py::make_tuple(observation(), reset_info);
}

py::tuple FlattenEnv::step(const py::object& action) {
  require_episode();
  const Action a = parse_action(action);
  const double before = reward_value(obs_.perception.flatness);
  try {
    py::gil_scoped_release released;
    const auto start = Clock::now();
    StepObserver frame;
    if (video_)
      frame = [this](const ClothSimulator& s) {
        const int due = video_->clock.frames_due(time_offset_s_ + s.time());
        if (due <= 0) return;
        const cv::Mat3b& rgb = depth_camera_->picture(s.state().mesh).rgb;
        for (int k = 0; k < due; ++k) video_->recorder.add_frame(rgb);
      };
    drag_distance_m_ = app::execute_pull(*sim_, episode_scene_, a, frame);
    settled_ = settle(*sim_, episode_scene_.sim, frame).settled;
    ++steps_;
    look();
    core_wall_s_ = seconds_since(start);
  } catch (const SimulationError&) {
    // The simulator is in an unphysical state: nothing more until reset() or set_state().
    needs_reset_ = true;
    throw;
  }
  const double reward = (reward_value(obs_.perception.flatness) - before) / 100.0;
  const bool terminated = app::target_reached(episode_scene_, obs_.perception.flatness) ||
                          !app::plan_action(episode_scene_, episode_scene_.planner.method, obs_.perception, steps_);
  const bool truncated = !terminated && steps_ >= max_steps_;
  return py::make_tuple(observation(), reward, terminated, truncated, info());
}

PyClothState FlattenEnv::get_state() const {
  require_episode();
  return {sim_->state(), time_offset_s_ + sim_->time()};
}

py::tuple FlattenEnv::set_state(const PyClothState& state) {
  if (!sim_) throw InputError("set_state: call reset() first (the episode's seed comes from it)");
  {
    py::gil_scoped_release released;
    const auto start = Clock::now();
    sim_ = make_simulator(episode_scene_, state.state);
    time_offset_s_ = state.time_s;
    look();
    core_wall_s_ = seconds_since(start);
  }
  needs_reset_ = false;
  return py::make_tuple(observation(), info());
}

py::array_t<std::uint8_t> FlattenEnv::render() {
  require_episode();
  return bgr_to_rgb_numpy(rgb_);
}

void FlattenEnv::start_video(const std::filesystem::path& path) {
  if (video_) throw InputError("start_video: a video is already being recorded; stop_video() first");
  video_ = std::make_unique<Video>(path, camera_);
  video_->clock.next_due_s = sim_ ? time_offset_s_ + sim_->time() : 0.0;
  if (sim_) video_->recorder.add_frame(rgb_);
  if (sim_) video_->clock.frames_due(video_->clock.next_due_s);
}

void FlattenEnv::stop_video() {
  if (!video_) return;
  std::unique_ptr<Video> video = std::move(video_);
  video->recorder.finish();
}

namespace {

/// Half extents (m) of the table top seen from above, along world x and y: the largest |x| and
/// |y| of its corners (a tilted table looks shorter along the tilt).
Eigen::Vector2d table_top_from_above(const TableParams& params) {
  const Table table(params);
  const Eigen::Vector3d centre = table.X_WT.translation();
  Eigen::Vector2d half(0, 0);
  const auto corners = table.corners_W();
  for (size_t k = 0; k < 4; ++k) half = half.cwiseMax((corners[k] - centre).head<2>().cwiseAbs());
  return half;
}

}  // namespace

py::array_t<double> FlattenEnv::action_low() const {
  const Eigen::Vector2d half = table_top_from_above(scene_.scene.table);
  py::array_t<double> low(5);
  const double values[5] = {-half.x(), -half.y(), -1.0, -1.0, 0.0};
  for (int k = 0; k < 5; ++k) low.mutable_at(k) = values[k];
  return low;
}

py::array_t<double> FlattenEnv::action_high() const {
  const Eigen::Vector2d half = table_top_from_above(scene_.scene.table);
  py::array_t<double> high(5);
  const double values[5] = {half.x(), half.y(), 1.0, 1.0, scene_.scene.planner.pull_max};
  for (int k = 0; k < 5; ++k) high.mutable_at(k) = values[k];
  return high;
}

py::dict FlattenEnv::observation_shapes() const {
  py::dict shapes;
  shapes["depth"] = py::make_tuple(camera_.height, camera_.width);
  shapes["rgb"] = py::make_tuple(camera_.height, camera_.width, 3);
  shapes["mask"] = py::make_tuple(camera_.height, camera_.width);
  return shapes;
}

PyPerception FlattenEnv::perception() const {
  require_episode();
  return {obs_.perception, to_string(perception_options_.method)};
}

py::dict FlattenEnv::observation() const {
  py::dict obs;
  obs["depth"] = depth_to_numpy(obs_.depth);
  obs["rgb"] = bgr_to_rgb_numpy(rgb_);
  obs["mask"] = mask_to_numpy(obs_.perception.height_map.mask);
  return obs;
}

py::dict FlattenEnv::info() const {
  py::dict info;
  info["flatness"] = flatness_to_python(obs_.perception.flatness);
  info["coverage_mesh"] = obs_.coverage_mesh;
  info["wrinkles"] = wrinkles_to_python(obs_.perception.wrinkles, obs_.perception.height_map);
  info["camera"] = camera_;
  info["sim_time_s"] = time_offset_s_ + sim_->time();
  info["settled"] = settled_;
  info["steps"] = steps_;
  info["seed"] = episode_scene_.sim.seed;
  info["drag_distance_m"] = drag_distance_m_ ? py::object(py::float_(*drag_distance_m_)) : py::object(py::none());
  info["perception"] = perception();
  info["core_wall_s"] = core_wall_s_;
  return info;
}

double FlattenEnv::reward_value(const Flatness& flatness) const {
  const std::optional<double> value = reward_ == RewardIndex::coverage ? flatness.coverage.normalised
                                      : reward_ == RewardIndex::global ? flatness.global.normalised
                                      : flatness.local                 ? flatness.local->normalised
                                                                       : std::nullopt;
  return value.value_or(0.0);  // the constructor made sure the index is calibrated
}

void FlattenEnv::require_episode() const {
  if (needs_reset_ || !sim_) throw InputError("call reset() first (or again, after a SimulationError)");
}

Action FlattenEnv::parse_action(const py::object& action) const {
  Action a;
  a.method = scene_.scene.planner.method;
  const PlannerParams& planner = scene_.scene.planner;
  std::optional<double> force;
  if (py::isinstance<py::dict>(action)) {
    const py::dict d = action.cast<py::dict>();
    bool has_xy = false, has_px = false, has_direction = false, has_distance = false;
    for (const auto& [key, value] : d) {
      const std::string name = py::str(key);
      if (name == "grasp_xy") a.grasp_xy = finite_pair(value, "action['grasp_xy']"), has_xy = true;
      else if (name == "grasp_px") a.grasp_px = finite_pair(value, "action['grasp_px']"), has_px = true;
      else if (name == "direction") a.direction = finite_pair(value, "action['direction']"), has_direction = true;
      else if (name == "distance") a.distance = finite_number(value, "action['distance']"), has_distance = true;
      else if (name == "force") force = finite_number(value, "action['force']");
      else if (name == "lift") a.lift = finite_number(value, "action['lift']");
      else if (name == "pull_end_px" || name == "method" || name == "wrinkle_rank") continue;  // plan()'s extras
      else throw InputError("action: unknown key '" + name + "' (grasp_xy or grasp_px, direction, distance, force, lift)");
    }
    if (!has_xy && !has_px) throw InputError("action: needs 'grasp_xy' (m) or 'grasp_px' (pixel)");
    if (!has_direction) throw InputError("action: needs 'direction'");
    if (!has_distance) throw InputError("action: needs 'distance' (m)");
    if (!has_xy) {
      // The grasp pixel's ray cut with the cloth surface seen there, as the planner maps its pixel.
      const HeightMap& map = obs_.perception.height_map;
      const int u = int(std::lround(a.grasp_px.x())), v = int(std::lround(a.grasp_px.y()));
      if (u < 0 || v < 0 || u >= map.height_mm.cols || v >= map.height_mm.rows)
        throw InputError("action['grasp_px']: (" + std::to_string(a.grasp_px.x()) + ", " + std::to_string(a.grasp_px.y()) +
                         ") is outside the " + std::to_string(map.height_mm.cols) + "×" +
                         std::to_string(map.height_mm.rows) + " image");
      const float h = map.height_mm(v, u);
      a.grasp_xy = pixel_to_world(map, a.grasp_px, std::isfinite(h) ? h : 0.0).head<2>();
    }
  } else {
    const auto array = py::array_t<double, py::array::forcecast>::ensure(action);
    if (!array || array.ndim() != 1 || array.shape(0) != 5)
      throw InputError("action: must be a dict or an array [x, y, dx, dy, distance] of 5 numbers");
    double values[5];
    for (int k = 0; k < 5; ++k) {
      values[k] = array.at(k);
      if (!std::isfinite(values[k])) throw InputError(std::string("action: ") + kActionFields[k] + " is not finite");
    }
    a.grasp_xy = {values[0], values[1]};
    a.direction = {values[2], values[3]};
    a.distance = values[4];
  }
  // Bounds: the table top (as the array's action_low/high) and [0, pull_max].
  const py::array_t<double> low = action_low(), high = action_high();
  for (int k = 0; k < 2; ++k)
    if (a.grasp_xy[k] < low.at(k) || a.grasp_xy[k] > high.at(k))
      throw InputError(std::string("action: ") + kActionFields[k] + " = " + std::to_string(a.grasp_xy[k]) +
                       " m is off the table (allowed [" + std::to_string(low.at(k)) + ", " +
                       std::to_string(high.at(k)) + "] m)");
  if (a.distance < 0 || a.distance > planner.pull_max)
    throw InputError("action: distance = " + std::to_string(a.distance) + " m is outside [0, planner.pull_max = " +
                     std::to_string(planner.pull_max) + "] m");
  if (a.lift && (*a.lift <= 0 || *a.lift > 0.5))
    throw InputError("action: lift = " + std::to_string(*a.lift) + " m is outside (0, 0.5] m");
  const double norm = a.direction.norm();
  if (!(norm > 1e-9)) throw InputError("action: direction must not be zero");
  // A unit direction (as plan() returns it) is used exactly as given, bit for bit.
  if (std::abs(norm - 1.0) > 1e-12) a.direction /= norm;
  if (force) {
    if (*force < 0 || *force > planner.force_max)
      throw InputError("action: force = " + std::to_string(*force) + " N is outside [0, planner.force_max = " +
                       std::to_string(planner.force_max) + "] N");
    a.force = *force;
  } else {
    // A pull given by its distance gets the force of that distance on the planner's linear scale.
    const double span = planner.pull_max - planner.pull_min;
    const double t = span > 0 ? std::clamp((a.distance - planner.pull_min) / span, 0.0, 1.0) : 1.0;
    a.force = planner.force_min + (planner.force_max - planner.force_min) * t;
  }
  return a;
}

}  // namespace clothloop::python
