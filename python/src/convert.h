// Conversions between clothloop's C++ types and Python/NumPy values, shared by the module's
// bindings (module.cpp) and the environment (env.cpp). Every array handed to Python is a copy
// it owns, so nothing in Python points into an image the C++ side later overwrites.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "clothloop/core/camera.h"
#include "clothloop/core/scene.h"
#include "clothloop/perception/calibration.h"
#include "clothloop/perception/perceive.h"
#include "clothloop/planner/planner.h"
#include "clothloop/sim/cloth_state.h"

namespace clothloop::python {

namespace py = pybind11;

/// A scene as Python holds it: the parsed Scene, the YAML text it was parsed from (overrides are
/// applied to that text and parsed again, so they meet the very checks of a scene file) and
/// the calibration its flatness is normalised by.
struct PyScene {
  Scene scene;
  std::string yaml;         ///< the text `scene` was parsed from
  Calibration calibration;  ///< empty ranges: raw flatness only
};

/// A cloth state plus the simulated time it was taken at (s; not stored in PLY files).
struct PyClothState {
  ClothState state;
  double time_s = 0.0;
};

/// One perception of a depth image with what plan() needs to act on it.
struct PyPerception {
  Perception perception;
  std::string method;  ///< "geometry" | "clustering": the analysis whose wrinkles it holds
};

/// nlohmann JSON -> Python (dict, list, float, int, bool, str, None).
py::object to_python(const nlohmann::json& value);

/// Depth (m, NaN = no reading) -> float32 (H, W) with 0 = no reading, the convention.
py::array_t<float> depth_to_numpy(const cv::Mat1f& depth_m);
/// A float32 (H, W) image as it is (NaN kept; heights in mm).
py::array_t<float> float_image_to_numpy(const cv::Mat1f& image);
/// 8-bit BGR (OpenCV's order) -> uint8 (H, W, 3) in RGB order.
py::array_t<std::uint8_t> bgr_to_rgb_numpy(const cv::Mat3b& bgr);
/// 0/255 mask -> bool (H, W).
py::array_t<bool> mask_to_numpy(const cv::Mat1b& mask);
/// A 2-D depth array in metres (0 or NaN = no reading; negative or infinite values refused with
/// InputError naming `what`) -> cv::Mat1f with NaN = no reading.
cv::Mat1f depth_from_numpy(const py::handle& array, const std::string& what);

/// (N, 3) float64 copies of points.
py::array_t<double> points_to_numpy(const std::vector<Eigen::Vector3d>& points);
/// (N, 3) finite float64 array -> points; InputError naming `what` for a wrong shape or NaN.
std::vector<Eigen::Vector3d> points_from_numpy(const py::handle& array, const std::string& what, size_t rows);

/// The camera-to-world pose as a 4×4 float64 array, and back (InputError if not a rigid motion).
py::array_t<double> pose_to_numpy(const Eigen::Isometry3d& pose);
Eigen::Isometry3d pose_from_numpy(const py::handle& array);

/// Flatness as a dict {"global": {"raw", "normalised"}, "local": … | None, "coverage": …}
/// (normalised in %, None until calibrated), the perception JSON's form.
py::dict flatness_to_python(const Flatness& flatness);
/// The wrinkles as the perception JSON writes them (rank 1 = largest), one dict each.
py::list wrinkles_to_python(const std::vector<Wrinkle>& wrinkles, const HeightMap& height_map);
/// An action as a dict: grasp_xy (m), grasp_px, direction, distance (m), force (N), pull_end_px,
/// method, wrinkle_rank. step() accepts it back unchanged.
py::dict action_to_python(const Action& action);

/// A number from Python (int, float, NumPy scalar); InputError naming `what` if not finite.
double finite_number(const py::handle& value, const std::string& what);
/// A pair of finite numbers (tuple, list or array of two).
Eigen::Vector2d finite_pair(const py::handle& value, const std::string& what);

/// A path argument: str or os.PathLike.
std::filesystem::path path_of(const py::handle& value);

}  // namespace clothloop::python
