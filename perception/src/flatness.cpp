// Flatness indexes (paper §4.2; docs/design.md "Flatness indexes and calibration").

#include "clothloop/perception/flatness.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "flatness_internal.h"

namespace clothloop {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

}  // namespace

namespace flatness_detail {

void plane_fit_gradients(const HeightMap& map, double sigma, int band_rows, cv::Mat1f& grad_u,
                         cv::Mat1f& grad_v, cv::Mat1b& on_cloth) {
  if (band_rows < 1) throw std::invalid_argument("plane_fit_gradients: band_rows must be at least 1");
  const cv::Mat1f& height = map.height_mm;
  grad_u = cv::Mat1f(height.size(), 0.0f);
  grad_v = cv::Mat1f(height.size(), 0.0f);
  on_cloth = cv::Mat1b(height.size(), uchar(0));
  for (int v = 0; v < height.rows; ++v)
    for (int u = 0; u < height.cols; ++u)
      on_cloth(v, u) = (map.mask(v, u) && std::isfinite(height(v, u))) ? 255 : 0;
  const cv::Rect box = cv::boundingRect(on_cloth);
  if (box.empty()) return;
  const double spacing = map.mm_per_px;

  if (!(sigma > 0)) {
    const auto on = [&](int u, int v) {
      return u >= 0 && v >= 0 && u < height.cols && v < height.rows && on_cloth(v, u);
    };
    const auto derivative = [&](int u, int v, int du, int dv) {
      const bool ahead = on(u + du, v + dv), behind = on(u - du, v - dv);
      if (ahead && behind) return (height(v + dv, u + du) - height(v - dv, u - du)) / (2 * spacing);
      if (ahead) return (height(v + dv, u + du) - height(v, u)) / spacing;
      if (behind) return (height(v, u) - height(v - dv, u - du)) / spacing;
      return 0.0;
    };
    for (int v = box.y; v < box.y + box.height; ++v)
      for (int u = box.x; u < box.x + box.width; ++u)
        if (on_cloth(v, u)) grad_u(v, u) = float(derivative(u, v, 1, 0)), grad_v(v, u) = float(derivative(u, v, 0, 1));
    return;
  }

  // Window moments by separable correlations over the cloth's bounding box plus a margin:
  // S_ab = Σ w·g·du^a·dv^b and T_ab = Σ w·g·h·du^a·dv^b with w = 1 on the cloth.
  const int radius = std::max(1, int(std::ceil(3 * sigma)));
  const cv::Rect roi = (box + cv::Size(2 * radius, 2 * radius) - cv::Point(radius, radius)) &
                       cv::Rect(0, 0, height.cols, height.rows);
  double reference = 0.0;  // subtracted from h for conditioning; slopes do not change
  for (int v = box.y; v < box.y + box.height && reference == 0.0; ++v)
    for (int u = box.x; u < box.x + box.width; ++u)
      if (on_cloth(v, u)) {
        reference = height(v, u);
        break;
      }
  cv::Mat1d k0(2 * radius + 1, 1), k1(k0.size()), k2(k0.size());
  for (int i = -radius; i <= radius; ++i) {
    const double g = std::exp(-0.5 * i * i / (sigma * sigma));
    k0(i + radius) = g, k1(i + radius) = i * g, k2(i + radius) = i * i * g;
  }
  // The nine moment images are made a band of rows at a time, each band with `radius` rows of
  // context on either side: an output row sees exactly the input rows it sees in one pass over
  // the whole box (the rows beyond the box are zero in both), and every row and column is
  // filtered by the same arithmetic, so the slopes do not depend on the band height. Nine
  // whole-box images of doubles were the largest allocation of an episode (13 MB at 640 × 480).
  cv::Mat1d w, wh, s0, su, sv, suu, svv, suv, t0, tu, tv;
  const auto correlate = [](const cv::Mat1d& image, const cv::Mat1d& along_u, const cv::Mat1d& along_v,
                            cv::Mat1d& out) {
    cv::sepFilter2D(image, out, CV_64F, along_u, along_v, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
  };
  for (int band = 0; band < roi.height; band += band_rows) {
    const int first = std::max(0, band - radius);  // rows of the roi held: [first, last)
    const int last = std::min(roi.height, band + band_rows + radius);
    w.create(last - first, roi.width);
    wh.create(last - first, roi.width);
    for (int v = 0; v < w.rows; ++v)
      for (int u = 0; u < w.cols; ++u) {
        const int y = v + first + roi.y, x = u + roi.x;
        const bool on = on_cloth(y, x) != 0;
        w(v, u) = on ? 1.0 : 0.0;
        wh(v, u) = on ? height(y, x) - reference : 0.0;
      }
    correlate(w, k0, k0, s0), correlate(w, k1, k0, su), correlate(w, k0, k1, sv);
    correlate(w, k2, k0, suu), correlate(w, k0, k2, svv), correlate(w, k1, k1, suv);
    correlate(wh, k0, k0, t0), correlate(wh, k1, k0, tu), correlate(wh, k0, k1, tv);
    for (int v = band - first; v < std::min(roi.height, band + band_rows) - first; ++v)
      for (int u = 0; u < w.cols; ++u) {
        if (!(w(v, u) > 0)) continue;
        // Weighted least-squares plane h = a + b_u·du + b_v·dv, in centred form:
        // [c_uu c_uv; c_uv c_vv]·b = [c_hu; c_hv].
        const double n = s0(v, u);
        const double mu = su(v, u) / n, mv = sv(v, u) / n, mh = t0(v, u) / n;
        const double cuu = suu(v, u) / n - mu * mu, cvv = svv(v, u) / n - mv * mv;
        const double cuv = suv(v, u) / n - mu * mv;
        const double chu = tu(v, u) / n - mh * mu, chv = tv(v, u) / n - mh * mv;
        const double det = cuu * cvv - cuv * cuv;
        double bu = 0.0, bv = 0.0;
        if (det > 1e-6) {
          bu = (cvv * chu - cuv * chv) / det;
          bv = (cuu * chv - cuv * chu) / det;
        } else {  // the cloth here is a line of pixels: fit along it only
          if (cuu > 1e-3) bu = chu / cuu;
          if (cvv > 1e-3) bv = chv / cvv;
        }
        grad_u(v + first + roi.y, u + roi.x) = float(bu / spacing);
        grad_v(v + first + roi.y, u + roi.x) = float(bv / spacing);
      }
  }
}

}  // namespace flatness_detail

std::vector<double> normal_direction_histogram(const HeightMap& height_map,
                                               const NormalHistogramParams& params) {
  if (params.azimuth_sectors < 1 || !(params.ring_width_deg > 0) || !(params.vertical_bin_deg > 0))
    throw std::invalid_argument("normal_direction_histogram: bad bin parameters");
  const int rings = std::max(1, int(std::ceil((90.0 - params.vertical_bin_deg) / params.ring_width_deg)));
  std::vector<double> histogram(size_t(1 + rings * params.azimuth_sectors), 0.0);
  const cv::Mat1f& height = height_map.height_mm;
  if (height.empty() || !(height_map.mm_per_px > 0)) return histogram;

  // Height gradient per cloth pixel (mm of height per mm on the table), see plane_fit_gradients().
  cv::Mat1f grad_u, grad_v;
  cv::Mat1b on_cloth;
  flatness_detail::plane_fit_gradients(height_map, params.smoothing_sigma_px, flatness_detail::kGradientBandRows,
                                       grad_u, grad_v, on_cloth);
  const double sector_width = 2 * std::numbers::pi / params.azimuth_sectors;
  for (int v = 0; v < height.rows; ++v)
    for (int u = 0; u < height.cols; ++u) {
      if (!on_cloth(v, u)) continue;
      const double gu = grad_u(v, u), gv = grad_v(v, u);
      // Normal (−gu, −gv, 1): its angle from the table normal is atan(|∇h|).
      const double tilt = std::atan(std::hypot(gu, gv));
      size_t bin = 0;
      if (tilt >= params.vertical_bin_deg * kDegree) {
        const int ring = std::min(rings - 1, int((tilt / kDegree - params.vertical_bin_deg) / params.ring_width_deg));
        // Sectors are centred on the image axes (sector 0 spans −22.5°…22.5° of +u for 8):
        // a slope along an axis then never straddles two sectors through rounding noise.
        double azimuth = std::atan2(-gv, -gu) + sector_width / 2;
        if (azimuth < 0) azimuth += 2 * std::numbers::pi;
        const int sector = int(azimuth / sector_width) % params.azimuth_sectors;
        bin = size_t(1 + ring * params.azimuth_sectors + sector);
      }
      histogram[bin] += 1.0;
    }
  return histogram;
}

double global_wrinkledness(const HeightMap& height_map, const NormalHistogramParams& params) {
  const std::vector<double> histogram = normal_direction_histogram(height_map, params);
  double total = 0.0;
  for (const double count : histogram) total += count;
  if (!(total > 0)) return 0.0;
  double entropy = 0.0;
  for (const double count : histogram)
    if (count > 0) entropy -= count / total * std::log(count / total);
  return entropy;
}

double projected_area_from_mask(const HeightMap& height_map) {
  double area = 0.0;
  for (int v = 0; v < height_map.mask.rows; ++v)
    for (int u = 0; u < height_map.mask.cols; ++u) {
      if (!height_map.mask(v, u)) continue;
      const float h = height_map.height_mm(v, u);
      area += pixel_area_m2(height_map.camera, height_map.table, u, v, std::isfinite(h) ? h : 0.0);
    }
  return area;
}

double coverage_from_mask(const HeightMap& height_map, double flat_area_m2) {
  if (!(flat_area_m2 > 0)) throw std::invalid_argument("coverage_from_mask: flat area must be positive");
  return projected_area_from_mask(height_map) / flat_area_m2;
}

double projected_area_from_mesh(const ClothMesh& mesh, double cell_m) {
  if (!(cell_m > 0)) throw std::invalid_argument("projected_area_from_mesh: cell size must be positive");
  if (mesh.positions.empty() || mesh.faces.empty()) return 0.0;
  Eigen::Vector2d lo = mesh.positions[0].head<2>(), hi = lo;
  for (const auto& p : mesh.positions) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
  // Cell (i, j) has its centre at lo + (i + ½, j + ½)·cell.
  const int cols = int(std::ceil((hi.x() - lo.x()) / cell_m)) + 1;
  const int rows = int(std::ceil((hi.y() - lo.y()) / cell_m)) + 1;
  std::vector<unsigned char> covered(size_t(cols) * size_t(rows), 0);
  for (const auto& face : mesh.faces) {
    const Eigen::Vector2d a = mesh.positions[size_t(face[0])].head<2>();
    const Eigen::Vector2d b = mesh.positions[size_t(face[1])].head<2>();
    const Eigen::Vector2d c = mesh.positions[size_t(face[2])].head<2>();
    const auto cross = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
      return (q.x() - p.x()) * (r.y() - p.y()) - (q.y() - p.y()) * (r.x() - p.x());
    };
    const double area2 = cross(a, b, c);
    if (area2 == 0) continue;  // seen edge-on: covers nothing
    const double sign = area2 > 0 ? 1.0 : -1.0;
    const Eigen::Vector2d box_lo = a.cwiseMin(b).cwiseMin(c), box_hi = a.cwiseMax(b).cwiseMax(c);
    const int i0 = std::max(0, int(std::floor((box_lo.x() - lo.x()) / cell_m - 0.5)));
    const int i1 = std::min(cols - 1, int(std::ceil((box_hi.x() - lo.x()) / cell_m - 0.5)));
    const int j0 = std::max(0, int(std::floor((box_lo.y() - lo.y()) / cell_m - 0.5)));
    const int j1 = std::min(rows - 1, int(std::ceil((box_hi.y() - lo.y()) / cell_m - 0.5)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p = lo + cell_m * Eigen::Vector2d(i + 0.5, j + 0.5);
        // Inside (edges included, so cells on a shared edge are never missed by both).
        if (sign * cross(a, b, p) >= 0 && sign * cross(b, c, p) >= 0 && sign * cross(c, a, p) >= 0)
          covered[size_t(j) * size_t(cols) + size_t(i)] = 1;
      }
  }
  size_t count = 0;
  for (const unsigned char cell : covered) count += cell;
  return double(count) * cell_m * cell_m;
}

double coverage_from_mesh(const ClothMesh& mesh, double flat_area_m2, double cell_m) {
  if (!(flat_area_m2 > 0)) throw std::invalid_argument("coverage_from_mesh: flat area must be positive");
  return projected_area_from_mesh(mesh, cell_m) / flat_area_m2;
}

Flatness make_flatness(double global_raw, std::optional<double> local_raw, double coverage_raw,
                       const Calibration& calibration) {
  const auto value = [](double raw, const std::optional<CalibrationRange>& range) {
    FlatnessValue result{raw, std::nullopt};
    if (range) result.normalised = normalise(raw, range->min, range->max);
    return result;
  };
  Flatness flatness;
  flatness.global = value(global_raw, calibration.global);
  if (local_raw) flatness.local = value(*local_raw, calibration.local);
  flatness.coverage = value(coverage_raw, calibration.coverage);
  return flatness;
}

}  // namespace clothloop
