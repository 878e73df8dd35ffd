// Cubic convolution interpolation (Keys 1981, "Cubic convolution interpolation for digital
// image processing", IEEE Trans. ASSP 29(6)) on a regular grid of 3-D samples. Private to
// render/: used by the point-cloud depth path (point_depth.cpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace clothloop::detail {

/// Keys' kernel W(x) with parameter a (Keys eq. 15): piecewise cubic, support |x| < 2,
/// W(0) = 1, W(±1) = W(±2) = 0, continuous first derivative. a = −0.5 makes the interpolant
/// agree with the Taylor series up to second order (third-order accuracy).
double keys_kernel(double x, double a);
/// dW/dx.
double keys_kernel_derivative(double x, double a);

/// Weights of the samples at offsets −1, 0, 1, 2 for a point at fraction s ∈ [0, 1] past
/// sample 0 (value[k] = W(s − (k − 1))), and their derivatives with respect to s.
struct KeysWeights {
  std::array<double, 4> value{};
  std::array<double, 4> slope{};
};
KeysWeights keys_weights(double s, double a);

/// A rows × cols grid of samples f(r, c) (row-major), interpolated in 2-D by the separable
/// kernel W(r − i) W(c − j). Beyond each edge one virtual row/column is extrapolated with
/// Keys' boundary condition f(−1) = 3 f(0) − 3 f(1) + f(2) (exact for quadratics, so the
/// border cells keep third-order accuracy; Keys §III); with only two samples along an axis the
/// extrapolation is linear, f(−1) = 2 f(0) − f(1).
class KeysGrid {
 public:
  /// Interpolated value and its partial derivatives with respect to row and column.
  struct Sample {
    Eigen::Vector3d value, d_row, d_col;
  };

  /// Needs rows, cols ≥ 2 and samples.size() == rows · cols.
  void assign(int rows, int cols, const std::vector<Eigen::Vector3d>& samples, double a = -0.5);
  /// Evaluates at fractional grid coordinates (row, col), clamped to [0, rows − 1] × [0, cols − 1].
  Sample evaluate(double row, double col) const;

  int rows() const { return rows_; }
  int cols() const { return cols_; }

 private:
  const Eigen::Vector3d& padded(int r, int c) const {  // r, c in −1 .. rows / cols
    return padded_[size_t((r + 1) * (cols_ + 2) + (c + 1))];
  }
  Eigen::Vector3d& padded(int r, int c) { return padded_[size_t((r + 1) * (cols_ + 2) + (c + 1))]; }

  int rows_ = 0, cols_ = 0;
  double a_ = -0.5;
  std::vector<Eigen::Vector3d> padded_;  // (rows + 2) × (cols + 2), virtual border included
};

}  // namespace clothloop::detail
