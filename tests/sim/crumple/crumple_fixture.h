// A seeded grasp-and-drop crumple of a flat cloth, and the report of the state it ends in:
// shared by the crumple integrity tests (default run) and the long ones (label long).
#pragma once

#include <cstdint>

#include "clothloop/sim/simulator.h"
#include "clothloop/sim/state_report.h"

namespace clothloop::testing {

inline StateReport crumple_and_inspect(const Scene& scene, int drops, std::uint64_t seed) {
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  crumple(*sim, scene, drops, seed);
  return inspect_state(sim->state());
}

}  // namespace clothloop::testing
