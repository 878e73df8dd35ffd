// Step 1 of the geometry-based analysis (paper §3.3.1, Fig. 3b; docs/design.md step 1): a
// piecewise bicubic B-spline surface with C1 joins, averaged over shifted tilings.
//
// Patch geometry: patch (i, j) of a tiling covers the pixels [o + iP, o + iP + P) in u and
// likewise in v; its parameter domain is the square between the outer pixel edges, so
// neighbouring patches meet on a common line halfway between two pixels. On that domain each
// patch is an open (clamped) uniform cubic B-spline with n × n control points (n − 3 equal
// spans per axis).
//
// Fit: least squares on the patch's valid pixels. For a fully valid patch the fit separates:
// C = A Z Aᵀ with the fixed projection A = (BᵀB)⁻¹Bᵀ (n × P), precomputed once; this is the
// hot path. A patch with missing pixels (cloth border, holes, image border) solves its own
// weighted normal equations, with a tiny control-net smoothness term so that control points
// without data continue the surface smoothly instead of being undetermined.
//
// C1 joins (paper Fig. 3b): with clamped knots the boundary row of control points is the
// surface on the boundary; two patches meet C0 when their boundary rows coincide and C1 when
// each boundary point is the midpoint of its two inner neighbours across the boundary (equal
// span lengths on both sides). We therefore set every shared boundary point to that midpoint
// (the corners to the mean of the four diagonal inner points, which is the midpoint both
// horizontally and vertically). A global cubic polynomial is reproduced exactly: each patch
// fits it exactly and the midpoint rule holds for its control points already.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <opencv2/imgproc.hpp>

#include "geometry_internal.h"

namespace clothloop::geometry_detail {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// Cubic B-spline basis of an open uniform knot vector on [0, length] with n control points,
/// sampled at the pixel centres t = k + 0.5, k = 0 … samples − 1: a samples × n matrix.
MatrixXd clamped_cubic_basis(int n, int samples) {
  const int degree = 3;
  const int spans = n - degree;
  const double length = samples;
  std::vector<double> knots;
  for (int i = 0; i <= degree; ++i) knots.push_back(0.0);
  for (int i = 1; i < spans; ++i) knots.push_back(length * i / spans);
  for (int i = 0; i <= degree; ++i) knots.push_back(length);
  MatrixXd basis = MatrixXd::Zero(samples, n);
  for (int k = 0; k < samples; ++k) {
    const double t = k + 0.5;
    // Cox–de Boor recursion, degree 0 up to 3.
    std::vector<double> b(knots.size() - 1, 0.0);
    for (std::size_t i = 0; i + 1 < knots.size(); ++i)
      b[i] = (t >= knots[i] && t < knots[i + 1]) ? 1.0 : 0.0;
    for (int p = 1; p <= degree; ++p) {
      for (std::size_t i = 0; i + p + 1 < knots.size(); ++i) {
        double value = 0.0;
        const double left = knots[i + p] - knots[i];
        const double right = knots[i + p + 1] - knots[i + 1];
        if (left > 0) value += (t - knots[i]) / left * b[i];
        if (right > 0) value += (knots[i + p + 1] - t) / right * b[i + 1];
        b[i] = value;
      }
    }
    for (int i = 0; i < n; ++i) basis(k, i) = b[i];
  }
  return basis;
}

/// Everything that depends only on (patch size, control points): computed once per call.
struct PatchModel {
  int size = 0;          // P
  int n = 0;             // control points per axis
  MatrixXd basis;        // P × n
  MatrixXd projection;   // n × P, (BᵀB)⁻¹Bᵀ
  std::vector<int> first_nonzero;  // per sample: first of its 4 non-zero basis functions
  MatrixXd smoothness;   // n² × n²: Σ squared second differences of the control net
};

PatchModel make_patch_model(int size, int n) {
  PatchModel m;
  m.size = size;
  m.n = n;
  m.basis = clamped_cubic_basis(n, size);
  const MatrixXd normal = m.basis.transpose() * m.basis;
  m.projection = normal.llt().solve(m.basis.transpose());
  m.first_nonzero.resize(size);
  for (int k = 0; k < size; ++k) {
    int first = 0;
    while (first < n && m.basis(k, first) == 0.0) ++first;
    m.first_nonzero[k] = std::min(first, n - 4);
  }
  // Second differences along both axes of the n × n net (index j·n + i, j = row).
  std::vector<Eigen::VectorXd> rows;
  for (int j = 0; j < n; ++j)
    for (int i = 1; i + 1 < n; ++i) {
      VectorXd d = VectorXd::Zero(n * n);
      d(j * n + i - 1) = 1;
      d(j * n + i) = -2;
      d(j * n + i + 1) = 1;
      rows.push_back(d);
      VectorXd e = VectorXd::Zero(n * n);
      e((i - 1) * n + j) = 1;
      e(i * n + j) = -2;
      e((i + 1) * n + j) = 1;
      rows.push_back(e);
    }
  m.smoothness = MatrixXd::Zero(n * n, n * n);
  for (const auto& d : rows) m.smoothness += d * d.transpose();
  return m;
}

struct PatchFit {
  bool present = false;
  MatrixXd control;  // n × n, row = v index, column = u index
  // Whether the band of one knot span along each edge (left, right, top, bottom) is fully
  // valid: then the four control rows/columns nearest that edge are fixed by the data alone,
  // and the edge may be blended with a neighbour without importing extrapolated values.
  std::array<bool, 4> edge_supported{false, false, false, false};
};
enum Edge { kLeft = 0, kRight = 1, kTop = 2, kBottom = 3 };

/// Least-squares control net of the patch whose top-left pixel is (u0, v0).
PatchFit fit_patch(const PatchModel& m, const cv::Mat1f& height, const cv::Mat1b& valid, int u0,
                   int v0, const GeometryParams& params) {
  const int P = m.size, n = m.n;
  PatchFit fit;
  int count = 0;
  for (int r = 0; r < P; ++r) {
    const int v = v0 + r;
    if (v < 0 || v >= height.rows) continue;
    const uchar* ok = valid.ptr<uchar>(v);
    for (int c = 0; c < P; ++c) {
      const int u = u0 + c;
      if (u >= 0 && u < height.cols && ok[u]) ++count;
    }
  }
  if (count < std::max(1, params.min_patch_valid_px)) return fit;
  fit.present = true;
  if (count == P * P) {
    fit.edge_supported = {true, true, true, true};
    // Fully valid: the fixed separable projection C = A Z Aᵀ.
    MatrixXd z(P, P);
    for (int r = 0; r < P; ++r) {
      const float* h = height.ptr<float>(v0 + r);
      for (int c = 0; c < P; ++c) z(r, c) = h[u0 + c];
    }
    fit.control = m.projection * z * m.projection.transpose();
    return fit;
  }
  // Edge bands of one knot span.
  const int band = (P + (n - 3) - 1) / (n - 3);  // ceil(P / spans)
  const auto band_valid = [&](int r0, int r1, int c0, int c1) {
    for (int r = r0; r < r1; ++r)
      for (int c = c0; c < c1; ++c) {
        const int v = v0 + r, u = u0 + c;
        if (v < 0 || u < 0 || v >= height.rows || u >= height.cols || !valid(v, u)) return false;
      }
    return true;
  };
  fit.edge_supported[kLeft] = band_valid(0, P, 0, band);
  fit.edge_supported[kRight] = band_valid(0, P, P - band, P);
  fit.edge_supported[kTop] = band_valid(0, band, 0, P);
  fit.edge_supported[kBottom] = band_valid(P - band, P, 0, P);
  // Partially valid: weighted normal equations N c = b, assembled row by row using the
  // 4-wide support of the cubic basis: N = Σ_r (b_v(r) b_v(r)ᵀ) ⊗ M_r, M_r = Σ_c b_u b_uᵀ.
  const int nn = n * n;
  MatrixXd normal = MatrixXd::Zero(nn, nn);
  VectorXd rhs = VectorXd::Zero(nn);
  MatrixXd row_normal(n, n);
  VectorXd row_rhs(n);
  for (int r = 0; r < P; ++r) {
    const int v = v0 + r;
    if (v < 0 || v >= height.rows) continue;
    row_normal.setZero();
    row_rhs.setZero();
    bool any = false;
    const uchar* ok = valid.ptr<uchar>(v);
    const float* h = height.ptr<float>(v);
    for (int c = 0; c < P; ++c) {
      const int u = u0 + c;
      if (u < 0 || u >= height.cols || !ok[u]) continue;
      any = true;
      const int f = m.first_nonzero[c];
      for (int a = 0; a < 4; ++a) {
        const double ba = m.basis(c, f + a);
        row_rhs(f + a) += ba * h[u];
        for (int b = 0; b < 4; ++b) row_normal(f + a, f + b) += ba * m.basis(c, f + b);
      }
    }
    if (!any) continue;
    // Only the lower triangle is assembled (LDLT reads no more); M_r is banded (|i − j| ≤ 3).
    const int g = m.first_nonzero[r];
    for (int a = 0; a < 4; ++a) {
      const double ba = m.basis(r, g + a);
      rhs.segment((g + a) * n, n) += ba * row_rhs;
      for (int b = 0; b <= a; ++b) {
        const double weight = ba * m.basis(r, g + b);
        const int row0 = (g + a) * n, col0 = (g + b) * n;
        for (int j = 0; j < n; ++j)
          for (int i = std::max(0, j - 3); i <= std::min(n - 1, j + 3); ++i)
            if (row0 + i >= col0 + j) normal(row0 + i, col0 + j) += weight * row_normal(i, j);
      }
    }
  }
  const double scale = normal.trace() / nn;
  normal += (params.fit_regularisation * scale) * m.smoothness;
  normal.diagonal().array() += 1e-12 * scale;  // keeps the system definite in degenerate cases
  const VectorXd solution = normal.selfadjointView<Eigen::Lower>().llt().solve(rhs);
  fit.control.resize(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) fit.control(j, i) = solution(j * n + i);
  return fit;
}

/// The C1 blend of one patch's control net with its present neighbours (see the file comment).
MatrixXd blend_patch(const std::vector<std::vector<PatchFit>>& fits, int py, int px) {
  const auto present = [&](int y, int x) {
    return y >= 0 && x >= 0 && y < int(fits.size()) && x < int(fits[size_t(y)].size()) &&
           fits[y][x].present;
  };
  // Two patches are joined across their common edge when both exist and both edge bands
  // are fully valid; elsewhere (cloth and image borders) each keeps its own fit.
  const auto joined_u = [&](int y, int x_left) {  // edge between (y, x_left) and (y, x_left+1)
    return present(y, x_left) && present(y, x_left + 1) &&
           fits[y][x_left].edge_supported[kRight] && fits[y][x_left + 1].edge_supported[kLeft];
  };
  const auto joined_v = [&](int y_top, int x) {  // edge between (y_top, x) and (y_top+1, x)
    return present(y_top, x) && present(y_top + 1, x) &&
           fits[y_top][x].edge_supported[kBottom] && fits[y_top + 1][x].edge_supported[kTop];
  };
  const MatrixXd& own = fits[py][px].control;
  const int n = int(own.rows());
  MatrixXd out = own;
  // Edges, corners excluded.
  if (joined_u(py, px - 1)) {
    const MatrixXd& o = fits[py][px - 1].control;
    for (int j = 1; j < n - 1; ++j) out(j, 0) = 0.5 * (own(j, 1) + o(j, n - 2));
  }
  if (joined_u(py, px)) {
    const MatrixXd& o = fits[py][px + 1].control;
    for (int j = 1; j < n - 1; ++j) out(j, n - 1) = 0.5 * (own(j, n - 2) + o(j, 1));
  }
  if (joined_v(py - 1, px)) {
    const MatrixXd& o = fits[py - 1][px].control;
    for (int i = 1; i < n - 1; ++i) out(0, i) = 0.5 * (own(1, i) + o(n - 2, i));
  }
  if (joined_v(py, px)) {
    const MatrixXd& o = fits[py + 1][px].control;
    for (int i = 1; i < n - 1; ++i) out(n - 1, i) = 0.5 * (own(n - 2, i) + o(1, i));
  }
  // Corners: (dy, dx) points towards the diagonal neighbour.
  for (int dy : {-1, 1})
    for (int dx : {-1, 1}) {
      const int jc = dy < 0 ? 0 : n - 1, ic = dx < 0 ? 0 : n - 1;
      // The four patches around the corner, joined along all four edges meeting there.
      const int xl = std::min(px, px + dx), yt = std::min(py, py + dy);
      if (joined_u(yt, xl) && joined_u(yt + 1, xl) && joined_v(yt, xl) && joined_v(yt, xl + 1)) {
        out(jc, ic) = 0.25 * (own(jc - dy, ic - dx) +
                              fits[py][px + dx].control(jc - dy, n - 1 - ic + dx) +
                              fits[py + dy][px].control(n - 1 - jc + dy, ic - dx) +
                              fits[py + dy][px + dx].control(n - 1 - jc + dy, n - 1 - ic + dx));
      }
      // Otherwise the corner keeps the patch's own value (cloth or image border).
    }
  return out;
}

/// Replaces the pixels where `known` is 0 by the value of the nearest known pixel.
void fill_from_nearest(cv::Mat1f& image, const cv::Mat1b& known) {
  if (cv::countNonZero(known) == 0 || cv::countNonZero(known) == int(known.total())) return;
  cv::Mat1b unknown;
  cv::compare(known, 0, unknown, cv::CMP_EQ);
  cv::Mat1f distance;
  cv::Mat1i labels;
  cv::distanceTransform(unknown, distance, labels, cv::DIST_L2, cv::DIST_MASK_5,
                        cv::DIST_LABEL_PIXEL);
  std::vector<float> value_of_label(known.total() + 1, 0.0f);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u)
      if (known(v, u)) value_of_label[labels(v, u)] = image(v, u);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u)
      if (!known(v, u)) image(v, u) = value_of_label[labels(v, u)];
}

/// One tiling of the image by patches, fitted and blended a row of patches at a time as the
/// bands of rows reach them, so only the rows of patches a band needs are held: a row's
/// blended control nets need the fits of the rows above and below it. Tiling k starts k pixels
/// to the right of and below the first; earlier patches cover the image's first columns/rows.
class TilingRows {
 public:
  TilingRows(const PatchModel& model, const cv::Mat1f& height, const cv::Mat1b& valid,
             const GeometryParams& params, int tiling)
      : model_(&model), height_(&height), valid_(&valid), params_(&params) {
    const int P = model.size;
    origin_ = tiling % P;
    if (origin_ > 0) origin_ -= P;
    patches_u_ = (height.cols - origin_ + P - 1) / P;
    fits_.resize(size_t((height.rows - origin_ + P - 1) / P));
    blended_.resize(fits_.size());
  }

  /// Adds the surface of every present patch on image rows [first, last) to `sum` and counts
  /// it in `count` (both of last − first rows). Bands must come in order, top to bottom.
  void accumulate(int first, int last, cv::Mat1d& sum, cv::Mat1i& count) {
    const int P = model_->size;
    const int lowest = std::max(0, (first - origin_) / P), highest = std::min(rows() - 1, (last - 1 - origin_) / P);
    for (int py = 0; py < lowest; ++py) release(py);
    for (int py = lowest; py <= highest; ++py) {
      const std::vector<MatrixXd>& controls = blended(py);
      for (int px = 0; px < patches_u_; ++px) {
        if (controls[size_t(px)].size() == 0) continue;  // no fit here
        const MatrixXd surface = model_->basis * controls[size_t(px)] * model_->basis.transpose();  // P × P
        for (int r = 0; r < P; ++r) {
          const int v = origin_ + py * P + r;
          if (v < first || v >= last) continue;
          double* s = sum.ptr<double>(v - first);
          int* c = count.ptr<int>(v - first);
          for (int k = 0; k < P; ++k) {
            const int u = origin_ + px * P + k;
            if (u < 0 || u >= height_->cols) continue;
            s[u] += surface(r, k);
            ++c[u];
          }
        }
      }
    }
  }

 private:
  int rows() const { return int(fits_.size()); }

  const std::vector<PatchFit>& fitted(int py) {
    std::vector<PatchFit>& row = fits_[size_t(py)];
    if (row.empty()) {
      row.resize(size_t(patches_u_));
      for (int px = 0; px < patches_u_; ++px)
        row[size_t(px)] = fit_patch(*model_, *height_, *valid_, origin_ + px * model_->size,
                                    origin_ + py * model_->size, *params_);
    }
    return row;
  }

  /// Row py's blended control nets (empty matrices where no patch was fitted).
  const std::vector<MatrixXd>& blended(int py) {
    std::vector<MatrixXd>& row = blended_[size_t(py)];
    if (row.empty()) {
      for (int y = std::max(0, py - 1); y <= std::min(rows() - 1, py + 1); ++y) fitted(y);
      row.resize(size_t(patches_u_));
      for (int px = 0; px < patches_u_; ++px)
        if (fits_[size_t(py)][size_t(px)].present) row[size_t(px)] = blend_patch(fits_, py, px);
    }
    return row;
  }

  /// Frees what row py holds once no band needs it, nor its fits (row py + 1 is blended first).
  void release(int py) {
    std::vector<MatrixXd>().swap(blended_[size_t(py)]);
    if (py + 1 < rows() && !blended_[size_t(py + 1)].empty()) std::vector<PatchFit>().swap(fits_[size_t(py)]);
  }

  const PatchModel* model_;
  const cv::Mat1f* height_;
  const cv::Mat1b* valid_;
  const GeometryParams* params_;
  int origin_ = 0, patches_u_ = 0;
  std::vector<std::vector<PatchFit>> fits_;      // per row of patches; empty until needed, freed after
  std::vector<std::vector<MatrixXd>> blended_;   // likewise
};

}  // namespace

cv::Mat1b valid_pixels(const HeightMap& height) {
  cv::Mat1b valid(height.height_mm.size(), uchar(0));
  for (int v = 0; v < valid.rows; ++v)
    for (int u = 0; u < valid.cols; ++u)
      if (height.mask(v, u) && std::isfinite(height.height_mm(v, u))) valid(v, u) = 255;
  return valid;
}

cv::Mat1f fit_surface_everywhere(const cv::Mat1f& height_mm, const cv::Mat1b& valid,
                                 const GeometryParams& params, int band_rows) {
  if (band_rows < 1) throw std::invalid_argument("fit bands need at least one row");
  const PatchModel model = make_patch_model(params.patch_size_px, params.control_points);
  std::vector<TilingRows> tilings;
  for (int tiling = 0; tiling < params.tilings; ++tiling)
    tilings.emplace_back(model, height_mm, valid, params, tiling);
  cv::Mat1f surface(height_mm.size(), 0.0f);
  cv::Mat1b known(height_mm.size(), uchar(0));
  // The tilings' values summed a band of rows at a time, in this thread's scratch buffer
  // (ScratchImages), which the derivatives reuse. Every pixel lies in one patch per tiling and
  // gets their values in the order of the tilings, whatever the band height.
  cv::Mat1d sum;
  cv::Mat1i count;
  for (int first = 0; first < height_mm.rows; first += band_rows) {
    const int last = std::min(height_mm.rows, first + band_rows);
    scratch_images().accumulators(cv::Size(height_mm.cols, last - first), sum, count);
    sum.setTo(0.0);
    count.setTo(0);
    for (TilingRows& tiling : tilings) tiling.accumulate(first, last, sum, count);
    for (int v = first; v < last; ++v)
      for (int u = 0; u < surface.cols; ++u)
        if (count(v - first, u) > 0) {
          surface(v, u) = float(sum(v - first, u) / count(v - first, u));
          known(v, u) = 255;
        } else if (valid(v, u)) {
          // Cloth pixel in no fitted patch (a sliver of cloth): keep the measurement.
          surface(v, u) = height_mm(v, u);
          known(v, u) = 255;
        }
  }
  fill_from_nearest(surface, known);
  return surface;
}

}  // namespace clothloop::geometry_detail

namespace clothloop {

cv::Mat1f fit_bspline_surface(const HeightMap& height, const GeometryParams& params) {
  geometry_detail::validate(height, params);
  const cv::Mat1b valid = geometry_detail::valid_pixels(height);
  cv::Mat1f surface = geometry_detail::fit_surface_everywhere(height.height_mm, valid, params);
  surface.setTo(std::numeric_limits<float>::quiet_NaN(), height.mask == 0);
  return surface;
}

}  // namespace clothloop
