// A uniform spatial hash of axis-aligned boxes: the broad phase of the contact layer and of the
// crossing guard (Teschner et al. 2003, "Optimized spatial hashing for collision detection of
// deformable objects"). Boxes are bucketed by counting sort, so a rebuild allocates nothing
// once the buffers have grown.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace clothloop::sim_detail {

/// A frame translating with the cloth over one step, for the broad phases: positions at the
/// start of the step are taken relative to `start`, at its end relative to `end`. Moving every
/// node by the same translation, linear in time, changes no distance between them at any
/// moment of the step, so pairs found in the frame are exactly those found in the world; but a
/// cloth that falls or slides as a whole (a drop, a push) sweeps boxes of its motion relative
/// to the frame only, instead of boxes centimetres long that overlap everything.
struct StepFrame {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  ///< m, world frame
  Eigen::Vector3d end = Eigen::Vector3d::Zero();    ///< m, world frame
  bool moving = false;                              ///< false: the world frame (start = end = 0)
};

/// The frame of the step from `x_start` to `x`: the per-coordinate medians of the positions,
/// if they moved at least `min_motion` (m) in the step; else the world frame (a cloth at rest
/// keeps the world's coordinates). `scratch` is reused.
StepFrame step_frame(const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
                     double min_motion, std::vector<double>& scratch);

/// The nodes' reference positions of a broad phase kept across steps (the contact layer's
/// pairs and the crossing guard's): each node's position when they were taken, in that step's
/// frame, and its margin (m), its step's motion twice over (the next step may go as far again)
/// and at least a minimum, so a settling cloth keeps them for many steps while a falling part
/// does not widen the margins of the parts at rest. While every node's start and end of a step
/// lie within its margin of its reference (cover), boxes around the references grown by the
/// margins hold every swept box of that step.
struct KeptReferences {
  std::vector<Eigen::Vector3d> position;  ///< m, in the frame of the step that took them
  std::vector<double> margin;             ///< m, per node
  bool moving = false;                    ///< taken in a moving frame (StepFrame::moving)

  void take(const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
            const StepFrame& frame, double minimum_margin);
  /// False also when none were taken, or the frame changed from the world's to a moving one.
  bool cover(const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
             const StepFrame& frame) const;
  /// The nodes that are not covered, ascending, in `out`; false (and `out` undefined) when none
  /// were taken or the frame changed from the world's to a moving one (take them all again).
  bool uncovered(const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
                 const StepFrame& frame, std::vector<int>& out) const;
  /// Takes node i's reference again, as take() does.
  void retake(int i, const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
              const StepFrame& frame, double minimum_margin);
  void clear() { position.clear(); }
};

class SpatialHash {
 public:
  /// `cell_size` (m): the typical edge length of the cloth.
  explicit SpatialHash(double cell_size) : inverse_cell_(1.0 / cell_size) {}

  /// Buckets `boxes` (box k has id k). The caller keeps the coordinates far enough inside the
  /// range of a long (ContactLayer::check_cell_range). SimulationError if the boxes span more
  /// than 4096 cells per box on average, or 2³² − 1 cells in all: only a blown-up cloth does,
  /// and it would otherwise allocate without bound.
  void build(const std::vector<Eigen::AlignedBox3d>& boxes) { build(boxes, 1.0 / inverse_cell_, kNoLimit); }

  /// The same with cells of `cell_size` (m), and every box spanning more than `max_box_cells`
  /// cells kept in one list that every query visits instead of in all its cells: a few fast
  /// nodes' large boxes then cost a visit per query instead of hundreds of bucket entries.
  /// A query box spanning more than `max_box_cells` cells visits every box instead.
  void build(const std::vector<Eigen::AlignedBox3d>& boxes, double cell_size, double max_box_cells);

  /// Calls visit(id) for every box sharing a bucket with `box`: a superset of the boxes that
  /// overlap it, with repeats (the caller filters with the boxes themselves).
  template <class Visit>
  void for_each_candidate(const Eigen::AlignedBox3d& box, Visit&& visit) const {
    if (cell_count(box) > max_box_cells_) {
      for (int id = 0; id < box_count_; ++id) visit(id);
      return;
    }
    for (int id : oversized_) visit(id);
    for_each_bucket(box, [&](std::size_t b) {
      for (std::size_t e = bucket_start_[b]; e < bucket_start_[b + 1]; ++e) visit(entries_[e]);
    });
  }

  /// The same, only ids above `lowest`: a query with one of the hashed boxes that wants each
  /// pair once skips half the entries without looking at them (the ids of a bucket ascend).
  template <class Visit>
  void for_each_candidate_above(const Eigen::AlignedBox3d& box, int lowest, Visit&& visit) const {
    if (cell_count(box) > max_box_cells_) {
      for (int id = lowest + 1; id < box_count_; ++id) visit(id);
      return;
    }
    for (auto id = std::upper_bound(oversized_.begin(), oversized_.end(), lowest); id != oversized_.end(); ++id)
      visit(*id);
    for_each_bucket(box, [&](std::size_t b) {
      const auto last = entries_.begin() + std::ptrdiff_t(bucket_start_[b + 1]);
      auto e = std::upper_bound(entries_.begin() + std::ptrdiff_t(bucket_start_[b]), last, lowest);
      for (; e != last; ++e) visit(*e);
    });
  }

 private:
  static constexpr double kNoLimit = std::numeric_limits<double>::infinity();
  static constexpr std::uint32_t kMaxEntries = std::numeric_limits<std::uint32_t>::max();

  long cell(double v) const { return long(std::floor(v * inverse_cell_)); }
  /// Cells `box` spans, in double: the product of three spans may exceed any integer.
  double cell_count(const Eigen::AlignedBox3d& box) const {
    return double(cell(box.max().x()) - cell(box.min().x()) + 1) *
           double(cell(box.max().y()) - cell(box.min().y()) + 1) *
           double(cell(box.max().z()) - cell(box.min().z()) + 1);
  }
  std::size_t bucket_of(long ix, long iy, long iz) const {
    return std::size_t((std::uint64_t(ix) * 73856093u) ^ (std::uint64_t(iy) * 19349663u) ^
                       (std::uint64_t(iz) * 83492791u)) &
           (bucket_count_ - 1);
  }
  template <class Visit>
  void for_each_bucket(const Eigen::AlignedBox3d& box, Visit&& visit) const {
    for (long ix = cell(box.min().x()); ix <= cell(box.max().x()); ++ix)
      for (long iy = cell(box.min().y()); iy <= cell(box.max().y()); ++iy)
        for (long iz = cell(box.min().z()); iz <= cell(box.max().z()); ++iz) visit(bucket_of(ix, iy, iz));
  }

  double inverse_cell_;
  double max_box_cells_ = kNoLimit;
  int box_count_ = 0;
  std::size_t bucket_count_ = 1;
  std::vector<std::uint32_t> bucket_start_{0, 0};  // bucket b's entries: [start[b], start[b + 1])
  std::vector<int> entries_;                       // box ids, bucket by bucket, ascending in each
  std::vector<int> oversized_;  // ids of the boxes kept out of the cells
};

}  // namespace clothloop::sim_detail
