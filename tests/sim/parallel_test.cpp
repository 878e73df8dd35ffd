// The step threads (sim/src/parallel.h): a loop's chunks depend on its length alone, each runs
// once on any thread count, and a Bullet cloth steps to the same state, bit for bit, on one
// thread, on two, and while another simulator steps beside it.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>
#include <vector>

#include "clothloop/core/errors.h"
#include "clothloop/core/scene.h"
#include "clothloop/sim/simulator.h"
#include "parallel.h"

namespace clothloop {
namespace {

using sim_detail::chunk_count;
using sim_detail::chunk_range;
using sim_detail::for_each_chunk;

/// Sets the step threads for one test and restores them after.
class StepThreads {
 public:
  explicit StepThreads(int threads) : before_(step_threads()) { set_step_threads(threads); }
  ~StepThreads() { set_step_threads(before_); }

 private:
  int before_;
};

TEST(StepThreads, ChunksCoverTheLoopInOrderWithoutGaps) {
  for (int count : {0, 1, 63, 64, 200, 1600, 4800, 100000}) {
    const int chunks = chunk_count(count);
    ASSERT_GE(chunks, 1);
    EXPECT_EQ(chunk_range(count, 0).first, 0) << count;
    EXPECT_EQ(chunk_range(count, chunks - 1).second, count) << count;
    for (int k = 1; k < chunks; ++k) {
      EXPECT_EQ(chunk_range(count, k).first, chunk_range(count, k - 1).second) << count;
      EXPECT_LT(chunk_range(count, k).first, chunk_range(count, k).second) << count;
    }
  }
  EXPECT_GT(chunk_count(4800), 2);  // a cloth's edges are shared out
}

TEST(StepThreads, EveryChunkRunsOnceOnAnyThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    const StepThreads use(threads);
    const int count = 5000;
    std::vector<std::atomic<int>> runs(size_t(chunk_count(count)));
    std::atomic<int> highest_thread{0};
    for_each_chunk(count, [&](int chunk, int thread) {
      ++runs[size_t(chunk)];
      int seen = highest_thread.load();
      while (thread > seen && !highest_thread.compare_exchange_weak(seen, thread)) {}
    });
    for (const auto& r : runs) EXPECT_EQ(r.load(), 1) << threads << " threads";
    EXPECT_LT(highest_thread.load(), threads);
  }
}

TEST(StepThreads, AChunkThatThrowsFailsTheLoopAfterTheOthersStop) {
  const StepThreads use(2);
  EXPECT_THROW(for_each_chunk(5000,
                              [](int chunk, int) {
                                if (chunk == 3) throw std::runtime_error("chunk 3");
                              }),
               std::runtime_error);
  int ran = 0;  // the pool still works afterwards
  for_each_chunk(100, [&](int, int) { ++ran; });
  EXPECT_EQ(ran, chunk_count(100));
}

TEST(StepThreads, CountsOutsideOneToEightAreRefused) {
  EXPECT_THROW(set_step_threads(0), InputError);
  EXPECT_THROW(set_step_threads(sim_detail::kMaxStepThreads + 1), InputError);
}

/// A 30 × 30 cloth dropped in a heap and settled: the self-collision broad phases and the
/// crossing guard run on every step.
ClothState dropped_heap() {
  Scene scene = default_scene();
  scene.cloth.resolution = {30, 30};  // 2,581 edges: the guard shares them out
  scene.sim.settle_max_time = 0.5;    // s: the heap need not come to rest
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  crumple(*sim, scene, 1, 7);
  return sim->state();
}

void expect_identical(const ClothState& a, const ClothState& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.mesh.positions[i], b.mesh.positions[i]) << "node " << i;
    ASSERT_EQ(a.velocities[i], b.velocities[i]) << "node " << i;
  }
}

TEST(StepThreads, ACrumpleIsTheSameToTheBitOnOneAndOnTwoThreads) {
  ClothState one, two;
  {
    const StepThreads use(1);
    one = dropped_heap();
  }
  {
    const StepThreads use(2);
    two = dropped_heap();
  }
  expect_identical(one, two);
}

// Two simulators stepped at once (the look-ahead's candidates): one of them gets the helper
// threads, the other runs its loops alone; both end as a crumple on its own does.
TEST(StepThreads, TwoSimulatorsSteppedAtOnceEndAsEachAlone) {
  const StepThreads use(2);
  const ClothState alone = dropped_heap();
  ClothState first, second;
  std::thread other([&] { second = dropped_heap(); });
  first = dropped_heap();
  other.join();
  expect_identical(first, alone);
  expect_identical(second, alone);
}

}  // namespace
}  // namespace clothloop
