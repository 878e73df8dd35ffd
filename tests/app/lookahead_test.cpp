// Issue 15 item 3: the look-ahead planner. "Look-ahead picks the best of candidates whose
// outcomes are known": a flat cloth with one fold of known slack, where only the pull that takes
// that slack out flattens it; its decision does not depend on the thread count; an episode
// executes exactly what it predicted and logs what it tried.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "app/episode.h"
#include "app/lookahead.h"
#include "app/scene_perception.h"
#include "app/scene_camera.h"
#include "clothloop/core/errors.h"
#include "clothloop/sim/simulator.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

// The fold: a tent standing across the cloth, its flanks kTentFlank long over a base of
// kTentBase, so it holds s = 2·flank − base of extra cloth (3.2 cm); wherever it settles, that
// slack stays between the cloth's borders until a pull across the fold takes it out.
constexpr double kTentHeight = 0.03, kTentBase = 0.04;
const double kTentFlank = std::hypot(kTentBase / 2, kTentHeight);
const double kSlack = 2 * kTentFlank - kTentBase;

/// A 0.3 m cloth of 24 × 24 nodes; every heuristic pull is exactly the fold's slack long
/// (pull_min = pull_max), so the factors of lookahead_distances are fractions of the slack.
/// The drag lifts only 5 mm: lifted 5 cm (the default), the pulled side leaves the table and
/// the tent springs flat under any pull, so every candidate would flatten it.
Scene fold_scene() {
  Scene scene = parse_scene(
      "cloth: {resolution: [24, 24], size: [0.3, 0.3]}\n"
      "sim: {settle_max_time: 1.5, seed: 4}\n"
      "gripper: {lift_height: 0.005}\n"
      "planner: {lookahead_candidates: 3, lookahead_distances: [0.1, 0.25, 1.0]}\n",
      "<fold scene>");
  scene.planner.pull_min = scene.planner.pull_max = kSlack;
  return scene;
}

/// The flat cloth with the tent across it (along x) at rest coordinate y = `at`, let settle.
ClothState folded_cloth(const Scene& scene, double at) {
  ClothState state = flat_cloth(scene, 0.0);
  const int rows = state.mesh.rows, cols = state.mesh.cols;
  const double dy = state.rest_spacing[1], a = kTentFlank, half = kTentBase / 2;
  for (int r = 0; r < rows; ++r) {
    const double t = (r - (rows - 1) / 2.0) * dy;  // rest coordinate across the fold
    const double foot = at - a, u = t - foot;    // u: arc length from the tent's near foot
    double y = t, z = 0;
    if (u >= 2 * a) y = t - (2 * a - kTentBase);  // beyond the tent: moved in by the slack
    else if (u > a) y = foot + half + (u - a) * half / a, z = kTentHeight * (2 * a - u) / a;
    else if (u > 0) y = foot + u * half / a, z = kTentHeight * u / a;
    for (int c = 0; c < cols; ++c) {
      Eigen::Vector3d& p = state.mesh.positions[size_t(r * cols + c)];
      p.y() = y;
      p.z() += z;
    }
  }
  auto sim = make_simulator(scene, state);
  settle(*sim, scene.sim);
  return sim->state();
}

struct Observed {
  Scene scene;
  ClothState state;
  app::EpisodeObservation observation;
  PerceptionOptions options;
};

const Observed& fold() {
  static const Observed* observed = [] {
    auto* o = new Observed{fold_scene(), {}, {}, {}};
    o->state = folded_cloth(o->scene, 0.02);
    o->options = app::scene_perception_options(o->scene, WrinkleMethod::geometry);
    app::DepthCamera camera(o->scene, app::scene_camera(o->scene));
    double render_s = 0;
    o->observation = app::observe(o->state, camera, o->options, app::sensor_noise_seed(o->scene.sim.seed, 0), render_s);
    return o;
  }();
  return *observed;
}

void print(const app::LookaheadDecision& d) {
  for (size_t k = 0; k < d.candidates.size(); ++k) {
    const auto& c = d.candidates[k];
    std::cout << "candidate " << k << ": wrinkle " << c.action.wrinkle_rank << " factor " << c.distance_factor
              << " distance " << c.action.distance << " m, direction " << c.action.direction.transpose()
              << ": global " << (c.predicted ? c.predicted->global.raw : NAN) << " coverage "
              << (c.predicted ? c.predicted->coverage.raw : NAN) << (int(k) == d.chosen ? "  <- chosen" : "") << "\n";
  }
}

TEST(Lookahead, PicksThePullThatTakesOutTheFoldsSlack) {
  const Observed& f = fold();
  ASSERT_FALSE(f.observation.perception.wrinkles.empty()) << "the fold must be seen";
  app::Lookahead lookahead(f.scene, f.options, 2);
  const app::LookaheadDecision d = lookahead.decide(f.state, f.observation.perception, 0);
  print(d);
  std::cout << "start: global " << f.observation.perception.flatness.global.raw << " coverage "
            << f.observation.perception.flatness.coverage.raw << "; decision " << d.cpu_s << " s CPU\n";
  ASSERT_GE(d.chosen, 0);
  const auto& chosen = d.candidates[size_t(d.chosen)];
  // The chosen pull is the fold's own at the full slack, across the fold (along y)...
  EXPECT_EQ(chosen.distance_factor, 1.0);
  EXPECT_NEAR(chosen.action.distance, kSlack, 1e-12);
  EXPECT_GT(std::abs(chosen.action.direction.y()), 0.9);
  // ...the best prediction of all, by a margin over every pull that leaves the fold in.
  for (size_t k = 0; k < d.candidates.size(); ++k) {
    ASSERT_TRUE(d.candidates[k].predicted) << k;
    if (int(k) == d.chosen) continue;
    EXPECT_LE(chosen.predicted->global.raw, d.candidates[k].predicted->global.raw) << k;
  }
  // It flattens: global flatness (raw entropy, lower = flatter) well below the folded start,
  // and coverage near the flat cloth's.
  EXPECT_LT(chosen.predicted->global.raw, 0.5 * f.observation.perception.flatness.global.raw);
  EXPECT_GT(chosen.predicted->coverage.raw, 0.97);
}

void expect_identical(const app::LookaheadDecision& a, const app::LookaheadDecision& b) {
  ASSERT_EQ(a.candidates.size(), b.candidates.size());
  EXPECT_EQ(a.chosen, b.chosen);
  for (size_t k = 0; k < a.candidates.size(); ++k) {
    ASSERT_TRUE(a.candidates[k].predicted && b.candidates[k].predicted) << k;
    const Flatness &x = *a.candidates[k].predicted, &y = *b.candidates[k].predicted;
    EXPECT_EQ(x.global.raw, y.global.raw) << k;  // exact, not near
    EXPECT_EQ(x.coverage.raw, y.coverage.raw) << k;
    ASSERT_TRUE(x.local && y.local);
    EXPECT_EQ(x.local->raw, y.local->raw) << k;
    EXPECT_EQ(a.candidates[k].coverage_mesh, b.candidates[k].coverage_mesh) << k;
  }
}

TEST(Lookahead, DecisionIsBitIdenticalForOneAndTwoThreads) {
  const Observed& f = fold();
  app::Lookahead one(f.scene, f.options, 1), two(f.scene, f.options, 2);
  const app::LookaheadDecision a = one.decide(f.state, f.observation.perception, 0);
  const app::LookaheadDecision b = two.decide(f.state, f.observation.perception, 0);
  EXPECT_EQ(a.threads, 1);
  EXPECT_EQ(b.threads, 2);
  expect_identical(a, b);

  // A crumpled 16 × 16 cloth and the default K and factors (3 × 0.5, 1, 2): more candidates
  // than threads, outcomes that differ, and the same results in a second decision on two threads.
  const Scene scene = parse_scene("cloth: {resolution: [16, 16], size: [0.3, 0.3]}\nsim: {settle_max_time: 1.0}\n",
                                  "<crumpled scene>");
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  crumple(*sim, scene, 2, 6);
  const ClothState crumpled = sim->state();
  app::DepthCamera camera(scene, app::scene_camera(scene));
  double render_s = 0;
  const auto o = app::observe(crumpled, camera, f.options, 1, render_s);
  app::Lookahead serial(scene, f.options, 1), parallel(scene, f.options, 2);
  const app::LookaheadDecision c = serial.decide(crumpled, o.perception, 3);
  const app::LookaheadDecision d = parallel.decide(crumpled, o.perception, 3);
  const app::LookaheadDecision e = parallel.decide(crumpled, o.perception, 3);
  std::cout << "crumpled cloth:\n";
  print(c);
  EXPECT_GE(c.candidates.size(), 4u);
  expect_identical(c, d);
  expect_identical(d, e);
}

TEST(Lookahead, TiesGoToCoverageThenToTheEarlierCandidate) {
  std::vector<app::LookaheadCandidate> c(4);
  const auto with = [](double global, double coverage) {
    Flatness f;
    f.global = {0.5, global};
    f.coverage = {coverage, std::nullopt};
    return f;
  };
  c[0].predicted = with(90.0, 0.95);
  c[1].predicted = with(100.0, 0.96);  // clamped at 100 %: a tie with c[2] and c[3]
  c[2].predicted = with(100.0, 0.99);
  c[3].predicted = with(100.0, 0.99);
  EXPECT_EQ(app::best_candidate(c), 2);
  c[2].predicted.reset();  // a candidate the simulator failed on is never chosen
  EXPECT_EQ(app::best_candidate(c), 3);
  EXPECT_EQ(app::best_candidate({}), -1);
}

// The episode adopts the chosen candidate's simulator (or, with a video, runs the pull again
// on a fresh one from the same state), so the next record reads exactly what the look-ahead
// predicted; the log says what it tried.
TEST(Lookahead, EpisodeExecutesWhatItPredictedAndLogsItsCandidates) {
  const Observed& f = fold();
  Scene scene = f.scene;
  scene.planner.max_iterations = 1;
  app::EpisodeOptions options;
  options.method = PlannerMethod::lookahead;
  options.out_dir = testing::scratch_dir();
  options.quiet = true;
  app::EpisodeOptions with_video = options;
  with_video.out_dir /= "video";
  with_video.video = true;
  const app::EpisodeResult filmed = app::run_episode(scene, f.state, with_video);
  const app::EpisodeResult result = app::run_episode(scene, f.state, options);
  ASSERT_EQ(filmed.log.size(), 2u);
  EXPECT_TRUE(std::filesystem::exists(with_video.out_dir / "video.mp4"));
  ASSERT_EQ(result.log.size(), 2u);
  const app::EpisodeRecord& first = result.log[0];
  ASSERT_TRUE(first.lookahead && first.action);
  const auto& d = *first.lookahead;
  ASSERT_GE(d.chosen, 0);
  const auto& chosen = d.candidates[size_t(d.chosen)];
  EXPECT_EQ(first.action->action.method, PlannerMethod::lookahead);
  EXPECT_EQ(first.action->action.distance, chosen.action.distance);
  EXPECT_EQ(result.log[1].flatness.global.raw, chosen.predicted->global.raw);
  EXPECT_EQ(result.log[1].flatness.coverage.raw, chosen.predicted->coverage.raw);
  EXPECT_EQ(result.log[1].coverage_mesh, chosen.coverage_mesh);
  EXPECT_GT(result.log[1].sim_time_s, 0.0);
  EXPECT_EQ(filmed.log[1].flatness.global.raw, chosen.predicted->global.raw);  // re-executed: the same
  EXPECT_EQ(filmed.log[1].flatness.coverage.raw, chosen.predicted->coverage.raw);
  EXPECT_EQ(filmed.log[1].sim_time_s, result.log[1].sim_time_s);
  ASSERT_TRUE(first.outcome && filmed.log[0].outcome);
  EXPECT_EQ(first.outcome->grasp_travel, filmed.log[0].outcome->grasp_travel);
  EXPECT_EQ(first.drag_distance_m, filmed.log[0].drag_distance_m);

  // log.jsonl holds the decision and reads back as written.
  const auto log = app::read_episode_log(options.out_dir / "log.jsonl");
  ASSERT_TRUE(log[0].lookahead);
  EXPECT_EQ(log[0].lookahead->chosen, d.chosen);
  EXPECT_EQ(log[0].lookahead->threads, d.threads);
  ASSERT_EQ(log[0].lookahead->candidates.size(), d.candidates.size());
  for (size_t k = 0; k < d.candidates.size(); ++k) {
    EXPECT_EQ(log[0].lookahead->candidates[k].distance_factor, d.candidates[k].distance_factor);
    EXPECT_EQ(log[0].lookahead->candidates[k].action.wrinkle_rank, d.candidates[k].action.wrinkle_rank);
    EXPECT_EQ(log[0].lookahead->candidates[k].predicted->global.raw, d.candidates[k].predicted->global.raw);
  }
  EXPECT_FALSE(log[1].lookahead);  // the halting record tried nothing
}

/// A flat 1 mm cloth over pixels [u0, u1] × [v0, v1] of the default camera, no wrinkle found.
Perception flat_cloth_seen(int u0, int u1, int v0, int v1) {
  Perception p;
  HeightMap& map = p.height_map;
  map.camera = Camera::looking_down(1.0);
  map.table.normal = {0, 0, -1};
  map.table.offset = -1.0;
  map.mm_per_px = 1000.0 / 525.0;
  map.height_mm = cv::Mat1f(480, 640, 0.0f);
  map.mask = cv::Mat1b(480, 640, uchar(0));
  map.height_mm(cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1)).setTo(1.0f);
  map.mask(cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1)).setTo(255);
  return p;
}

TEST(Lookahead, WithNoWrinkleItTriesOnlyTheRecentringOfAClothOutOfView) {
  const Scene scene = default_scene();
  EXPECT_TRUE(app::lookahead_candidates(scene, flat_cloth_seen(170, 470, 90, 390)).empty());  // halts
  // Cut by the image's top edge: the geometry planner's recentring pull is the one candidate.
  const Perception cut = flat_cloth_seen(170, 470, 0, 200);
  const auto candidates = app::lookahead_candidates(scene, cut);
  ASSERT_EQ(candidates.size(), 1u);
  const Action planned = *plan_heuristic(cut.height_map, {}, scene.planner, PlannerMethod::geometry);
  EXPECT_EQ(candidates[0].action.method, PlannerMethod::lookahead);
  EXPECT_EQ(candidates[0].action.wrinkle_rank, 0);
  EXPECT_EQ(candidates[0].action.grasp_xy, planned.grasp_xy);
  EXPECT_EQ(candidates[0].action.direction, planned.direction);
  EXPECT_EQ(candidates[0].action.distance, planned.distance);
}

TEST(Lookahead, SceneKeysAreValidatedNamingTheKey) {
  const Scene defaults = default_scene();
  EXPECT_EQ(defaults.planner.lookahead_candidates, 3);
  EXPECT_EQ(defaults.planner.lookahead_distances, (std::vector<double>{0.5, 1.0, 2.0}));
  EXPECT_EQ(parse_choice<PlannerMethod>("lookahead", "method"), PlannerMethod::lookahead);
  const auto message = [](const std::string& yaml) {
    try {
      parse_scene(yaml, "s.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("planner: {lookahead_candidates: 0}").find("'lookahead_candidates' must be in [1, 10]"),
            std::string::npos);
  for (const char* bad : {"[]", "[1.0, -0.5]", "[0, 1]", "[5]", "[1, 1, 1, 1, 1, 1, 1, 1, 1]", "1.0", "[.nan]"})
    EXPECT_NE(message(std::string("planner: {lookahead_distances: ") + bad + "}").find("'lookahead_distances'"),
              std::string::npos) << bad << ": " << message(std::string("planner: {lookahead_distances: ") + bad + "}");
  EXPECT_NE(message("planner: {lookahead_threads: 0}").find("'lookahead_threads' must be in [1, 64]"),
            std::string::npos);
  EXPECT_EQ(message("planner: {method: lookahead, lookahead_distances: [0.3, 1, 3]}"), "accepted");
}

}  // namespace
}  // namespace clothloop
