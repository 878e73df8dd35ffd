// A heavily tangled crumple (ten grasp-and-drops) ends with no intersecting triangle pairs.
// About five minutes of simulation: label `long`, outside the default test run and CI
// (`ctest --test-dir build -L long`; docs/ci.md).
#include <gtest/gtest.h>

#include "crumple_fixture.h"

namespace clothloop {
namespace {

using testing::crumple_and_inspect;

TEST(CrumpleIntegrity, TenDropsLeaveNoIntersectingTriangles) {
  const StateReport r = crumple_and_inspect(default_scene(), 10, 3);
  EXPECT_EQ(r.intersecting_triangle_pairs, 0);
}

}  // namespace
}  // namespace clothloop
