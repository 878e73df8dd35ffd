#include "parallel.h"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "clothloop/core/errors.h"
#include "clothloop/sim/simulator.h"

namespace clothloop {
namespace {

/// Iterations per chunk at least: below this a chunk costs more to hand over than to run.
constexpr int kMinChunk = 64;
/// Chunks per loop at most: enough to balance two to eight threads whose chunks cost unevenly.
constexpr int kMaxChunks = 32;
/// Loops shorter than this run on the caller: handing out their chunks cost more than it saved
/// (the 1,600 nodes of a 40 × 40 cloth, each query a few microseconds; docs/performance.md
/// "Step threads"). The 4,800 edges of the crossing guard's broad phase are shared.
constexpr int kMinParallelCount = 2048;
/// Busy-wait rounds (about 20 µs) before a thread waits asleep for a loop to start or end.
constexpr int kSpins = 2000;

inline void pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

/// The cores this process may run on (its affinity: what Slurm or taskset gave it), not the
/// machine's.
int usable_cores() {
  cpu_set_t cores;
  if (sched_getaffinity(0, sizeof(cores), &cores) == 0) return CPU_COUNT(&cores);
  return int(std::thread::hardware_concurrency());
}

int threads_from_environment() {
  const char* text = std::getenv("CLOTHLOOP_THREADS");
  if (text && *text) {
    char* end = nullptr;
    const long value = std::strtol(text, &end, 10);
    if (*end != '\0' || value < 1 || value > sim_detail::kMaxStepThreads)
      throw InputError("CLOTHLOOP_THREADS: '" + std::string(text) + "' is not a thread count from 1 to " +
                       std::to_string(sim_detail::kMaxStepThreads));
    return int(value);
  }
  return std::clamp(usable_cores(), 1, 4);
}

std::atomic<int>& configured_threads() {
  static std::atomic<int> threads{0};  // 0: not read from the environment yet
  return threads;
}

/// The helper threads (step_threads() − 1 of them) and the loop they are working on.
class StepPool {
 public:
  ~StepPool() { resize(0); }

  void run(int chunks, const std::function<void(int, int)>& work) {
    std::unique_lock<std::mutex> loop(busy_, std::try_to_lock);
    const int threads = step_threads();
    if (!loop.owns_lock() || threads == 1 || chunks == 1) {
      for (int k = 0; k < chunks; ++k) work(k, 0);  // another loop holds the helpers, or none needed
      return;
    }
    if (int(helpers_.size()) != threads - 1) resize(threads - 1);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      work_ = &work;
      chunks_ = chunks;
      next_ = 0;
      failure_ = nullptr;
      active_ = int(helpers_.size());
      ++generation_;
    }
    wake_.notify_all();
    take_chunks(0);
    // The helpers finish their last chunks within microseconds: wait for them awake (a sleep
    // and a wake-up would cost more than the wait), then asleep if they are slow (descheduled).
    for (int spin = 0; spin < kSpins && active_.load(std::memory_order_acquire) > 0; ++spin) pause();
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return active_ == 0; });
    work_ = nullptr;
    if (failure_) std::rethrow_exception(failure_);
  }

 private:
  void resize(int helpers) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : helpers_) t.join();
    helpers_.clear();
    stop_ = false;
    for (int k = 0; k < helpers; ++k) helpers_.emplace_back([this, k, start = generation_.load()] { helper(k + 1, start); });
  }

  /// Helper `thread` (1, 2, ...): runs the chunks of every loop started after generation `seen`.
  void helper(int thread, long seen) {
    for (;;) {
      // The next loop usually starts within the same step: wait for it awake for a while.
      for (int spin = 0; spin < kSpins && generation_.load(std::memory_order_acquire) == seen; ++spin) pause();
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      take_chunks(thread);
      std::lock_guard<std::mutex> lock(mutex_);
      if (active_.fetch_sub(1, std::memory_order_acq_rel) == 1) done_.notify_one();
    }
  }

  void take_chunks(int thread) {
    for (int k; (k = next_.fetch_add(1)) < chunks_;) {
      try {
        (*work_)(k, thread);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!failure_) failure_ = std::current_exception();
        next_ = chunks_;  // the others stop after their current chunk
      }
    }
  }

  std::mutex busy_;   // held by the loop that uses the helpers
  std::mutex mutex_;  // guards everything below
  std::condition_variable wake_, done_;
  std::vector<std::thread> helpers_;
  const std::function<void(int, int)>* work_ = nullptr;
  int chunks_ = 0;
  std::atomic<int> next_{0};
  std::atomic<int> active_{0};  // helpers not yet done with the current loop
  std::atomic<long> generation_{0};  // loops started
  bool stop_ = false;
  std::exception_ptr failure_;
};

StepPool& step_pool() {
  static StepPool pool;
  return pool;
}

}  // namespace

void set_step_threads(int threads) {
  if (threads < 1 || threads > sim_detail::kMaxStepThreads)
    throw InputError("threads: " + std::to_string(threads) + " is not a thread count from 1 to " +
                     std::to_string(sim_detail::kMaxStepThreads));
  configured_threads() = threads;
}

int step_threads() {
  std::atomic<int>& threads = configured_threads();
  if (threads == 0) threads = threads_from_environment();
  return threads;
}

namespace sim_detail {

int chunk_count(int count) { return std::clamp(count / kMinChunk, 1, kMaxChunks); }

std::pair<int, int> chunk_range(int count, int chunk) {
  const int chunks = chunk_count(count);
  const auto at = [&](int k) { return int(long(count) * k / chunks); };
  return {at(chunk), at(chunk + 1)};
}

void for_each_chunk(int count, const std::function<void(int chunk, int thread)>& work) {
  if (count < kMinParallelCount) {
    for (int k = 0; k < chunk_count(count); ++k) work(k, 0);
    return;
  }
  step_pool().run(chunk_count(count), work);
}

}  // namespace sim_detail
}  // namespace clothloop
