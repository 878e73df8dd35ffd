#include "convert.h"

#include <cmath>
#include <limits>

#include "clothloop/core/errors.h"
#include "clothloop/perception/perception_json.h"

namespace clothloop::python {

py::object to_python(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(value.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(value.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(value.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(value.get<double>());
    case nlohmann::json::value_t::string: return py::str(value.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list list;
      for (const auto& item : value) list.append(to_python(item));
      return list;
    }
    case nlohmann::json::value_t::object: {
      py::dict dict;
      for (const auto& [key, item] : value.items()) dict[py::str(key)] = to_python(item);
      return dict;
    }
    default: return py::none();  // binary and discarded values: never produced by clothloop
  }
}

namespace {

template <typename T>
py::array_t<T> image_array(int rows, int cols, int channels) {
  if (channels == 1) return py::array_t<T>({rows, cols});
  return py::array_t<T>({rows, cols, channels});
}

}  // namespace

py::array_t<float> depth_to_numpy(const cv::Mat1f& depth_m) {
  auto out = image_array<float>(depth_m.rows, depth_m.cols, 1);
  auto view = out.mutable_unchecked<2>();
  for (int v = 0; v < depth_m.rows; ++v)
    for (int u = 0; u < depth_m.cols; ++u) {
      const float z = depth_m(v, u);
      view(v, u) = std::isfinite(z) ? z : 0.0f;
    }
  return out;
}

py::array_t<float> float_image_to_numpy(const cv::Mat1f& image) {
  auto out = image_array<float>(image.rows, image.cols, 1);
  auto view = out.mutable_unchecked<2>();
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u) view(v, u) = image(v, u);
  return out;
}

py::array_t<std::uint8_t> bgr_to_rgb_numpy(const cv::Mat3b& bgr) {
  auto out = image_array<std::uint8_t>(bgr.rows, bgr.cols, 3);
  auto view = out.mutable_unchecked<3>();
  for (int v = 0; v < bgr.rows; ++v)
    for (int u = 0; u < bgr.cols; ++u)
      for (int c = 0; c < 3; ++c) view(v, u, c) = bgr(v, u)[2 - c];
  return out;
}

py::array_t<bool> mask_to_numpy(const cv::Mat1b& mask) {
  auto out = image_array<bool>(mask.rows, mask.cols, 1);
  auto view = out.mutable_unchecked<2>();
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u) view(v, u) = mask(v, u) != 0;
  return out;
}

cv::Mat1f depth_from_numpy(const py::handle& array, const std::string& what) {
  // forcecast: any real dtype is read as float32 metres, as a depth image on disk would be.
  const auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(array);
  if (!a) throw InputError(what + ": must be a 2-D array of depths in metres");
  if (a.ndim() != 2) throw InputError(what + ": must be a 2-D array (H, W), not " + std::to_string(a.ndim()) + "-D");
  const auto view = a.unchecked<2>();
  cv::Mat1f depth(int(a.shape(0)), int(a.shape(1)));
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const float z = view(v, u);
      if (std::isinf(z) || z < 0)
        throw InputError(what + ": pixel (" + std::to_string(u) + ", " + std::to_string(v) +
                         ") is " + std::to_string(z) + " m; depths are ≥ 0 (0 or NaN = no reading)");
      depth(v, u) = (z > 0) ? z : std::numeric_limits<float>::quiet_NaN();
    }
  return depth;
}

py::array_t<double> points_to_numpy(const std::vector<Eigen::Vector3d>& points) {
  py::array_t<double> out({py::ssize_t(points.size()), py::ssize_t(3)});
  auto view = out.mutable_unchecked<2>();
  for (size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 3; ++k) view(py::ssize_t(i), k) = points[i][k];
  return out;
}

std::vector<Eigen::Vector3d> points_from_numpy(const py::handle& array, const std::string& what, size_t rows) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  if (!a || a.ndim() != 2 || a.shape(1) != 3 || size_t(a.shape(0)) != rows)
    throw InputError(what + ": must be an (" + std::to_string(rows) + ", 3) array of float64");
  const auto view = a.unchecked<2>();
  std::vector<Eigen::Vector3d> points(rows);
  for (size_t i = 0; i < rows; ++i) {
    for (int k = 0; k < 3; ++k) points[i][k] = view(py::ssize_t(i), k);
    if (!points[i].allFinite()) throw InputError(what + ": row " + std::to_string(i) + " is not finite");
  }
  return points;
}

py::array_t<double> pose_to_numpy(const Eigen::Isometry3d& pose) {
  py::array_t<double> out({4, 4});
  auto view = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) view(r, c) = pose.matrix()(r, c);
  return out;
}

Eigen::Isometry3d pose_from_numpy(const py::handle& array) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) throw InputError("pose: must be a 4×4 array");
  const auto view = a.unchecked<2>();
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = view(r, c);
  const Eigen::Matrix3d rotation = m.topLeftCorner<3, 3>();
  // The same tolerance of a rigid motion a camera YAML's pose is held to.
  if (!m.allFinite() || (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      rotation.determinant() < 0 || m.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
    throw InputError("pose: is not a rigid transform (rotation plus translation, last row 0 0 0 1)");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.matrix() = m;
  return pose;
}

py::dict flatness_to_python(const Flatness& flatness) { return to_python(flatness_json(flatness)); }

py::list wrinkles_to_python(const std::vector<Wrinkle>& wrinkles, const HeightMap& height_map) {
  // perception_json ranks and orders them exactly as `clothloop perceive --out` does.
  return to_python(perception_json("", height_map, Flatness{}, wrinkles).at("wrinkles"));
}

py::dict action_to_python(const Action& action) {
  py::dict d;
  d["grasp_xy"] = py::make_tuple(action.grasp_xy.x(), action.grasp_xy.y());
  d["grasp_px"] = py::make_tuple(action.grasp_px.x(), action.grasp_px.y());
  d["direction"] = py::make_tuple(action.direction.x(), action.direction.y());
  d["distance"] = action.distance;
  d["force"] = action.force;
  if (action.lift) d["lift"] = *action.lift;
  d["pull_end_px"] = py::make_tuple(action.pull_end_px.x(), action.pull_end_px.y());
  d["method"] = std::string(name_of(action.method));
  d["wrinkle_rank"] = action.wrinkle_rank;
  return d;
}

double finite_number(const py::handle& value, const std::string& what) {
  if (py::isinstance<py::bool_>(value) || !py::hasattr(value, "__float__"))
    throw InputError(what + ": must be a number");
  const double x = value.cast<double>();
  if (!std::isfinite(x)) throw InputError(what + ": must be finite, not " + std::to_string(x));
  return x;
}

Eigen::Vector2d finite_pair(const py::handle& value, const std::string& what) {
  if (py::isinstance<py::str>(value) || !py::hasattr(value, "__len__") || py::len(value) != 2)
    throw InputError(what + ": must be a pair of numbers");
  const py::list s(py::reinterpret_borrow<py::object>(value));  // any sequence or 1-D array
  return {finite_number(s[0], what + "[0]"), finite_number(s[1], what + "[1]")};
}

std::filesystem::path path_of(const py::handle& value) {
  const py::object os = py::module_::import("os");
  return std::filesystem::path(os.attr("fsdecode")(os.attr("fspath")(value)).cast<std::string>());
}

}  // namespace clothloop::python
