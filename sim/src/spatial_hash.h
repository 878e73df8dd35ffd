// A uniform spatial hash of axis-aligned boxes: the broad phase of the contact layer and of the
// crossing guard (Teschner et al. 2003, "Optimized spatial hashing for collision detection of
// deformable objects"). Boxes are bucketed by counting sort, so a rebuild allocates nothing
// once the buffers have grown.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace clothloop::sim_detail {

class SpatialHash {
 public:
  /// `cell_size` (m): the typical edge length of the cloth.
  explicit SpatialHash(double cell_size) : inverse_cell_(1.0 / cell_size) {}

  /// Buckets `boxes` (box k has id k). The caller keeps the coordinates far enough inside the
  /// range of a long (ContactLayer::check_cell_range). SimulationError if the boxes span more
  /// than 4096 cells per box on average: only a blown-up cloth does, and it would otherwise
  /// allocate without bound.
  void build(const std::vector<Eigen::AlignedBox3d>& boxes);

  /// Calls visit(id) for every box sharing a bucket with `box`: a superset of the boxes that
  /// overlap it, with repeats (the caller filters with the boxes themselves).
  template <class Visit>
  void for_each_candidate(const Eigen::AlignedBox3d& box, Visit&& visit) const {
    for_each_bucket(box, [&](std::size_t b) {
      for (std::size_t e = bucket_start_[b]; e < bucket_start_[b + 1]; ++e) visit(entries_[e]);
    });
  }

 private:
  long cell(double v) const { return long(std::floor(v * inverse_cell_)); }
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
  std::size_t bucket_count_ = 1;
  std::vector<std::size_t> bucket_start_{0, 0}, bucket_fill_;
  std::vector<int> entries_;  // box ids, bucket by bucket
};

}  // namespace clothloop::sim_detail
