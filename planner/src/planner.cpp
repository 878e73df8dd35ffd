#include "clothloop/planner/planner.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "clothloop/core/table.h"  // kWorkspaceMargin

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

/// How strong, long and high a pull is.
struct PullSize {
  double force = 0.0, distance = 0.0;
  std::optional<double> lift;
};

/// The paper's rule: force and distance linear in a strength in [0, 1].
PullSize size_from_strength(const PlannerParams& params, double strength) {
  strength = std::clamp(strength, 0.0, 1.0);
  return {params.force_min + (params.force_max - params.force_min) * strength,
          params.pull_min + (params.pull_max - params.pull_min) * strength, std::nullopt};
}

/// `pull_sizing: slack`: the drag takes out the cloth the wrinkle holds (within [pull_min,
/// pull_max]), carried over the ridge; the force is in the same proportion between its bounds.
PullSize size_from_slack(const PlannerParams& params, const WrinkleSlack& slack) {
  const double span = params.pull_max - params.pull_min;
  PullSize size = size_from_strength(params, span > 0 ? (slack.slack_m - params.pull_min) / span : 1.0);
  size.lift = std::min(slack.height_m + kSlackLiftClearance, kMaxSlackLift);
  return size;
}

/// Completes an action from its grasp pixel, image pull direction and size: world grasp point
/// and direction, and the pull's end pixel.
Action make_action(const HeightMap& map, PlannerMethod method, const Eigen::Vector2d& grasp_px,
                   const Eigen::Vector2d& direction_px, const PullSize& size) {
  Action a;
  a.method = method;
  a.grasp_px = grasp_px;
  a.force = size.force;
  a.distance = size.distance;
  a.lift = size.lift;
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

/// The two pulls along a wrinkle's perpendicular bisector through its centre (paper §3.4):
/// from where the bisector leaves the cloth on either side, outwards, nearer border first.
std::vector<Action> bisector_pulls(const HeightMap& map, const Wrinkle& wrinkle, const PlannerParams& params,
                                   PlannerMethod method) {
  const Eigen::Vector2d span = wrinkle.endpoints_px[1] - wrinkle.endpoints_px[0];
  const Eigen::Vector2d along = span.norm() > 1e-9 ? Eigen::Vector2d(span.normalized())
                                                   : Eigen::Vector2d(wrinkle.direction_px.normalized());
  const Eigen::Vector2d across(-along.y(), along.x());
  double walked_plus = 0, walked_minus = 0;
  const Eigen::Vector2d border_plus = walk_to_border(map, wrinkle.centre_px, across, walked_plus);
  const Eigen::Vector2d border_minus = walk_to_border(map, wrinkle.centre_px, -across, walked_minus);
  const PullSize size = params.pull_sizing == PullSizing::slack
                            ? size_from_slack(params, wrinkle_slack(wrinkle, map))
                            : size_from_strength(params, pull_strength(wrinkle, method, params));
  Action plus = make_action(map, method, border_plus, across, size);
  Action minus = make_action(map, method, border_minus, -across, size);
  if (walked_plus <= walked_minus) return {plus, minus};
  return {minus, plus};
}

/// The p-quantile (0–1) of `values` (reordered); 0 for none.
double quantile(std::vector<double>& values, double p) {
  if (values.empty()) return 0.0;
  const auto k = values.begin() + std::ptrdiff_t(std::lround(p * double(values.size() - 1)));
  std::nth_element(values.begin(), k, values.end());
  return *k;
}

/// Whether the camera sees the table or the cloth at world point `p` (on the table plane):
/// inside the image and with a valid height there.
bool in_workspace(const HeightMap& map, const Eigen::Vector3d& p) {
  const Eigen::Vector2d px = map.camera.project(p).head<2>();
  const int u = int(std::lround(px.x())), v = int(std::lround(px.y()));
  return u >= 0 && v >= 0 && u < map.height_mm.cols && v < map.height_mm.rows && std::isfinite(map.height_mm(v, u));
}

/// How far (m, up to `wanted`) the action's grasp point can be pulled before the pull's end,
/// `margin` metres further on, leaves the workspace: the table as the camera sees it.
double reachable_distance(const HeightMap& map, const Action& a, double wanted, double margin) {
  constexpr double kStep = 0.005;  // m
  const Eigen::Vector3d start = pixel_to_world(map, a.grasp_px, 0.0);
  const Eigen::Vector3d direction(a.direction.x(), a.direction.y(), 0);
  double reached = 0;
  for (double d = kStep; d <= wanted + margin + 1e-9; d += kStep) {
    if (!in_workspace(map, start + d * direction)) break;
    reached = d;
  }
  return std::clamp(reached - margin, 0.0, wanted);
}

/// Every `stride`-th of the cloth's `border` pixels as a world point on the table plane.
std::vector<Eigen::Vector3d> border_points(const HeightMap& map, const std::vector<Eigen::Vector2i>& border,
                                           int stride) {
  std::vector<Eigen::Vector3d> points;
  for (size_t k = 0; k < border.size(); k += size_t(stride))
    points.push_back(pixel_to_world(map, border[k].cast<double>(), 0.0));
  return points;
}

/// How far (m, up to `wanted`, in steps of 5 mm) the whole cloth can follow a pull along
/// `direction` with every border point, `margin` metres further on, still in the workspace.
/// The cloth ahead of and beside the grasp is pushed along by at most the pull's length, so
/// this bounds where any of it can end up: a pull that only keeps its own end on the table
/// walked the cloth over the table's edge, pull after pull (docs/flattening.md, "the workspace").
double cloth_reachable_distance(const HeightMap& map, const std::vector<Eigen::Vector3d>& border,
                                const Eigen::Vector2d& direction, double wanted, double margin) {
  constexpr double kStep = 0.005;  // m
  const Eigen::Vector3d u(direction.x(), direction.y(), 0);
  for (double d = wanted; d > 0; d -= kStep) {
    bool fits = true;
    for (const Eigen::Vector3d& b : border)
      if (!in_workspace(map, b + (d + margin) * u)) {
        fits = false;
        break;
      }
    if (fits) return d;
  }
  return 0.0;
}

/// Pixels of the cloth border are this far apart (at most) in what cloth_reachable_distance checks.
constexpr int kBorderStride = 4;

/// How many of the cloth's border pixels run out of the workspace: beyond them, from the
/// kCutProbeFrom-th to the kCutProbeTo-th pixel on, the camera sees nothing (the image ends, or
/// there is no height: no table). The probe starts a few pixels out so that a band of depth
/// dropouts along the cloth's edge (the Kinect noise model, docs/rendering.md) is not taken for
/// the end of the table.
int cut_border_pixels(const HeightMap& map, const std::vector<Eigen::Vector2i>& border) {
  constexpr int kCutProbeFrom = 3, kCutProbeTo = 6;  // px
  const cv::Mat1f& h = map.height_mm;
  auto seen = [&](int u, int v) { return u >= 0 && v >= 0 && u < h.cols && v < h.rows && std::isfinite(h(v, u)); };
  const std::array<Eigen::Vector2i, 4> outwards{Eigen::Vector2i(1, 0), Eigen::Vector2i(-1, 0), Eigen::Vector2i(0, 1),
                                                Eigen::Vector2i(0, -1)};
  int cut = 0;
  for (const Eigen::Vector2i& p : border) {
    for (const Eigen::Vector2i& d : outwards) {
      if (on_cloth(map, (p + d).cast<double>())) continue;  // the cloth goes on that way
      bool nothing_seen = true;
      for (int k = kCutProbeFrom; k <= kCutProbeTo && nothing_seen; ++k) nothing_seen = !seen(p.x() + k * d.x(), p.y() + k * d.y());
      if (nothing_seen) {
        ++cut;
        break;
      }
    }
  }
  return cut;
}

/// Border pixels running out of the workspace that make a cloth cut by it (about 2 cm of its
/// border in the default camera; isolated pixels are noise).
constexpr int kMinCutBorderPixels = 10;

/// The pull that brings the cloth back towards the middle of the view when no wrinkle's pull
/// fits: grasp the border where it is furthest towards the middle and drag the cloth after it
/// (the cloth trails behind its grasp, so it is moved, not folded), by the cloth centroid's
/// offset from the middle, within [pull_min, pull_max]. Nothing if the cloth is centred.
/// `pixels`: the cloth's border pixels; `border`: the points of them cloth_reachable_distance checks.
/// `min_offset_m`: nothing either if the centroid is nearer the middle than that (m).
std::optional<Action> recentring_pull(const HeightMap& map, const PlannerParams& params, PlannerMethod method,
                                      const std::vector<Eigen::Vector2i>& pixels,
                                      const std::vector<Eigen::Vector3d>& border, double min_offset_m = 0.0) {
  const Eigen::Vector2d centroid = mask_centroid(map);
  const Eigen::Vector2d middle(0.5 * (map.mask.cols - 1), 0.5 * (map.mask.rows - 1));
  const Eigen::Vector2d offset_px = middle - centroid;
  if (offset_px.norm() < 1.0) return std::nullopt;
  const Eigen::Vector2d toward = offset_px.normalized();
  if (pixels.empty()) return std::nullopt;
  const auto leading = std::max_element(pixels.begin(), pixels.end(), [&](const auto& a, const auto& b) {
    return a.template cast<double>().dot(toward) < b.template cast<double>().dot(toward);
  });
  const double offset_m = (pixel_to_world(map, middle, 0.0) - pixel_to_world(map, centroid, 0.0)).norm();
  if (offset_m < min_offset_m) return std::nullopt;
  PullSize size{params.force_max, std::clamp(offset_m, params.pull_min, params.pull_max), std::nullopt};
  Action a = make_action(map, method, leading->cast<double>(), toward, size);
  a.distance = cloth_reachable_distance(map, border, a.direction, a.distance, kWorkspaceMargin);
  if (a.distance < params.pull_min) return std::nullopt;
  const Eigen::Vector3d end = pixel_to_world(map, a.grasp_px, height_at(map, a.grasp_px)) +
                              a.distance * Eigen::Vector3d(a.direction.x(), a.direction.y(), 0);
  a.pull_end_px = map.camera.project(end).head<2>();
  a.wrinkle_rank = 0;
  return a;
}

/// No wrinkle left, but the cloth runs out of the workspace (out of the camera's view, off the
/// table): the part the camera does not see is not known to be flat, so the cloth is dragged
/// back towards the middle instead of halting. Only if that moves it by at least pull_min: a
/// cloth wider than the view and centred in it is not pulled to and fro.
std::optional<Action> recentring_before_halting(const HeightMap& map, const PlannerParams& params,
                                                PlannerMethod method) {
  const std::vector<Eigen::Vector2i> border_px = border_pixels(map);
  if (cut_border_pixels(map, border_px) < kMinCutBorderPixels) return std::nullopt;
  return recentring_pull(map, params, method, border_px, border_points(map, border_px, kBorderStride), params.pull_min);
}

}  // namespace

WrinkleMethod wrinkle_method_of(PlannerMethod method) {
  return method == PlannerMethod::clustering ? WrinkleMethod::clustering : WrinkleMethod::geometry;
}


WrinkleSlack wrinkle_slack(const Wrinkle& wrinkle, const HeightMap& map) {
  WrinkleSlack s;
  if (wrinkle.height_mm && wrinkle.width_mm) {
    s.height_m = *wrinkle.height_mm / 1000.0;
    s.width_m = *wrinkle.width_mm / 1000.0;
  } else {
    // Crest: the 90th percentile of the wrinkle's pixels; base: the 10th percentile of the
    // cloth around it (its bounding box grown by its width each way), so the valleys that
    // clustering leaves out of the wrinkle still count.
    const double width_px = double(wrinkle.pixel_count) / std::max(wrinkle.length_px, 1.0);
    std::vector<double> crest, around;
    Eigen::Vector2i low = wrinkle.ridge_px.empty() ? Eigen::Vector2i(0, 0) : wrinkle.ridge_px.front(), high = low;
    for (const auto& px : wrinkle.ridge_px) {
      low = low.cwiseMin(px), high = high.cwiseMax(px);
      const float h = map.height_mm(px.y(), px.x());
      if (std::isfinite(h)) crest.push_back(double(h));
    }
    const int grow = int(std::ceil(width_px));
    for (int v = std::max(low.y() - grow, 0); v <= std::min(high.y() + grow, map.height_mm.rows - 1); ++v)
      for (int u = std::max(low.x() - grow, 0); u <= std::min(high.x() + grow, map.height_mm.cols - 1); ++u)
        if (map.mask(v, u) && std::isfinite(map.height_mm(v, u))) around.push_back(double(map.height_mm(v, u)));
    s.height_m = (quantile(crest, 0.9) - quantile(around, 0.1)) / 1000.0;
    s.width_m = width_px * map.mm_per_px / 1000.0;
  }
  s.height_m = std::max(s.height_m, 0.0), s.width_m = std::max(s.width_m, 0.0);
  s.slack_m = 2.0 * std::hypot(s.width_m / 2.0, s.height_m) - s.width_m;
  return s;
}

double pull_strength(const Wrinkle& wrinkle, PlannerMethod method, const PlannerParams& params) {
  return std::clamp(wrinkle_strength_mm_px(wrinkle, wrinkle_method_of(method)) / params.score_for_max, 0.0, 1.0);
}

Eigen::Vector3d pixel_to_world(const HeightMap& map, const Eigen::Vector2d& px, double height_mm) {
  return map.camera.camera_to_world * point_above_table(map.camera, map.table, px.x(), px.y(), height_mm);
}

// Paper §3.4: the top-scored wrinkle's perpendicular bisector, grasped at its nearer
// intersection with the cloth border and pulled away from the wrinkle. Added here: a pull
// that would take its end or any part of the cloth out of the workspace (off the table, out
// of the camera's view) is replaced by the same wrinkle's farther intersection, then by the
// next wrinkles' pulls; if none fits whole, the one reaching furthest is shortened to fit; if
// none reaches pull_min, the cloth is dragged back towards the middle (recentring_pull). With no
// wrinkle: nothing, unless the cloth runs out of the workspace (recentring_before_halting).
std::optional<Action> plan_heuristic(const HeightMap& map, const std::vector<Wrinkle>& wrinkles,
                                     const PlannerParams& params, PlannerMethod method) {
  if (wrinkles.empty()) return recentring_before_halting(map, params, method);
  std::vector<size_t> by_score(wrinkles.size());
  for (size_t k = 0; k < by_score.size(); ++k) by_score[k] = k;
  std::stable_sort(by_score.begin(), by_score.end(),
                   [&](size_t a, size_t b) { return wrinkles[a].score > wrinkles[b].score; });
  constexpr size_t kWrinklesTried = 3;
  const std::vector<Eigen::Vector2i> border_px = border_pixels(map);
  const std::vector<Eigen::Vector3d> border = border_points(map, border_px, kBorderStride);
  std::optional<Action> best;
  double best_reach = -1;
  for (size_t k = 0; k < std::min(kWrinklesTried, by_score.size()); ++k) {
    for (const Action& candidate : bisector_pulls(map, wrinkles[by_score[k]], params, method)) {
      Action a = candidate;
      a.wrinkle_rank = int(by_score[k]) + 1;
      const double reach = std::min(reachable_distance(map, a, a.distance, kWorkspaceMargin),
                                    cloth_reachable_distance(map, border, a.direction, a.distance, kWorkspaceMargin));
      if (reach >= a.distance) return a;
      if (reach > best_reach) best_reach = reach, best = a;
    }
  }
  if (best_reach < params.pull_min) {
    if (std::optional<Action> back = recentring_pull(map, params, method, border_px, border)) return back;
    return best;  // nothing fits and the cloth is centred: the furthest-reaching pull, whole
  }
  best->distance = best_reach;
  const Eigen::Vector3d end = pixel_to_world(map, best->grasp_px, height_at(map, best->grasp_px)) +
                              best_reach * Eigen::Vector3d(best->direction.x(), best->direction.y(), 0);
  best->pull_end_px = map.camera.project(end).head<2>();
  return best;
}

std::optional<Action> plan_random(const HeightMap& map, const PlannerParams& params, std::uint64_t seed) {
  const auto border = border_pixels(map);
  if (border.empty()) return std::nullopt;
  std::mt19937_64 rng(seed);
  const Eigen::Vector2d grasp = border[size_t(rng() % border.size())].cast<double>();
  const double strength = double(rng() >> 11) * 0x1.0p-53;
  return make_action(map, PlannerMethod::random, grasp, away_from(mask_centroid(map), grasp),
                     size_from_strength(params, strength));
}

std::optional<Action> plan_corner(const HeightMap& map, const PlannerParams& params) {
  const auto border = border_pixels(map);
  if (border.empty()) return std::nullopt;
  const auto highest = std::max_element(border.begin(), border.end(), [&](const auto& a, const auto& b) {
    return height_at(map, a.template cast<double>()) < height_at(map, b.template cast<double>());
  });
  const Eigen::Vector2d grasp = highest->cast<double>();
  return make_action(map, PlannerMethod::corner, grasp, away_from(mask_centroid(map), grasp),
                     size_from_strength(params, 1.0));
}

}  // namespace clothloop
