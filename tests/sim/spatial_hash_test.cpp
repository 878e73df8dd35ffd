// The spatial hash finds every box that overlaps a query, whatever its cell size and whether a
// box is bucketed or kept in the list of oversized boxes (the crossing guard's broad phase).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>
#include <set>
#include <vector>

#include "spatial_hash.h"  // sim/src

namespace clothloop::sim_detail {
namespace {

using V = Eigen::Vector3d;

// Boxes of 1 mm to 10 cm at random places in a 20 cm cube: small and oversized ones mixed.
std::vector<Eigen::AlignedBox3d> random_boxes(int count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> place(-0.1, 0.1), size(0.001, 0.1);
  std::vector<Eigen::AlignedBox3d> boxes;
  for (int k = 0; k < count; ++k) {
    const V corner(place(rng), place(rng), place(rng));
    boxes.emplace_back(corner, corner + V(size(rng), size(rng), size(rng)));
  }
  return boxes;
}

std::set<int> overlapping(const std::vector<Eigen::AlignedBox3d>& boxes, const Eigen::AlignedBox3d& query) {
  std::set<int> ids;
  for (int k = 0; k < int(boxes.size()); ++k)
    if (boxes[size_t(k)].intersects(query)) ids.insert(k);
  return ids;
}

void expect_every_overlap_found(const SpatialHash& hash, const std::vector<Eigen::AlignedBox3d>& boxes) {
  for (const Eigen::AlignedBox3d& query : random_boxes(100, 7)) {
    std::set<int> found;
    hash.for_each_candidate(query, [&](int id) { found.insert(id); });
    for (int id : overlapping(boxes, query)) EXPECT_TRUE(found.count(id)) << "box " << id;
  }
}

TEST(SpatialHash, FindsEveryOverlappingBox) {
  const auto boxes = random_boxes(300, 1);
  SpatialHash hash(0.0128);
  hash.build(boxes);
  expect_every_overlap_found(hash, boxes);
}

TEST(SpatialHash, WithLargerCellsAndOversizedBoxesListedApartFindsEveryOverlappingBoxToo) {
  const auto boxes = random_boxes(300, 2);
  SpatialHash hash(0.0128);
  for (double max_box_cells : {1.0, 8.0, 64.0}) {
    hash.build(boxes, 0.03, max_box_cells);
    expect_every_overlap_found(hash, boxes);
  }
}

TEST(SpatialHash, QueryAboveAnIdFindsEveryOverlappingBoxOfHigherId) {
  const auto boxes = random_boxes(300, 3);
  SpatialHash hash(0.0128);
  hash.build(boxes, 0.03, 8.0);
  for (int lowest : {-1, 0, 150, 299}) {
    for (const Eigen::AlignedBox3d& query : random_boxes(100, 9)) {
      std::set<int> found;
      hash.for_each_candidate_above(query, lowest, [&](int id) {
        EXPECT_GT(id, lowest);
        found.insert(id);
      });
      for (int id : overlapping(boxes, query)) {
        if (id <= lowest) continue;
        EXPECT_TRUE(found.count(id)) << "box " << id;
      }
    }
  }
}

}  // namespace
}  // namespace clothloop::sim_detail
