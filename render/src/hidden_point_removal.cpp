// Hidden-point removal (Katz, Tal & Basri 2007, "Direct visibility of point sets", ACM TOG
// 26(3)): the visibility of a point set from a viewpoint without reconstructing a surface.
// Each point p (relative to the viewpoint C) is mirrored by the "spherical flipping"
//   p' = p + 2 (R − ‖p‖) p / ‖p‖,   R = max‖p_i‖ · 10^γ,
// which sends near points far and far points near; a point is visible when its flipped image
// lies on the convex hull of the flipped set together with C (Katz 2007, §3). Qhull computes
// the hull; its reentrant C library keeps this thread-safe.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "clothloop/render/point_depth.h"

// Last: Qhull's C header defines macros (True, False, ...) that must not reach other headers.
#include <libqhull_r/libqhull_r.h>

namespace clothloop {
namespace {

// Convex-hull vertex flags (1 = vertex) of `coordinates` (n points, x y z), or an empty vector
// if Qhull fails (fewer than 4 points, or all points coplanar). Qhull's messages are captured
// rather than printed.
std::vector<char> hull_vertices(std::vector<coordT>& coordinates, std::string& error) {
  const int n = int(coordinates.size() / 3);
  char* messages = nullptr;
  size_t message_size = 0;
  FILE* errfile = open_memstream(&messages, &message_size);
  qhT qh_storage;
  qhT* qh = &qh_storage;
  QHULL_LIB_CHECK
  qh_zero(qh, errfile);
  // Plain hull: default facet merging handles round-off; no output is requested.
  char command[] = "qhull";
  const int exit_code = qh_new_qhull(qh, 3, n, coordinates.data(), False, command, nullptr, errfile);
  std::vector<char> vertex;
  if (exit_code == 0) {
    vertex.assign(size_t(n), 0);
    vertexT* vertex_iterator = nullptr;
    for (vertex_iterator = qh->vertex_list; vertex_iterator && vertex_iterator->next;
         vertex_iterator = vertex_iterator->next) {
      const int id = qh_pointid(qh, vertex_iterator->point);
      if (id >= 0 && id < n) vertex[size_t(id)] = 1;
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int still_long = 0, total_long = 0;
  qh_memfreeshort(qh, &still_long, &total_long);
  if (errfile) std::fclose(errfile);
  if (exit_code != 0) error = messages ? std::string(messages) : "qhull exit code " + std::to_string(exit_code);
  std::free(messages);
  return vertex;
}

}  // namespace

std::vector<char> visible_points(const std::vector<Eigen::Vector3d>& points_world,
                                 const Eigen::Vector3d& viewpoint, double gamma) {
  const size_t n = points_world.size();
  std::vector<char> visible(n, 1);
  if (n < 4) return visible;  // no 3-D hull; nothing can hide behind anything

  double max_distance = 0;
  for (const auto& p : points_world) max_distance = std::max(max_distance, (p - viewpoint).norm());
  if (!(max_distance > 0)) return visible;
  const double radius = max_distance * std::pow(10.0, gamma);

  // Flipped points relative to the viewpoint, then the viewpoint itself (the origin) last:
  // it closes the hull towards the camera so the far side of the set is not hull.
  std::vector<coordT> coordinates;
  coordinates.reserve(3 * (n + 1));
  std::vector<int> hull_index(n, -1);  // index into coordinates / 3, −1 = at the viewpoint
  int count = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = points_world[i] - viewpoint;
    const double distance = p.norm();
    if (!(distance > 0)) continue;  // at the viewpoint: flipping is undefined, call it visible
    const Eigen::Vector3d flipped = p * (2.0 * radius / distance - 1.0);
    coordinates.insert(coordinates.end(), {flipped.x(), flipped.y(), flipped.z()});
    hull_index[i] = count++;
  }
  coordinates.insert(coordinates.end(), {0.0, 0.0, 0.0});

  std::string error;
  const std::vector<char> vertex = hull_vertices(coordinates, error);
  if (vertex.empty()) {
    // Degenerate (e.g. every point and the viewpoint in one plane): no occlusion is decidable.
    spdlog::warn("visible_points: convex hull failed, treating all {} points as visible: {}", n,
                 error.substr(0, error.find('\n')));
    return visible;
  }
  for (size_t i = 0; i < n; ++i)
    if (hull_index[i] >= 0) visible[i] = vertex[size_t(hull_index[i])];
  return visible;
}

}  // namespace clothloop
