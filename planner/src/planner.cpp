#include "clothloop/planner/planner.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace clothloop {
namespace {

bool on_cloth(const HeightMap& map, const Eigen::Vector2d& px) {
  const int u = int(std::lround(px.x())), v = int(std::lround(px.y()));
  return u >= 0 && v >= 0 && u < map.mask.cols && v < map.mask.rows && map.mask(v, u) != 0;
}

/// Walks from `start` along `direction` (unit, px) and returns the last point on the cloth
/// before it leaves the mask (or the image), and the distance walked (px).
Eigen::Vector2d walk_to_border(const HeightMap& map, const Eigen::Vector2d& start, const Eigen::Vector2d& direction,
                               double& walked) {
  constexpr double kStep = 0.5;  // px
  Eigen::Vector2d last = start;
  const double limit = map.mask.cols + map.mask.rows;
  for (walked = 0; walked < limit; walked += kStep) {
    const Eigen::Vector2d p = start + walked * direction;
    if (!on_cloth(map, p)) break;
    last = p;
  }
  return last;
}

double height_at(const HeightMap& map, const Eigen::Vector2d& px) {
  const int u = std::clamp(int(std::lround(px.x())), 0, map.height_mm.cols - 1);
  const int v = std::clamp(int(std::lround(px.y())), 0, map.height_mm.rows - 1);
  const float h = map.height_mm(v, u);
  return std::isfinite(h) ? double(h) : 0.0;
}

Eigen::Vector2d mask_centroid(const HeightMap& map) {
  Eigen::Vector2d sum(0, 0);
  double count = 0;
  for (int v = 0; v < map.mask.rows; ++v)
    for (int u = 0; u < map.mask.cols; ++u)
      if (map.mask(v, u)) sum += Eigen::Vector2d(u, v), ++count;
  return count > 0 ? Eigen::Vector2d(sum / count) : Eigen::Vector2d(map.mask.cols / 2.0, map.mask.rows / 2.0);
}

/// Border pixels: on the cloth with a 4-neighbour off it (or at the image edge).
std::vector<Eigen::Vector2i> border_pixels(const HeightMap& map) {
  std::vector<Eigen::Vector2i> border;
  const cv::Mat1b& m = map.mask;
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) {
      if (!m(v, u)) continue;
      const bool edge = u == 0 || v == 0 || u == m.cols - 1 || v == m.rows - 1 || !m(v, u - 1) || !m(v, u + 1) ||
                        !m(v - 1, u) || !m(v + 1, u);
      if (edge) border.emplace_back(u, v);
    }
  return border;
}

/// Completes an action from its grasp pixel, image pull direction and strength in [0, 1]:
/// world grasp point and direction, force and drag distance, and the pull's end pixel.
Action make_action(const HeightMap& map, const PlannerParams& params, const std::string& method,
                   const Eigen::Vector2d& grasp_px, const Eigen::Vector2d& direction_px, double strength) {
  Action a;
  a.method = method;
  a.grasp_px = grasp_px;
  strength = std::clamp(strength, 0.0, 1.0);
  a.force = params.force_min + (params.force_max - params.force_min) * strength;
  a.distance = params.pull_min + (params.pull_max - params.pull_min) * strength;
  const double h = height_at(map, grasp_px);
  const Eigen::Vector3d grasp = pixel_to_world(map, grasp_px, h);
  const Eigen::Vector3d ahead = pixel_to_world(map, grasp_px + 10.0 * direction_px, h);
  a.grasp_xy = grasp.head<2>();
  const Eigen::Vector2d d = (ahead - grasp).head<2>();
  a.direction = d.norm() > 0 ? Eigen::Vector2d(d.normalized()) : Eigen::Vector2d(1, 0);
  const Eigen::Vector3d end = grasp + a.distance * Eigen::Vector3d(a.direction.x(), a.direction.y(), 0);
  a.pull_end_px = map.camera.project(end).head<2>();
  return a;
}

Eigen::Vector2d away_from(const Eigen::Vector2d& from, const Eigen::Vector2d& point) {
  const Eigen::Vector2d d = point - from;
  return d.norm() > 1e-9 ? Eigen::Vector2d(d.normalized()) : Eigen::Vector2d(1, 0);
}

}  // namespace

Eigen::Vector3d pixel_to_world(const HeightMap& map, const Eigen::Vector2d& px, double height_mm) {
  return map.camera.camera_to_world * point_above_table(map.camera, map.table, px.x(), px.y(), height_mm);
}

std::optional<Action> plan_heuristic(const HeightMap& map, const std::vector<Wrinkle>& wrinkles,
                                     const PlannerParams& params, const std::string& method) {
  if (wrinkles.empty()) return std::nullopt;
  const auto top = std::max_element(wrinkles.begin(), wrinkles.end(),
                                    [](const Wrinkle& a, const Wrinkle& b) { return a.score < b.score; });
  // Perpendicular bisector of the wrinkle through its centre (paper §3.4).
  const Eigen::Vector2d along = (top->endpoints_px[1] - top->endpoints_px[0]).norm() > 1e-9
                                    ? Eigen::Vector2d((top->endpoints_px[1] - top->endpoints_px[0]).normalized())
                                    : top->direction_px.normalized();
  const Eigen::Vector2d across(-along.y(), along.x());
  const Eigen::Vector2d centre = top->centre_px;
  double walked_plus = 0, walked_minus = 0;
  const Eigen::Vector2d border_plus = walk_to_border(map, centre, across, walked_plus);
  const Eigen::Vector2d border_minus = walk_to_border(map, centre, -across, walked_minus);
  // The nearer border; pull along the bisector, away from the wrinkle (outwards).
  const bool plus = walked_plus <= walked_minus;
  const Eigen::Vector2d grasp = plus ? border_plus : border_minus;
  Action a = make_action(map, params, method, grasp, plus ? across : Eigen::Vector2d(-across),
                         top->score / params.score_for_max);
  a.wrinkle_rank = int(top - wrinkles.begin()) + 1;
  return a;
}

std::optional<Action> plan_random(const HeightMap& map, const PlannerParams& params, std::uint64_t seed) {
  const auto border = border_pixels(map);
  if (border.empty()) return std::nullopt;
  std::mt19937_64 rng(seed);
  const Eigen::Vector2d grasp = border[size_t(rng() % border.size())].cast<double>();
  const double strength = double(rng() >> 11) * 0x1.0p-53;
  return make_action(map, params, "random", grasp, away_from(mask_centroid(map), grasp), strength);
}

std::optional<Action> plan_corner(const HeightMap& map, const PlannerParams& params) {
  const auto border = border_pixels(map);
  if (border.empty()) return std::nullopt;
  const auto highest = std::max_element(border.begin(), border.end(), [&](const auto& a, const auto& b) {
    return height_at(map, a.template cast<double>()) < height_at(map, b.template cast<double>());
  });
  const Eigen::Vector2d grasp = highest->cast<double>();
  return make_action(map, params, "corner", grasp, away_from(mask_centroid(map), grasp), 1.0);
}

}  // namespace clothloop
