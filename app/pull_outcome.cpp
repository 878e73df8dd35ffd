#include "app/pull_outcome.h"

#include <cmath>

namespace clothloop::app {
namespace {

FlatnessValue difference(const FlatnessValue& before, const FlatnessValue& after) {
  FlatnessValue d{after.raw - before.raw, std::nullopt};
  if (before.normalised && after.normalised) d.normalised = *after.normalised - *before.normalised;
  return d;
}

}  // namespace

Flatness flatness_change(const Flatness& before, const Flatness& after) {
  Flatness change;
  change.global = difference(before.global, after.global);
  if (before.local && after.local) change.local = difference(*before.local, *after.local);
  change.coverage = difference(before.coverage, after.coverage);
  return change;
}

PullEffect pull_effect(const PullOutcome& outcome) {
  if (!outcome.change || !outcome.change->global.normalised) return PullEffect::unknown;
  const double points = *outcome.change->global.normalised;
  if (std::abs(points) < kWastedPullPoints) return PullEffect::wasted;
  if (points > 0) return PullEffect::improved;
  return points < -kHarmfulPullPoints ? PullEffect::harmful : PullEffect::setback;
}

void PullTally::add(const PullOutcome& outcome) {
  switch (pull_effect(outcome)) {
    case PullEffect::improved: ++improved; break;
    case PullEffect::wasted: ++wasted; break;
    case PullEffect::setback: ++setback; break;
    case PullEffect::harmful: ++harmful; break;
    case PullEffect::unknown: ++unknown; break;
  }
  if (outcome.grasp_error_m) grasp_errors_m.push_back(*outcome.grasp_error_m);
}

void PullTally::add(const PullTally& other) {
  improved += other.improved, wasted += other.wasted, setback += other.setback;
  harmful += other.harmful, unknown += other.unknown;
  grasp_errors_m.insert(grasp_errors_m.end(), other.grasp_errors_m.begin(), other.grasp_errors_m.end());
}

}  // namespace clothloop::app
