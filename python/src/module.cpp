// The Python module `clothloop` (docs/python.md): scenes, cameras, cloth states, the flattening
// environment (env.h), perception of any depth image and the planner's choice. Units and
// frames as in docs/design.md "Units and frames": SI, world z up, camera OpenCV axes.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

#include "app/calibration_io.h"
#include "app/episode.h"
#include "app/scene_camera.h"
#include "app/scene_perception.h"
#include "clothloop/core/depth_image.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "convert.h"
#include "env.h"

namespace clothloop::python {
namespace {

// ---- Scene overrides: Python values as YAML, so they meet the scene file's own checks ----

/// A Python value as a YAML node: numbers keep every digit (repr), non-finite floats become
/// YAML's .nan/.inf (which the scene parser then refuses with its own message).
YAML::Node yaml_of(const py::handle& value, const std::string& where) {
  if (value.is_none()) return YAML::Node(YAML::NodeType::Null);
  if (py::isinstance<py::bool_>(value)) return YAML::Node(value.cast<bool>());
  if (py::isinstance<py::str>(value)) return YAML::Node(value.cast<std::string>());
  if (py::isinstance<py::dict>(value)) {
    YAML::Node map(YAML::NodeType::Map);
    for (const auto& [k, v] : value.cast<py::dict>()) {
      const std::string key = py::str(k);
      map[key] = yaml_of(v, where + "." + key);
    }
    return map;
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value) || py::hasattr(value, "tolist")) {
    const py::object items = py::hasattr(value, "tolist") ? value.attr("tolist")() : py::reinterpret_borrow<py::object>(value);
    if (!py::isinstance<py::list>(items) && !py::isinstance<py::tuple>(items)) return yaml_of(items, where);
    YAML::Node sequence(YAML::NodeType::Sequence);
    for (const auto& item : items) sequence.push_back(yaml_of(item, where));
    sequence.SetStyle(YAML::EmitterStyle::Flow);
    return sequence;
  }
  if (py::hasattr(value, "__index__")) return YAML::Node(py::str(py::int_(py::reinterpret_borrow<py::object>(value))).cast<std::string>());
  if (py::hasattr(value, "__float__")) {
    const double x = value.cast<double>();
    if (std::isnan(x)) return YAML::Node(".nan");
    if (std::isinf(x)) return YAML::Node(x > 0 ? ".inf" : "-.inf");
    return YAML::Node(py::repr(py::float_(x)).cast<std::string>());
  }
  throw InputError("overrides: " + where + ": cannot be written as YAML (" +
                   py::str(py::type::of(value)).cast<std::string>() + ")");
}

/// The scene with `overrides` ({"section": {"key": value}} or {"section.key": value}) applied to
/// its YAML text and parsed again by parse_scene: bad keys and values raise the scene file's
/// messages ("<source> with overrides:LINE: section: 'key' …").
PyScene with_overrides(const PyScene& base, const py::dict& overrides) {
  std::vector<SceneOverride> changes;
  bool cloth_size = false;
  auto add = [&](const std::string& section, const std::string& key, const py::handle& value) {
    if (section == "cloth" && key == "size") cloth_size = true;
    YAML::Emitter text;
    text << YAML::Flow << yaml_of(value, key.empty() ? section : section + "." + key);
    changes.push_back({section, key, text.c_str()});
  };
  for (const auto& [k, value] : overrides) {
    const std::string name = py::str(k);
    const auto dot = name.find('.');
    if (dot != std::string::npos) {
      add(name.substr(0, dot), name.substr(dot + 1), value);
    } else if (py::isinstance<py::dict>(value)) {
      for (const auto& [key, v] : value.cast<py::dict>()) add(name, py::str(key), v);
    } else {
      add(name, "", value);  // not a section: parse_scene names it
    }
  }
  PyScene scene;
  scene.scene = parse_scene_with_overrides(base.yaml, base.scene.source, changes, &scene.yaml);
  scene.calibration = base.calibration;
  // The calibration's flat area is the base cloth's; coverage of a resized cloth is relative to
  // its own size (scene_perception_options falls back to cloth.size).
  if (cloth_size) scene.calibration.flat_area_m2.reset();
  return scene;
}

py::object range_to_python(const std::optional<CalibrationRange>& range) {
  if (!range) return py::none();
  py::dict d;
  d["min"] = range->min;
  d["max"] = range->max;
  return d;
}

/// The calibration as calibration JSON text (parse_calibration reads it back), for pickling.
std::string calibration_text(const Calibration& c) {
  nlohmann::json j = nlohmann::json::object();
  auto range = [&](const char* key, const std::optional<CalibrationRange>& r) {
    if (r) j[key] = {{"min", r->min}, {"max", r->max}};
  };
  range("global", c.global);
  range("local", c.local);
  range("coverage", c.coverage);
  if (c.flat_area_m2) j["flat_area_m2"] = *c.flat_area_m2;
  return j.dump();
}

PlannerMethod method_named(const std::string& name) { return parse_choice<PlannerMethod>(name, "method"); }

/// The scene argument of perceive() and plan(): a Scene, or None for the default scene.
PyScene scene_argument(const py::object& scene) {
  if (scene.is_none()) return {default_scene(), default_scene_yaml(), app::calibration_for("", "")};
  return scene.cast<PyScene>();
}

}  // namespace
}  // namespace clothloop::python

PYBIND11_MODULE(_clothloop, m) {
  using namespace clothloop;
  using namespace clothloop::python;
  m.doc() = "clothloop's compiled core; import clothloop (docs/python.md)";

  // InputError is a ValueError (bad input from the caller); SimulationError a RuntimeError.
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<SimulationError>(m, "SimulationError", PyExc_RuntimeError);

  py::class_<Camera>(m, "Camera", "Pinhole camera: intrinsics (px) and the camera-to-world pose (m; OpenCV axes: "
                                   "x right, y down, z forward).")
      .def(py::init([](int width, int height, double fx, double fy, std::optional<double> cx,
                       std::optional<double> cy, const py::object& pose) {
             if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
               throw InputError("Camera: width and height must be in [1, " + std::to_string(kMaxImageSide) + "]");
             if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0))
               throw InputError("Camera: fx and fy must be positive");
             Camera c;
             c.width = width, c.height = height, c.fx = fx, c.fy = fy;
             c.cx = cx.value_or(0.5 * (width - 1));
             c.cy = cy.value_or(0.5 * (height - 1));
             if (!pose.is_none()) c.camera_to_world = pose_from_numpy(pose);
             return c;
           }),
           py::arg("width"), py::arg("height"), py::arg("fx"), py::arg("fy"), py::arg("cx") = py::none(),
           py::arg("cy") = py::none(), py::arg("pose") = py::none())
      .def_static("load", [](const py::object& path) { return read_camera_yaml(path_of(path)); }, py::arg("path"),
                  "Reads a camera YAML (docs/design.md \"File formats\").")
      .def("save", [](const Camera& c, const py::object& path) { write_camera_yaml(path_of(path), c); }, py::arg("path"))
      .def_static("kinect_v1", &Camera::kinect_v1, "Kinect v1 intrinsics, identity pose.")
      .def_readonly("width", &Camera::width)
      .def_readonly("height", &Camera::height)
      .def_readonly("fx", &Camera::fx, "focal length (px)")
      .def_readonly("fy", &Camera::fy, "focal length (px)")
      .def_readonly("cx", &Camera::cx, "principal point (px)")
      .def_readonly("cy", &Camera::cy, "principal point (px)")
      .def_property_readonly("pose", [](const Camera& c) { return pose_to_numpy(c.camera_to_world); },
                             "4×4 camera-to-world transform (m)")
      .def_property_readonly("intrinsics", [](const Camera& c) {
        py::array_t<double> k({3, 3});
        auto v = k.mutable_unchecked<2>();
        const double values[9] = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
        for (int i = 0; i < 9; ++i) v(i / 3, i % 3) = values[i];
        return k;
      }, "3×3 matrix K (px)")
      .def(py::pickle(
          [](const Camera& c) { return py::make_tuple(c.width, c.height, c.fx, c.fy, c.cx, c.cy, pose_to_numpy(c.camera_to_world)); },
          [](const py::tuple& t) {
            Camera c;
            c.width = t[0].cast<int>(), c.height = t[1].cast<int>();
            c.fx = t[2].cast<double>(), c.fy = t[3].cast<double>(), c.cx = t[4].cast<double>(), c.cy = t[5].cast<double>();
            c.camera_to_world = pose_from_numpy(t[6]);
            return c;
          }))
      .def("__repr__", [](const Camera& c) {
        return "Camera(" + std::to_string(c.width) + "×" + std::to_string(c.height) + ", fx=" + std::to_string(c.fx) +
               ", fy=" + std::to_string(c.fy) + ")";
      });

  py::class_<PyScene>(m, "Scene", "A scene: every parameter of an experiment (docs/scenes.md), and its calibration.")
      .def_static("default", [] { return PyScene{default_scene(), default_scene_yaml(), app::calibration_for("", "")}; },
                  "The embedded default scene (scenes/default.yaml) with its calibration.")
      .def_static("load", [](const py::object& path) {
             const std::filesystem::path p = path_of(path);
             PyScene s;
             s.yaml = read_file(p);
             s.scene = parse_scene(s.yaml, p.string());
             s.calibration = app::calibration_for(p, "");
             return s;
           }, py::arg("path"), "A scene file, with the calibration beside it (<stem>.calibration.json) if any.")
      .def("with_overrides", &with_overrides, py::arg("overrides"),
           "A copy with YAML keys replaced: {'cloth': {'resolution': [12, 12]}} or {'cloth.resolution': [12, 12]}.")
      .def("with_calibration", [](const PyScene& base, const py::object& path) {
             PyScene s = base;
             s.calibration = path.is_none() ? Calibration{} : read_calibration(path_of(path));
             return s;
           }, py::arg("path"), "A copy normalised by the calibration JSON at `path` (None: raw flatness only).")
      .def_property_readonly("yaml", [](const PyScene& s) { return s.yaml; }, "the YAML text the scene was parsed from")
      .def_property_readonly("source", [](const PyScene& s) { return s.scene.source; })
      .def_property_readonly("camera", [](const PyScene& s) { return app::scene_camera(s.scene); },
                             "the scene's depth camera, looking down at the table centre")
      .def_property_readonly("calibration", [](const PyScene& s) {
        py::dict d;
        d["global"] = range_to_python(s.calibration.global);
        d["local"] = range_to_python(s.calibration.local);
        d["coverage"] = range_to_python(s.calibration.coverage);
        d["flat_area_m2"] = s.calibration.flat_area_m2 ? py::object(py::float_(*s.calibration.flat_area_m2)) : py::none();
        return d;
      })
      .def(py::pickle(  // for VectorEnv's worker processes: the text, its name, the calibration
          [](const PyScene& s) { return py::make_tuple(s.yaml, s.scene.source, calibration_text(s.calibration)); },
          [](const py::tuple& t) {
            PyScene s;
            s.yaml = t[0].cast<std::string>();
            s.scene = parse_scene(s.yaml, t[1].cast<std::string>());
            s.calibration = parse_calibration(t[2].cast<std::string>(), "<pickled calibration>");
            return s;
          }))
      .def("__repr__", [](const PyScene& s) { return "Scene('" + s.scene.source + "')"; });

  py::class_<PyClothState>(m, "ClothState", "The exact state of a simulated cloth (world frame, m, m/s, kg).")
      .def_static("load", [](const py::object& path, const py::object& scene) {
             const PyScene s = scene_argument(scene);
             return PyClothState{load_state(path_of(path), ImportOptions{}, s.scene.cloth.mass, s.scene.cloth.thickness), 0.0};
           }, py::arg("path"), py::arg("scene") = py::none(),
           "Reads a state file (the project's PLY, or any PLY/OBJ/grid text; files without masses take the scene's).")
      .def("save", [](const PyClothState& s, const py::object& path) { save_state(path_of(path), s.state); },
           py::arg("path"), "Writes the project's binary PLY (bit-exact round trip; time_s is not stored).")
      .def_property_readonly("positions", [](const PyClothState& s) { return points_to_numpy(s.state.mesh.positions); },
                             "(N, 3) float64 node positions (m, world frame)")
      .def_property_readonly("velocities", [](const PyClothState& s) { return points_to_numpy(s.state.velocities); },
                             "(N, 3) float64 node velocities (m/s, world frame)")
      .def_property_readonly("masses", [](const PyClothState& s) {
        py::array_t<double> out(py::ssize_t(s.state.masses.size()));
        for (size_t i = 0; i < s.state.masses.size(); ++i) out.mutable_at(py::ssize_t(i)) = s.state.masses[i];
        return out;
      }, "(N,) float64 node masses (kg)")
      .def_property_readonly("faces", [](const PyClothState& s) {
        py::array_t<std::int32_t> out({py::ssize_t(s.state.mesh.faces.size()), py::ssize_t(3)});
        auto v = out.mutable_unchecked<2>();
        for (size_t i = 0; i < s.state.mesh.faces.size(); ++i)
          for (int k = 0; k < 3; ++k) v(py::ssize_t(i), k) = s.state.mesh.faces[i][k];
        return out;
      }, "(M, 3) int32 triangles (node indices)")
      .def_property_readonly("grid", [](const PyClothState& s) { return py::make_tuple(s.state.mesh.rows, s.state.mesh.cols); },
                             "(rows, cols); (0, 0) when not a grid")
      .def_readonly("time_s", &PyClothState::time_s, "simulated time the state was taken at (s)")
      .def("with_positions_velocities", [](const PyClothState& s, const py::object& positions, const py::object& velocities) {
             PyClothState out = s;
             out.state.mesh.positions = points_from_numpy(positions, "positions", s.state.size());
             out.state.velocities = points_from_numpy(velocities, "velocities", s.state.size());
             return out;
           }, py::arg("positions"), py::arg("velocities"), "A copy with new (N, 3) positions (m) and velocities (m/s).")
      .def("__len__", [](const PyClothState& s) { return s.state.size(); });

  py::class_<PyPerception>(m, "Perception", "What perception made of one depth image (docs/perception.md).")
      .def_property_readonly("method", [](const PyPerception& p) { return p.method; })
      .def_property_readonly("wrinkles", [](const PyPerception& p) {
        return wrinkles_to_python(p.perception.wrinkles, p.perception.height_map);
      }, "list of dicts with the perception JSON's fields, rank 1 = largest")
      .def_property_readonly("flatness", [](const PyPerception& p) { return flatness_to_python(p.perception.flatness); },
                             "{'global', 'local', 'coverage'}: each {'raw', 'normalised' (%, or None)}")
      .def_property_readonly("height_map", [](const PyPerception& p) {
        return float_image_to_numpy(p.perception.height_map.height_mm);
      }, "float32 (H, W) height above the table (mm), NaN = no reading")
      .def_property_readonly("mask", [](const PyPerception& p) { return mask_to_numpy(p.perception.height_map.mask); },
                             "bool (H, W) cloth mask")
      .def_property_readonly("mm_per_px", [](const PyPerception& p) { return p.perception.height_map.mm_per_px; })
      .def_property_readonly("camera", [](const PyPerception& p) { return p.perception.height_map.camera; })
      .def_property_readonly("parameter_set", [](const PyPerception& p) { return std::string(to_string(p.perception.sensor)); });

  m.def("load_depth", [](const py::object& path) { return depth_to_numpy(read_depth_image(path_of(path))); },
        py::arg("path"), "A depth image (16-bit PNG in mm or float32 TIFF in m) as float32 (H, W) metres, 0 = no reading.");

  m.def("perceive", [](const py::object& depth, const Camera& camera, const std::string& method,
                       const py::object& scene, const py::object& calibration, std::optional<double> flat_area_m2) {
          const WrinkleMethod wrinkle_method = method == "clustering" ? WrinkleMethod::clustering
                                               : method == "geometry" ? WrinkleMethod::geometry
                                               : throw InputError("method: must be geometry or clustering, not '" + method + "'");
          const cv::Mat1f d = depth_from_numpy(depth, "depth");
          PerceptionOptions options;
          if (!scene.is_none()) {
            // A scene's depth image: the very options its episodes and calibration use.
            const auto& s = scene.cast<const PyScene&>();
            options = app::scene_perception_options(s.scene, wrinkle_method, s.calibration);
          } else {
            options.method = wrinkle_method;
            options.flat_area_m2 = default_scene().cloth.size[0] * default_scene().cloth.size[1];
          }
          if (!calibration.is_none()) {
            options.calibration = read_calibration(path_of(calibration));
            if (options.calibration.flat_area_m2) options.flat_area_m2 = *options.calibration.flat_area_m2;
          }
          if (flat_area_m2) options.flat_area_m2 = *flat_area_m2;
          PyPerception p;
          {
            py::gil_scoped_release released;
            p.perception = perceive(d, camera, options);
          }
          p.method = method;
          return p;
        },
        py::arg("depth"), py::arg("camera"), py::arg("method") = "geometry", py::arg("scene") = py::none(),
        py::arg("calibration") = py::none(), py::arg("flat_area_m2") = py::none(),
        "Perceives a depth image (m, 0 or NaN = no reading). With `scene`: its table plane, sensor and calibration; "
        "without: the plane from the camera pose, or fitted (identity pose, e.g. a real Kinect image).");

  m.def("plan", [](const PyPerception& perception, std::optional<std::string> method, const py::object& scene,
                   int iteration) -> py::object {
          const PlannerMethod planner = method_named(method.value_or(perception.method));
          // The look-ahead needs the simulated state, which a perception does not hold.
          if (planner == PlannerMethod::lookahead)
            throw InputError("method: 'lookahead' plans with the simulator and is not available from a perception; "
                             "run it with `clothloop flatten --method lookahead`");
          if (to_string(wrinkle_method_of(planner)) != perception.method)
            throw InputError("method: '" + std::string(name_of(planner)) + "' plans on " +
                             to_string(wrinkle_method_of(planner)) + " wrinkles but the perception holds " +
                             perception.method + " ones");
          const std::optional<Action> action =
              app::plan_action(scene_argument(scene).scene, planner, perception.perception, iteration);
          if (!action) return py::none();
          return action_to_python(*action);
        },
        py::arg("perception"), py::arg("method") = py::none(), py::arg("scene") = py::none(), py::arg("iteration") = 0,
        "The planner's pull for a perception (the paper's heuristic for geometry/clustering; random, corner; not lookahead, which needs the simulator), "
        "as an action dict FlattenEnv.step accepts; None when there is nothing to pull.");

  py::class_<FlattenEnv>(m, "FlattenEnv", "Gymnasium-style cloth-flattening environment (docs/python.md).")
      .def(py::init([](const py::object& scene, const std::string& backend, int max_steps, const std::string& reward) {
             return std::make_unique<FlattenEnv>(scene_argument(scene), backend, max_steps, reward);
           }),
           py::arg("scene") = py::none(), py::arg("backend") = "bullet", py::arg("max_steps") = 40,
           py::arg("reward") = "coverage")
      .def("reset", &FlattenEnv::reset, py::kw_only(), py::arg("seed") = py::none(), py::arg("options") = py::none())
      .def("step", &FlattenEnv::step, py::arg("action"))
      .def("get_state", &FlattenEnv::get_state)
      .def("set_state", &FlattenEnv::set_state, py::arg("state"))
      .def("render", &FlattenEnv::render)
      .def("start_video", [](FlattenEnv& e, const py::object& path) { e.start_video(path_of(path)); }, py::arg("path"))
      .def("stop_video", &FlattenEnv::stop_video)
      .def("close", &FlattenEnv::stop_video)
      .def_property_readonly("action_low", &FlattenEnv::action_low)
      .def_property_readonly("action_high", &FlattenEnv::action_high)
      .def_property_readonly("observation_shapes", &FlattenEnv::observation_shapes)
      .def_property_readonly("scene", &FlattenEnv::scene)
      .def_property_readonly("steps", &FlattenEnv::steps)
      .def_property_readonly("max_steps", &FlattenEnv::max_steps)
      .def_property_readonly("perception", &FlattenEnv::perception);
}
