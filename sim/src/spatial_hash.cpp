#include "spatial_hash.h"

#include <algorithm>
#include <string>

#include "clothloop/core/errors.h"

namespace clothloop::sim_detail {

namespace {

Eigen::Vector3d median_point(const std::vector<Eigen::Vector3d>& points, std::vector<double>& scratch) {
  Eigen::Vector3d median = Eigen::Vector3d::Zero();
  if (points.empty()) return median;
  for (int axis = 0; axis < 3; ++axis) {
    scratch.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) scratch[i] = points[i][axis];
    const auto middle = scratch.begin() + std::ptrdiff_t(scratch.size() / 2);
    std::nth_element(scratch.begin(), middle, scratch.end());
    median[axis] = *middle;
  }
  return median;
}

}  // namespace

StepFrame step_frame(const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
                     double min_motion, std::vector<double>& scratch) {
  StepFrame frame;
  frame.start = median_point(x_start, scratch);
  frame.end = median_point(x, scratch);
  frame.moving = (frame.end - frame.start).norm() >= min_motion;
  if (!frame.moving) frame.start = frame.end = Eigen::Vector3d::Zero();
  return frame;
}

void KeptReferences::take(const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
                          const StepFrame& frame, double minimum_margin) {
  position.resize(x.size());
  margin.resize(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) retake(int(i), x_start, x, frame, minimum_margin);
  moving = frame.moving;
}

void KeptReferences::retake(int i, const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
                            const StepFrame& frame, double minimum_margin) {
  const auto k = std::size_t(i);
  position[k] = x[k] - frame.end;
  margin[k] = std::max(minimum_margin, 2 * (position[k] - (x_start[k] - frame.start)).norm());
}

namespace {

bool covers(const KeptReferences& r, std::size_t i, const std::vector<Eigen::Vector3d>& x_start,
            const std::vector<Eigen::Vector3d>& x, const StepFrame& frame) {
  const double slack2 = r.margin[i] * r.margin[i];
  return !((x[i] - frame.end - r.position[i]).squaredNorm() > slack2 ||
           (x_start[i] - frame.start - r.position[i]).squaredNorm() > slack2);
}

}  // namespace

bool KeptReferences::cover(const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
                           const StepFrame& frame) const {
  if (position.size() != x.size() || moving != frame.moving) return false;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!covers(*this, i, x_start, x, frame)) return false;
  return true;
}

bool KeptReferences::uncovered(const std::vector<Eigen::Vector3d>& x_start, const std::vector<Eigen::Vector3d>& x,
                               const StepFrame& frame, std::vector<int>& out) const {
  if (position.size() != x.size() || moving != frame.moving) return false;
  out.clear();
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!covers(*this, i, x_start, x, frame)) out.push_back(int(i));
  return true;
}

void SpatialHash::build(const std::vector<Eigen::AlignedBox3d>& boxes, double cell_size, double max_box_cells) {
  inverse_cell_ = 1.0 / cell_size;
  max_box_cells_ = max_box_cells;
  box_count_ = int(boxes.size());
  // Entries are counted in 32 bits: at most 4096 cells per box on average, and never 2³² in all.
  const double limit = std::min(4096.0 * double(std::max<std::size_t>(boxes.size(), 1)), double(kMaxEntries));
  double spanned = 0, entries = 0;
  oversized_.clear();
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    const double cells = cell_count(boxes[k]);
    spanned += cells;
    if (spanned > limit)
      throw SimulationError("the cloth blew up: its triangles span more than " +
                            std::to_string(std::size_t(limit)) + " spatial-hash cells");
    if (cells > max_box_cells)
      oversized_.push_back(int(k));
    else
      entries += cells;
  }
  bucket_count_ = 1;
  while (double(bucket_count_) < 2 * entries) bucket_count_ *= 2;
  // Counting sort: bucket_start_[b] counts bucket b's entries, then becomes where it ends; the
  // boxes are placed last to first, each bucket filled from its end, so a bucket's ids ascend
  // and bucket_start_[b] ends where bucket b starts.
  bucket_start_.assign(bucket_count_ + 1, 0);
  auto in_cells = [&](const Eigen::AlignedBox3d& box) { return cell_count(box) <= max_box_cells; };
  for (const Eigen::AlignedBox3d& box : boxes)
    if (in_cells(box)) for_each_bucket(box, [&](std::size_t b) { ++bucket_start_[b]; });
  for (std::size_t b = 1; b < bucket_count_; ++b) bucket_start_[b] += bucket_start_[b - 1];
  bucket_start_[bucket_count_] = bucket_start_[bucket_count_ - 1];
  entries_.resize(std::size_t(entries));
  for (std::size_t k = boxes.size(); k-- > 0;)
    if (in_cells(boxes[k])) for_each_bucket(boxes[k], [&](std::size_t b) { entries_[--bucket_start_[b]] = int(k); });
}

}  // namespace clothloop::sim_detail
