// Steps 2 and 3 of the geometry-based analysis (paper §3.3.2; docs/design.md steps 2–4):
// Gaussian-derivative curvatures, shape index and types, and multi-scale ridges.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <opencv2/imgproc.hpp>

#include "geometry_internal.h"

namespace clothloop {

const char* to_string(ShapeType type) {
  switch (type) {
    case ShapeType::none: return "none";
    case ShapeType::flat: return "flat";
    case ShapeType::cup: return "cup";
    case ShapeType::trough: return "trough";
    case ShapeType::rut: return "rut";
    case ShapeType::saddle_rut: return "saddle_rut";
    case ShapeType::saddle: return "saddle";
    case ShapeType::saddle_ridge: return "saddle_ridge";
    case ShapeType::ridge: return "ridge";
    case ShapeType::dome: return "dome";
    case ShapeType::cap: return "cap";
  }
  return "unknown";
}

bool is_convex(ShapeType type) {
  return type == ShapeType::saddle_ridge || type == ShapeType::ridge || type == ShapeType::dome ||
         type == ShapeType::cap;
}

double shape_index(double kappa_a, double kappa_b) {
  const double sum = kappa_a + kappa_b, difference = kappa_a - kappa_b;
  if (difference <= 0.0) return sum > 0 ? 1.0 : (sum < 0 ? -1.0 : 0.0);  // umbilic
  return 2.0 / std::numbers::pi * std::atan(sum / difference);
}

ShapeType classify_shape(double kappa_a, double kappa_b, double flat_curvedness_per_mm) {
  const double curvedness = std::sqrt(0.5 * (kappa_a * kappa_a + kappa_b * kappa_b));
  if (!(curvedness >= flat_curvedness_per_mm)) return ShapeType::flat;
  const double s = shape_index(kappa_a, kappa_b);
  // Bin k ∈ 0 … 8 of width 1/4 centred on −1 + k/4; the end bins are half as wide.
  const int bin = std::clamp(int(std::floor((s + 1.0) * 4.0 + 0.5)), 0, 8);
  return ShapeType(int(ShapeType::cup) + bin);
}

}  // namespace clothloop

namespace clothloop::geometry_detail {
namespace {

/// 1-D Gaussian kernels of radius r: smoothing (Σ = 1), first derivative (exact on linear
/// functions) and second derivative (exact on quadratics), for cv::sepFilter2D (correlation).
struct GaussianKernels {
  cv::Mat1d smooth, first, second;
};

GaussianKernels gaussian_kernels(double sigma, int radius) {
  const int size = 2 * radius + 1;
  GaussianKernels k{cv::Mat1d(size, 1), cv::Mat1d(size, 1), cv::Mat1d(size, 1)};
  double sum = 0, moment2 = 0;
  std::vector<double> g(size);
  for (int i = 0; i < size; ++i) {
    const double x = i - radius;
    g[i] = std::exp(-0.5 * x * x / (sigma * sigma));
    sum += g[i];
    moment2 += x * x * g[i];
  }
  const double mean_x2 = moment2 / sum;
  double first_norm = 0, second_norm = 0;
  for (int i = 0; i < size; ++i) {
    const double x = i - radius;
    first_norm += x * x * g[i];
    second_norm += (x * x - mean_x2) * g[i] * x * x / 2.0;
  }
  for (int i = 0; i < size; ++i) {
    const double x = i - radius;
    k.smooth(i) = g[i] / sum;
    k.first(i) = x * g[i] / first_norm;
    k.second(i) = (x * x - mean_x2) * g[i] / second_norm;
  }
  return k;
}

float bilinear(const cv::Mat1f& image, double u, double v) {
  u = std::clamp(u, 0.0, double(image.cols - 1));
  v = std::clamp(v, 0.0, double(image.rows - 1));
  const int u0 = std::min(int(u), image.cols - 2 < 0 ? 0 : image.cols - 2);
  const int v0 = std::min(int(v), image.rows - 2 < 0 ? 0 : image.rows - 2);
  const int u1 = std::min(u0 + 1, image.cols - 1), v1 = std::min(v0 + 1, image.rows - 1);
  const double a = u - u0, b = v - v0;
  return float((1 - a) * (1 - b) * image(v0, u0) + a * (1 - b) * image(v0, u1) +
               (1 - a) * b * image(v1, u0) + a * b * image(v1, u1));
}

}  // namespace

std::byte* ScratchImages::reserve(size_t bytes) {
  if (buffer_.size() < bytes) buffer_.resize(bytes);
  return buffer_.data();
}

Derivatives& ScratchImages::derivatives(cv::Size size) {
  const size_t area = size_t(size.area());
  float* data = reinterpret_cast<float*>(reserve(5 * area * sizeof(float)));
  // Headers over the buffer: cv::sepFilter2D writes into them in place (same size and type).
  Derivatives& d = derivatives_;
  cv::Mat1f* images[5] = {&d.hx, &d.hy, &d.hxx, &d.hxy, &d.hyy};
  for (int k = 0; k < 5; ++k) *images[k] = cv::Mat1f(size.height, size.width, data + size_t(k) * area);
  return d;
}

void ScratchImages::accumulators(cv::Size size, cv::Mat1d& sum, cv::Mat1i& count) {
  const size_t area = size_t(size.area());
  std::byte* data = reserve(area * (sizeof(double) + sizeof(int)));  // the doubles first: aligned
  sum = cv::Mat1d(size.height, size.width, reinterpret_cast<double*>(data));
  count = cv::Mat1i(size.height, size.width, reinterpret_cast<int*>(data + area * sizeof(double)));
}

ScratchImages& scratch_images() {
  thread_local ScratchImages scratch;
  return scratch;
}

namespace {

/// κa, κb and the image-plane direction of κa at one pixel (see principal_curvatures()).
struct PixelCurvature {
  float kappa_a, kappa_b;
  cv::Vec2f direction_a;
};

PixelCurvature curvature_at(const Derivatives& d, int v, int u) {
  const double hx = d.hx(v, u), hy = d.hy(v, u);
  const double g = 1.0 + hx * hx + hy * hy;
  // Shape operator W = I⁻¹ II of the Monge patch, with the second fundamental form taken
  // for the downward normal so that a raised crest (h_xx < 0) has positive curvature.
  const double e = -d.hxx(v, u) / std::sqrt(g), f = -d.hxy(v, u) / std::sqrt(g),
               gg = -d.hyy(v, u) / std::sqrt(g);
  const double E = 1 + hx * hx, F = hx * hy, G = 1 + hy * hy;
  const double inv = 1.0 / (E * G - F * F);  // = 1/g
  const double w00 = (G * e - F * f) * inv, w01 = (G * f - F * gg) * inv;
  const double w10 = (E * f - F * e) * inv, w11 = (E * gg - F * f) * inv;
  const double mean = 0.5 * (w00 + w11);                // H (crest positive)
  const double gauss = w00 * w11 - w01 * w10;           // K
  const double root = std::sqrt(std::max(mean * mean - gauss, 0.0));
  const double ka = mean + root, kb = mean - root;
  // Eigenvector of W for κa: a row of (W − κa·1) is orthogonal to it.
  double du = w01, dv = ka - w00;
  const double du2 = ka - w11, dv2 = w10;
  if (du2 * du2 + dv2 * dv2 > du * du + dv * dv) du = du2, dv = dv2;
  const double norm = std::sqrt(du * du + dv * dv);
  const cv::Vec2f direction = norm > 1e-12 ? cv::Vec2f(float(du / norm), float(dv / norm))
                                           : cv::Vec2f(1, 0);  // umbilic: every direction is principal
  return {float(ka), float(kb), direction};
}

/// Calls visit(first, d) for consecutive bands of `band_rows` rows of `surface_mm` (the last
/// one shorter), d holding the Gaussian derivatives (σ, radius in px) of rows
/// [first, first + d.hx.rows) over this thread's scratch buffer. Each band is filtered as a
/// region of the whole image: OpenCV's filters read the rows around a region from the image it
/// lies in and replicate only beyond that image's own border, so a band holds exactly the rows
/// of a filter over the whole image, whatever its height.
template <class Visit>
void for_each_derivative_band(const cv::Mat1f& surface_mm, double sigma_px, int radius_px, double mm_per_px,
                              int band_rows, Visit&& visit) {
  if (band_rows < 1) throw std::invalid_argument("derivative bands need at least one row");
  const GaussianKernels k = gaussian_kernels(sigma_px, radius_px);
  // Float kernels with the metric scale folded in: one pass per derivative, no conversions.
  const double s1 = 1.0 / mm_per_px, s2 = s1 * s1;
  const auto as_float = [](const cv::Mat1d& kernel, double scale) {
    cv::Mat1f out;
    kernel.convertTo(out, CV_32F, scale);
    return out;
  };
  const cv::Mat1f first_u = as_float(k.first, s1), smooth = as_float(k.smooth, 1.0), first_v = as_float(k.first, 1.0);
  const cv::Mat1f second_u = as_float(k.second, s2), smooth_u2 = as_float(k.smooth, s2), first_u2 = as_float(k.first, s2);
  const cv::Mat1f smooth_u1 = as_float(k.smooth, s1), second_v = as_float(k.second, 1.0);
  const auto filter = [](const cv::Mat1f& band, const cv::Mat1f& along_u, const cv::Mat1f& along_v, cv::Mat1f& out) {
    cv::sepFilter2D(band, out, CV_32F, along_u, along_v, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  };
  for (int first = 0; first < surface_mm.rows; first += band_rows) {
    const cv::Mat1f band = surface_mm.rowRange(first, std::min(surface_mm.rows, first + band_rows));
    Derivatives& d = scratch_images().derivatives(band.size());
    filter(band, first_u, smooth, d.hx);
    filter(band, smooth_u1, first_v, d.hy);
    filter(band, second_u, smooth, d.hxx);
    filter(band, smooth_u2, second_v, d.hyy);
    filter(band, first_u2, first_v, d.hxy);
    visit(first, d);
  }
}

}  // namespace

void principal_curvatures(const cv::Mat1f& surface_mm, const cv::Mat1b& mask, double sigma_px, int radius_px,
                          double mm_per_px, Curvatures& c, int band_rows) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.kappa_a.create(mask.size());
  c.kappa_b.create(mask.size());
  c.direction_a.create(mask.size());
  for_each_derivative_band(surface_mm, sigma_px, radius_px, mm_per_px, band_rows, [&](int first, const Derivatives& d) {
    for (int row = 0; row < d.hx.rows; ++row) {
      const int v = first + row;
      for (int u = 0; u < mask.cols; ++u) {
        if (!mask(v, u)) {
          c.kappa_a(v, u) = c.kappa_b(v, u) = nan;
          c.direction_a(v, u) = cv::Vec2f(0, 0);
          continue;
        }
        const PixelCurvature k = curvature_at(d, row, u);
        c.kappa_a(v, u) = k.kappa_a;
        c.kappa_b(v, u) = k.kappa_b;
        c.direction_a(v, u) = k.direction_a;
      }
    }
  });
}

cv::Mat1b detect_ridges(const cv::Mat1f& surface_everywhere_mm, const cv::Mat1b& mask,
                        double mm_per_px, const GeometryParams& params, int band_rows) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  thread_local cv::Mat1f base;
  const int base_radius = std::max(1, int(std::ceil(3.0 * params.pyramid_sigma0_px)));
  if (params.pyramid_sigma0_px > 0)
    cv::GaussianBlur(surface_everywhere_mm, base, cv::Size(2 * base_radius + 1, 2 * base_radius + 1),
                     params.pyramid_sigma0_px, params.pyramid_sigma0_px, cv::BORDER_REPLICATE);
  else
    surface_everywhere_mm.copyTo(base);
  cv::Mat1b ridges(mask.size(), uchar(0));
  const int radius0 = params.derivative_kernel_px / 2;
  // Of the curvatures only κa is kept as an image (its neighbours are compared below); the
  // direction is needed at the pixels above the threshold alone, kept with them.
  thread_local cv::Mat1f kappa_a;
  struct Candidate {
    cv::Point pixel;
    cv::Vec2f direction;  // of κa
  };
  std::vector<Candidate> candidates;
  for (int level = 0; level < params.pyramid_levels; ++level) {
    // Level i of the pyramid, realised at full resolution: the derivative scale grows by the
    // ratio per level (the same scales as subsampling by 1.5, without losing ridge position).
    const double scale = std::pow(params.pyramid_ratio, level);
    const double sigma = params.derivative_sigma_px * scale;
    const int radius = std::max(radius0, int(std::ceil(radius0 * scale - 1e-9)));
    const double threshold = params.ridge_threshold_per_mm[level];
    kappa_a.create(mask.size());
    candidates.clear();
    for_each_derivative_band(base, sigma, radius, mm_per_px, band_rows, [&](int first, const Derivatives& d) {
      for (int row = 0; row < d.hx.rows; ++row) {
        const int v = first + row;
        for (int u = 0; u < mask.cols; ++u) {
          if (!mask(v, u)) {
            kappa_a(v, u) = nan;
            continue;
          }
          const PixelCurvature k = curvature_at(d, row, u);
          kappa_a(v, u) = k.kappa_a;
          if (k.kappa_a > threshold) candidates.push_back({{u, v}, k.direction_a});
        }
      }
    });
    for (const Candidate& c : candidates) {
      // A ridge point: κa is a local maximum across the ridge, i.e. along its own direction.
      const int u = c.pixel.x, v = c.pixel.y;
      const float k = kappa_a(v, u);
      const double ahead = bilinear(kappa_a, u + c.direction[0], v + c.direction[1]);
      const double behind = bilinear(kappa_a, u - c.direction[0], v - c.direction[1]);
      if (!(k >= ahead && k >= behind)) continue;  // NaN neighbours (off cloth) never pass
      ridges(v, u) = 255;
    }
  }
  return ridges;
}

void thin(cv::Mat1b& mask) {
  // Zhang & Suen (1984): alternate two sub-iterations removing boundary pixels that are not
  // needed for connectivity, until nothing changes. Only the foreground pixels are visited.
  cv::Mat1b image;
  cv::copyMakeBorder(mask, image, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  std::vector<cv::Point> foreground, removal;
  for (int y = 1; y < image.rows - 1; ++y)
    for (int x = 1; x < image.cols - 1; ++x)
      if (image(y, x)) foreground.emplace_back(x, y);
  bool changed = true;
  while (changed) {
    changed = false;
    for (int pass = 0; pass < 2; ++pass) {
      removal.clear();
      for (const cv::Point& q : foreground) {
        const int x = q.x, y = q.y;
        if (!image(y, x)) continue;
        // Neighbours P2 … P9 clockwise from north.
        const int p[8] = {image(y - 1, x) > 0,     image(y - 1, x + 1) > 0,
                          image(y, x + 1) > 0,     image(y + 1, x + 1) > 0,
                          image(y + 1, x) > 0,     image(y + 1, x - 1) > 0,
                          image(y, x - 1) > 0,     image(y - 1, x - 1) > 0};
        int count = 0, transitions = 0;
        for (int i = 0; i < 8; ++i) {
          count += p[i];
          transitions += (!p[i] && p[(i + 1) % 8]);
        }
        if (count < 2 || count > 6 || transitions != 1) continue;
        const bool keep = pass == 0 ? (p[0] && p[2] && p[4]) || (p[2] && p[4] && p[6])
                                    : (p[0] && p[2] && p[6]) || (p[0] && p[4] && p[6]);
        if (!keep) removal.push_back(q);
      }
      for (const cv::Point& q : removal) image(q.y, q.x) = 0;
      changed = changed || !removal.empty();
    }
    std::erase_if(foreground, [&](const cv::Point& q) { return !image(q.y, q.x); });
  }
  image(cv::Rect(1, 1, mask.cols, mask.rows)).copyTo(mask);
}

}  // namespace clothloop::geometry_detail
