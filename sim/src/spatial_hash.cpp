#include "spatial_hash.h"

#include <algorithm>
#include <string>

#include "clothloop/core/errors.h"

namespace clothloop::sim_detail {

void SpatialHash::build(const std::vector<Eigen::AlignedBox3d>& boxes) {
  const double limit = 4096.0 * double(std::max<std::size_t>(boxes.size(), 1));
  double entries = 0;  // counted in double: the product of three spans may exceed any integer
  for (const Eigen::AlignedBox3d& box : boxes) {
    entries += double(cell(box.max().x()) - cell(box.min().x()) + 1) *
               double(cell(box.max().y()) - cell(box.min().y()) + 1) *
               double(cell(box.max().z()) - cell(box.min().z()) + 1);
    if (entries > limit)
      throw SimulationError("the cloth blew up: its triangles span more than " +
                            std::to_string(std::size_t(limit)) + " spatial-hash cells");
  }
  bucket_count_ = 1;
  while (double(bucket_count_) < 2 * entries) bucket_count_ *= 2;
  bucket_start_.assign(bucket_count_ + 1, 0);
  for (const Eigen::AlignedBox3d& box : boxes) for_each_bucket(box, [&](std::size_t b) { ++bucket_start_[b + 1]; });
  for (std::size_t b = 0; b < bucket_count_; ++b) bucket_start_[b + 1] += bucket_start_[b];
  entries_.resize(std::size_t(entries));
  bucket_fill_.assign(bucket_start_.begin(), bucket_start_.end() - 1);
  for (std::size_t k = 0; k < boxes.size(); ++k)
    for_each_bucket(boxes[k], [&](std::size_t b) { entries_[bucket_fill_[b]++] = int(k); });
}

}  // namespace clothloop::sim_detail
