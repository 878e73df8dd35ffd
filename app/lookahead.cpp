#include "app/lookahead.h"

#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <numeric>
#include <stdexcept>
#include <thread>

#include "app/episode.h"
#include "app/scene_camera.h"
#include "clothloop/core/errors.h"
#include "clothloop/planner/planner.h"
#include "clothloop/sim/simulator.h"

namespace clothloop::app {
namespace {

/// CPU time of the whole process (s): the candidate threads and llvmpipe's rasteriser threads.
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

/// `base` with its size scaled by `factor`: the drag distance and, for force-mode execution,
/// the force within its bounds. The image end point (overlays only) moves along in proportion.
Action scaled_pull(const Action& base, double factor, const PlannerParams& params) {
  Action a = base;
  a.distance = factor * base.distance;
  a.force = std::clamp(factor * base.force, params.force_min, params.force_max);
  const double along = base.distance > 0 ? a.distance / base.distance : 1.0;
  a.pull_end_px = base.grasp_px + along * (base.pull_end_px - base.grasp_px);
  return a;
}

/// Two pulls that grasp within kSamePullPx of each other in the same direction (within
/// kSamePullCos) with the same size: one outcome.
constexpr double kSamePullPx = 2.0, kSamePullCos = 0.9962;  // 2 px, 5°
bool same_pull(const Action& a, const Action& b) {
  return (a.grasp_px - b.grasp_px).norm() <= kSamePullPx && a.direction.dot(b.direction) >= kSamePullCos &&
         std::abs(a.distance - b.distance) <= 1e-3 * std::max(a.distance, b.distance);
}

/// Higher is flatter: normalised global flatness (%) when calibrated, else minus the raw
/// entropy (nats; more wrinkled cloth has more spread normals).
double global_score(const Flatness& f) { return f.global.normalised ? *f.global.normalised : -f.global.raw; }
double coverage_score(const Flatness& f) { return f.coverage.normalised ? *f.coverage.normalised : f.coverage.raw; }

bool flatter(const Flatness& a, const Flatness& b) {
  const double ga = global_score(a), gb = global_score(b);
  if (ga != gb) return ga > gb;
  return coverage_score(a) > coverage_score(b);
}

}  // namespace

std::vector<LookaheadCandidate> lookahead_candidates(const Scene& scene, const Perception& perception) {
  const std::vector<Wrinkle>& wrinkles = perception.wrinkles;
  std::vector<size_t> by_score(wrinkles.size());
  std::iota(by_score.begin(), by_score.end(), size_t(0));
  std::stable_sort(by_score.begin(), by_score.end(),
                   [&](size_t a, size_t b) { return wrinkles[a].score > wrinkles[b].score; });
  const PlannerParams& params = scene.planner;
  std::vector<LookaheadCandidate> candidates;
  std::vector<Action> bases;
  for (size_t k = 0; k < by_score.size() && bases.size() < size_t(params.lookahead_candidates); ++k) {
    // "As the geometry planner would make it": the heuristic on this wrinkle alone (its nearer
    // bisector border first, the farther one if the pull leaves the workspace).
    std::optional<Action> base =
        plan_heuristic(perception.height_map, {wrinkles[by_score[k]]}, params, PlannerMethod::geometry);
    // Pieces of one ridge share its bisector and so its pull: simulating that pull twice
    // would teach nothing, so the next wrinkle takes the place.
    if (!base || std::any_of(bases.begin(), bases.end(), [&](const Action& b) { return same_pull(b, *base); }))
      continue;
    bases.push_back(*base);
    base->method = PlannerMethod::lookahead;
    base->wrinkle_rank = int(by_score[k]) + 1;
    for (double factor : params.lookahead_distances) {
      LookaheadCandidate c;
      c.action = scaled_pull(*base, factor, params);
      c.distance_factor = factor;
      candidates.push_back(c);
    }
  }
  // No wrinkle: the heuristic's pull without one, if any (the recentring of a cloth that runs
  // out of the workspace, docs/flattening.md), is the one candidate, as the geometry planner's.
  if (wrinkles.empty()) {
    if (std::optional<Action> back = plan_heuristic(perception.height_map, {}, params, PlannerMethod::geometry)) {
      LookaheadCandidate c;
      c.action = *back;
      c.action.method = PlannerMethod::lookahead;
      c.distance_factor = 1.0;
      candidates.push_back(c);
    }
  }
  return candidates;
}

int best_candidate(const std::vector<LookaheadCandidate>& candidates) {
  int best = -1;
  for (size_t k = 0; k < candidates.size(); ++k) {
    if (!candidates[k].predicted) continue;
    if (best < 0 || flatter(*candidates[k].predicted, *candidates[size_t(best)].predicted)) best = int(k);
  }
  return best;
}

Lookahead::Lookahead(const Scene& scene, const PerceptionOptions& perception_options, int threads)
    : scene_(scene), options_(perception_options), threads_(std::max(threads, 1)), cameras_(size_t(threads_)) {}

Lookahead::~Lookahead() = default;

LookaheadCandidate Lookahead::evaluate(const LookaheadCandidate& candidate, const ClothState& state, int slot,
                                       std::uint64_t noise_seed, LookaheadExecution& executed) {
  // Made here, in the thread that uses it: an OSMesa context per thread slot (a Renderer is
  // used by one thread at a time, docs/rendering.md).
  std::unique_ptr<DepthCamera>& camera = cameras_[size_t(slot)];
  if (!camera) camera = std::make_unique<DepthCamera>(scene_, scene_camera(scene_));
  LookaheadCandidate out = candidate;
  try {
    // The same calls, in the same order, as EpisodeRun::execute on a fresh simulator from the
    // same state, so the pull re-executed there (with a video) has exactly this outcome.
    std::unique_ptr<ClothSimulator> sim = make_simulator(scene_, state);
    const Action& a = candidate.action;
    const std::vector<int> grasped = nodes_to_grasp(state, a.grasp_xy, scene_.gripper.radius, scene_.cloth.thickness);
    executed.dragged = execute_pull(*sim, scene_, a);
    executed.outcome = grasp_outcome(state, sim->state(), grasped, a, executed.dragged);
    executed.settled = settle(*sim, scene_.sim).settled;
    double render_s = 0;
    const EpisodeObservation o = observe(sim->state(), *camera, options_, noise_seed, render_s);
    out.predicted = o.perception.flatness;
    out.coverage_mesh = o.coverage_mesh;
    executed.sim = std::move(sim);
  } catch (const SimulationError& e) {
    out.error = e.what();
  }
  return out;
}

LookaheadDecision Lookahead::decide(const ClothState& state, const Perception& perception, int iteration) {
  LookaheadDecision d;
  d.candidates = lookahead_candidates(scene_, perception);
  executed_.clear();
  executed_.resize(d.candidates.size());
  chosen_ = -1;
  d.threads = std::clamp(int(d.candidates.size()), 1, threads_);
  const double cpu_start = process_cpu_seconds();
  const std::uint64_t noise_seed = sensor_noise_seed(scene_.sim.seed, iteration + 1);
  // Each thread takes the next untried candidate and writes its result at that candidate's
  // index; no thread reads another's simulator, camera or result.
  std::atomic<size_t> next{0};
  std::vector<std::exception_ptr> failures(size_t(d.threads));
  const auto work = [&](int slot) {
    try {
      for (size_t k; (k = next.fetch_add(1)) < d.candidates.size();)
        d.candidates[k] = evaluate(d.candidates[k], state, slot, noise_seed, executed_[k]);
    } catch (...) {
      failures[size_t(slot)] = std::current_exception();
      next = d.candidates.size();  // the others stop after their current candidate
    }
  };
  std::vector<std::thread> helpers;
  for (int slot = 1; slot < d.threads; ++slot) helpers.emplace_back(work, slot);
  work(0);  // this thread is slot 0
  for (std::thread& t : helpers) t.join();
  for (const std::exception_ptr& failure : failures)
    if (failure) std::rethrow_exception(failure);
  d.cpu_s = process_cpu_seconds() - cpu_start;
  d.chosen = chosen_ = best_candidate(d.candidates);
  // Only the chosen copy can become the episode's simulator.
  for (size_t k = 0; k < executed_.size(); ++k)
    if (int(k) != chosen_) executed_[k].sim.reset();
  return d;
}

LookaheadExecution Lookahead::take_chosen() {
  if (chosen_ < 0 || !executed_[size_t(chosen_)].sim) throw std::logic_error("look-ahead: no chosen pull to take");
  LookaheadExecution chosen = std::move(executed_[size_t(chosen_)]);
  chosen_ = -1;
  return chosen;
}

}  // namespace clothloop::app
