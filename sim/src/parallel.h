// Data-parallel loops for the contact work of a step (issue 13, "Both cores").
//
// A loop over [0, count) is cut into chunks of consecutive indices; the step threads take the
// chunks in turn, each chunk writes an output of its own, and the caller joins the outputs in
// chunk order. How a loop is cut depends on `count` alone, never on the thread count or on
// which thread ran a chunk, so a joined output is the serial loop's output, bit for bit, for
// any number of threads (tests/sim/parallel_test.cpp). Loops of fewer than 2,048 iterations
// run on the caller alone: handing out their chunks costs more than it saves.
#pragma once

#include <array>
#include <functional>
#include <utility>
#include <vector>

namespace clothloop::sim_detail {

/// The most threads a loop uses (the size of per-thread scratch arrays).
inline constexpr int kMaxStepThreads = 8;

/// How many chunks a loop of `count` iterations is cut into (at least 1).
int chunk_count(int count);

/// Iterations [first, second) of chunk `chunk` of a loop of `count`.
std::pair<int, int> chunk_range(int count, int chunk);

/// Calls work(chunk, thread) once for every chunk of a loop of `count` iterations, on up to
/// clothloop::step_threads() threads (the caller is thread 0; `thread` indexes per-thread
/// scratch, below kMaxStepThreads), and returns when every chunk has run. The first exception
/// a chunk throws is rethrown here after the others finished. A loop started while another
/// runs (simulators stepped on two threads at once, as the look-ahead does) runs on its caller
/// alone: same chunks, same output.
void for_each_chunk(int count, const std::function<void(int chunk, int thread)>& work);

/// The outputs of one loop's chunks, joined in chunk order: the serial loop's output.
template <class Item>
struct ChunkOutputs {
  std::vector<std::vector<Item>> chunks;

  /// Empty outputs for the chunks of a loop of `count`.
  void start(int count) {
    chunks.resize(size_t(chunk_count(count)));
    for (auto& c : chunks) c.clear();
  }
  void join(std::vector<Item>& out) const {
    out.clear();
    for (const auto& c : chunks) out.insert(out.end(), c.begin(), c.end());
  }
};

/// Scratch of a loop's threads that must be reset once per loop, not per chunk: `Scratch` has a
/// reset(); get(thread, loop) resets thread's scratch the first time that thread meets `loop`.
template <class Scratch>
class ThreadScratch {
 public:
  template <class Reset>
  Scratch& get(int thread, long loop, Reset&& reset) {
    Slot& slot = slots_[size_t(thread)];
    if (slot.loop != loop) {
      reset(slot.scratch);
      slot.loop = loop;
    }
    return slot.scratch;
  }

 private:
  struct Slot {
    Scratch scratch;
    long loop = -1;
  };
  std::array<Slot, kMaxStepThreads> slots_;
};

}  // namespace clothloop::sim_detail
