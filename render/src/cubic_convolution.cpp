// Keys 1981 cubic convolution; see cubic_convolution.h.
#include "cubic_convolution.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace clothloop::detail {

double keys_kernel(double x, double a) {
  const double t = std::abs(x);
  if (t <= 1.0) return ((a + 2.0) * t - (a + 3.0)) * t * t + 1.0;
  if (t < 2.0) return ((a * t - 5.0 * a) * t + 8.0 * a) * t - 4.0 * a;
  return 0.0;
}

double keys_kernel_derivative(double x, double a) {
  const double t = std::abs(x), sign = x < 0 ? -1.0 : 1.0;
  if (t <= 1.0) return sign * (3.0 * (a + 2.0) * t - 2.0 * (a + 3.0)) * t;
  if (t < 2.0) return sign * ((3.0 * a * t - 10.0 * a) * t + 8.0 * a);
  return 0.0;
}

KeysWeights keys_weights(double s, double a) {
  // W evaluated at the four distances 1 + s, s, 1 − s, 2 − s and multiplied out (the same
  // polynomials as keys_kernel, without its branches: this runs for every pixel).
  const double s2 = s * s, s3 = s2 * s;
  KeysWeights w;
  w.value = {a * (s3 - 2 * s2 + s),                              // W(1 + s) = a s (1 − s)²
             (a + 2) * s3 - (a + 3) * s2 + 1,                    // W(s)
             -(a + 2) * s3 + (2 * a + 3) * s2 - a * s,           // W(1 − s)
             a * (s2 - s3)};                                     // W(2 − s) = a s² (1 − s)
  w.slope = {a * (3 * s2 - 4 * s + 1), 3 * (a + 2) * s2 - 2 * (a + 3) * s,
             -3 * (a + 2) * s2 + 2 * (2 * a + 3) * s - a, a * (2 * s - 3 * s2)};
  return w;
}

namespace {

// The virtual sample one step beyond f0, from f0, f1, f2 inward (Keys' boundary condition).
Eigen::Vector3d extrapolate(const Eigen::Vector3d& f0, const Eigen::Vector3d& f1,
                            const Eigen::Vector3d* f2) {
  return f2 ? Eigen::Vector3d(3.0 * f0 - 3.0 * f1 + *f2) : Eigen::Vector3d(2.0 * f0 - f1);
}

}  // namespace

void KeysGrid::assign(int rows, int cols, const std::vector<Eigen::Vector3d>& samples, double a) {
  if (rows < 2 || cols < 2 || samples.size() != size_t(rows) * size_t(cols))
    throw std::invalid_argument("KeysGrid: needs a grid of at least 2 x 2 samples");
  rows_ = rows;
  cols_ = cols;
  a_ = a;
  padded_.resize(size_t(rows + 2) * size_t(cols + 2));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) padded(r, c) = samples[size_t(r * cols + c)];
  // Columns first on the real rows, then rows over the full padded width: the corners come
  // out the same either way (the extrapolation is linear).
  for (int r = 0; r < rows; ++r) {
    padded(r, -1) = extrapolate(padded(r, 0), padded(r, 1), cols > 2 ? &padded(r, 2) : nullptr);
    padded(r, cols) = extrapolate(padded(r, cols - 1), padded(r, cols - 2),
                                  cols > 2 ? &padded(r, cols - 3) : nullptr);
  }
  for (int c = -1; c <= cols; ++c) {
    padded(-1, c) = extrapolate(padded(0, c), padded(1, c), rows > 2 ? &padded(2, c) : nullptr);
    padded(rows, c) = extrapolate(padded(rows - 1, c), padded(rows - 2, c),
                                  rows > 2 ? &padded(rows - 3, c) : nullptr);
  }
}

KeysGrid::Sample KeysGrid::evaluate(double row, double col) const {
  row = std::clamp(row, 0.0, double(rows_ - 1));
  col = std::clamp(col, 0.0, double(cols_ - 1));
  // Cell (i, j) with fractions (s, t) ∈ [0, 1]²; the last row/column belongs to the cell before.
  const int i = std::min(int(row), rows_ - 2), j = std::min(int(col), cols_ - 2);
  const KeysWeights wr = keys_weights(row - i, a_), wc = keys_weights(col - j, a_);
  Sample out{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (int k = 0; k < 4; ++k) {
    // Separable: first the column sums of this row of the stencil, then weight by row.
    Eigen::Vector3d along = Eigen::Vector3d::Zero(), along_slope = Eigen::Vector3d::Zero();
    for (int l = 0; l < 4; ++l) {
      const Eigen::Vector3d& f = padded(i - 1 + k, j - 1 + l);
      along += wc.value[size_t(l)] * f;
      along_slope += wc.slope[size_t(l)] * f;
    }
    out.value += wr.value[size_t(k)] * along;
    out.d_row += wr.slope[size_t(k)] * along;
    out.d_col += wr.value[size_t(k)] * along_slope;
  }
  return out;
}

}  // namespace clothloop::detail
