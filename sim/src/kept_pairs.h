// Partial updates of a broad phase kept across steps (the crossing guard's, crossing_guard.h):
// when only some nodes leave their boxes, only their boxes and those of their faces and edges
// are taken again, and only their pairs found again. The result is exactly the pair list of a
// whole broad phase around the same boxes, in the same order, so whatever reads the pairs in
// order does the same.
//
// The whole phase's spatial hash still holds the boxes that changed since at their old places;
// those are searched in a small hash of their own (ChangedBoxes), rebuilt at every update, and
// skipped in the whole one.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cstddef>
#include <iterator>
#include <vector>

#include "spatial_hash.h"

namespace clothloop::sim_detail {

/// The boxes that changed since the last whole broad phase, by id, with a hash of their current
/// boxes.
struct ChangedBoxes {
  std::vector<int> slot;  // per id: its index in ids, or −1
  std::vector<int> ids;
  std::vector<Eigen::AlignedBox3d> boxes;
  SpatialHash hash{1.0};

  /// None changed, of `count` ids.
  void reset(std::size_t count) {
    slot.assign(count, -1);
    ids.clear();
    boxes.clear();
  }
  bool changed(int id) const { return slot[std::size_t(id)] >= 0; }
  void set(int id, const Eigen::AlignedBox3d& box) {
    int& k = slot[std::size_t(id)];
    if (k < 0) {
      k = int(ids.size());
      ids.push_back(id);
      boxes.push_back(box);
    } else {
      boxes[std::size_t(k)] = box;
    }
  }
  /// Calls visit(id) for every box of `whole` (the last whole phase's hash of all of them)
  /// sharing a bucket with `box`, its changed boxes taken from this hash instead.
  template <class Visit>
  void for_each_candidate(const SpatialHash& whole, const Eigen::AlignedBox3d& box, Visit&& visit) const {
    whole.for_each_candidate(box, [&](int id) {
      if (!changed(id)) visit(id);
    });
    hash.for_each_candidate(box, [&](int k) { visit(ids[std::size_t(k)]); });
  }
};

/// Which ids the current query has met already (a query meets an id once per bucket it shares).
class QueryMarks {
 public:
  /// A new query over ids below `count`.
  void start(std::size_t count) {
    if (seen_.size() < count) seen_.resize(count, 0);
    ++stamp_;
  }
  /// True the first time the current query meets `id`.
  bool first_meeting(int id) {
    long& s = seen_[std::size_t(id)];
    if (s == stamp_) return false;
    s = stamp_;
    return true;
  }

 private:
  std::vector<long> seen_;
  long stamp_ = 0;
};

/// The kept pairs without those `dirty` names, merged with the `found` ones (any order): one
/// list in ascending order again, `merged` the scratch it is built in.
template <class Pair, class Dirty>
void replace_pairs(std::vector<Pair>& kept, std::vector<Pair>& found, std::vector<Pair>& merged, Dirty&& dirty) {
  std::erase_if(kept, dirty);
  std::sort(found.begin(), found.end());
  merged.clear();
  std::merge(kept.begin(), kept.end(), found.begin(), found.end(), std::back_inserter(merged));
  kept.swap(merged);
}

}  // namespace clothloop::sim_detail
