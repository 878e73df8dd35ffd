// A heavily tangled crumple (ten grasp-and-drops) ends with no intersecting triangle pairs.
// About five minutes of simulation: label `long`, outside the default test run and CI
// (`ctest --test-dir build -L long`; docs/ci.md).
#include <gtest/gtest.h>

#include "clothloop/sim/simulator.h"
#include "clothloop/sim/state_report.h"

namespace clothloop {
namespace {

StateReport crumple_and_inspect(const Scene& scene, int drops, std::uint64_t seed) {
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  crumple(*sim, scene, drops, seed);
  return inspect_state(sim->state());
}

TEST(CrumpleIntegrity, TenDropsLeaveNoIntersectingTriangles) {
  const StateReport r = crumple_and_inspect(default_scene(), 10, 3);
  EXPECT_EQ(r.intersecting_triangle_pairs, 0);
}

}  // namespace
}  // namespace clothloop
