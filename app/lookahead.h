// The look-ahead planner (`planner.method: lookahead`, issue 15 item 3): the simulator as the
// model. From the current state it tries the geometry heuristic's pulls for the top-K wrinkles
// at a few drag distances, each on its own copy of the simulated state (a fresh simulator made
// from the exact ClothState), lets each settle, renders and perceives the outcome as the next
// iteration would, and executes the best by predicted global flatness (ties by coverage).
// It is the upper bound that shows how much a perception-only planner leaves; it lives in app/
// because it needs the simulator and the renderer, which planner/ must never see.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "app/depth_camera.h"
#include "app/episode_log.h"
#include "clothloop/core/scene.h"
#include "clothloop/perception/perceive.h"
#include "clothloop/sim/cloth_state.h"
#include "clothloop/sim/simulator.h"

namespace clothloop::app {

/// The pulls to try on `perception` (geometry wrinkles): for each of the top
/// planner.lookahead_candidates wrinkles by score, the pull plan_heuristic makes for that
/// wrinkle alone (a wrinkle whose pull repeats an earlier one's, as two pieces of one ridge
/// do, is skipped for the next), at each factor of planner.lookahead_distances (its drag distance times the
/// factor; in force mode its force, within [force_min, force_max]). In that
/// order; predictions unset. With no wrinkle, only the pull plan_heuristic makes without one
/// (the recentring of a cloth running out of the workspace), or none.
std::vector<LookaheadCandidate> lookahead_candidates(const Scene& scene, const Perception& perception);

/// The index of the best candidate with a prediction: the highest global flatness (normalised
/// when calibrated, else the lowest raw entropy); equal values (normalised flatness clamps at
/// 100 %, so pulls that all flatten fully tie) are decided by the higher coverage, then by the
/// earlier candidate. −1 when no candidate has a prediction.
int best_candidate(const std::vector<LookaheadCandidate>& candidates);

/// A candidate pull as the look-ahead executed it: its simulator after the cloth settled, and
/// what EpisodeRun::execute records of a pull.
struct LookaheadExecution {
  std::unique_ptr<ClothSimulator> sim;  ///< made from the decision's state; its time() counts from then
  std::optional<double> dragged;        ///< drag distance executed (m); none for a force
  PullOutcome outcome;                  ///< grasp travel and error (change: filled by the next record)
  bool settled = false;
};

/// Runs look-ahead decisions for one episode. Holds one depth camera (OSMesa context) per
/// thread, made on first use in the thread that uses it.
class Lookahead {
 public:
  /// `perception_options` as the episode perceives; `threads` ≥ 1 (planner.lookahead_threads).
  Lookahead(const Scene& scene, const PerceptionOptions& perception_options, int threads);
  ~Lookahead();
  Lookahead(const Lookahead&) = delete;
  Lookahead& operator=(const Lookahead&) = delete;

  /// Tries every candidate of lookahead_candidates on a copy of `state`: execute_pull, settle,
  /// then observe with the noise seed of iteration `iteration + 1`, so the chosen candidate's
  /// prediction is exactly what the episode's next record reads once it adopts that copy
  /// (take_chosen) or re-executes the pull on a fresh simulator from the same state (video). Candidates are shared out over the threads, each result
  /// stored at its candidate's index: the decision does not depend on the thread count.
  LookaheadDecision decide(const ClothState& state, const Perception& perception, int iteration);

  /// The last decision's chosen candidate as executed (once; the other copies are dropped at
  /// the next decision). Throws std::logic_error when there is none.
  LookaheadExecution take_chosen();

 private:
  LookaheadCandidate evaluate(const LookaheadCandidate& candidate, const ClothState& state, int slot,
                              std::uint64_t noise_seed, LookaheadExecution& executed);

  const Scene& scene_;
  PerceptionOptions options_;
  int threads_;
  std::vector<std::unique_ptr<DepthCamera>> cameras_;  ///< one per thread slot
  std::vector<LookaheadExecution> executed_;           ///< the last decision's, by candidate
  int chosen_ = -1;
};

}  // namespace clothloop::app
