// `clothloop perceive`: depth image (+ camera) -> height map -> wrinkles and flatness -> JSON
// (docs/design.md "File formats"), optionally an overlay PNG. Runs on simulated and real depth
// images alike: without --camera it assumes Kinect v1 intrinsics and fits the table plane;
// with --scene the table is the scene's (its pose, e.g. a tilt) and so are sensor and camera.
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <string>

#include "app/commands.h"
#include "app/common_options.h"
#include "app/scene_camera.h"
#include "app/scene_perception.h"
#include "clothloop/core/camera.h"
#include "clothloop/core/depth_image.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "clothloop/core/scene.h"
#include "clothloop/perception/calibration.h"
#include "clothloop/perception/perceive.h"
#include "clothloop/perception/perception_json.h"
#include "clothloop/planner/planner.h"
#include "clothloop/render/overlay.h"

namespace clothloop::app {
namespace {

struct PerceiveOptions {
  std::string depth, camera, scene, method = "geometry", out, overlay, calibration;
  double flat_area_m2 = 0.0;  // 0 = from the calibration file, else the default scene's cloth
};

double milliseconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

Overlay wrinkle_overlay(const std::vector<Wrinkle>& wrinkles, const std::string& caption) {
  Overlay overlay;
  overlay.caption = caption;
  for (size_t i = 0; i < wrinkles.size(); ++i) {
    const Wrinkle& w = wrinkles[i];
    OverlayCurve curve;
    curve.rank = int(i) + 1;
    if (!w.polynomial.empty()) {  // geometry: the ridge curve itself
      for (const auto& p : w.ridge_px) curve.points_px.emplace_back(p.x(), p.y());
    } else {  // clustering: its principal axis between the endpoints' projections on it
      for (const auto& end : w.endpoints_px) {
        const Eigen::Vector2d p = w.centre_px + (end - w.centre_px).dot(w.direction_px) * w.direction_px;
        curve.points_px.emplace_back(p.x(), p.y());
      }
    }
    overlay.curves.push_back(std::move(curve));
  }
  return overlay;
}

void perceive(const PerceiveOptions& options) {
  refuse_overwriting_inputs({options.depth, options.camera, options.scene, options.calibration},
                            {options.out, options.overlay});
  const auto start = std::chrono::steady_clock::now();
  const cv::Mat1f depth = read_depth_image(options.depth);
  const std::optional<Scene> scene =
      options.scene.empty() ? std::nullopt : std::optional<Scene>(load_scene(options.scene));
  const Camera camera = !options.camera.empty() ? read_camera_yaml(options.camera)
                        : scene                 ? scene_camera(*scene)
                                                : Camera::kinect_v1();
  if (depth.cols != camera.width || depth.rows != camera.height)
    throw InputError(options.depth + ": depth image is " + std::to_string(depth.cols) + "x" +
                     std::to_string(depth.rows) + " but the camera " +
                     (!options.camera.empty() ? "in " + options.camera
                      : scene                 ? "of " + options.scene
                                              : std::string("(Kinect v1 default)")) +
                     " is " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
  Calibration calibration;
  if (!options.calibration.empty()) calibration = read_calibration(options.calibration);
  const double flat_area = options.flat_area_m2 > 0 ? options.flat_area_m2
                           : calibration.flat_area_m2 ? *calibration.flat_area_m2
                           : scene ? scene->cloth.size[0] * scene->cloth.size[1]
                           : default_scene().cloth.size[0] * default_scene().cloth.size[1];
  const double read_ms = milliseconds_since(start);

  // One call does it all (perception/perceive.h): with a scene, its table's known top plane
  // and its sensor; else without a camera file the table plane is fitted and the Kinect
  // parameter set used, and a camera file with a pose above the table uses the world plane
  // z = 0 (an untilted table) and the exact-depth parameters. The local index is geometry's.
  PerceptionOptions perception_options;
  if (scene) {
    perception_options = PerceptionOptions::for_table(Table(scene->table), flat_area);
    perception_options.sensor = scene_depth_sensor(*scene);
  }
  perception_options.method = wrinkle_method_of(parse_choice<PlannerMethod>(options.method, "--method"));
  perception_options.local_flatness = false;
  perception_options.calibration = calibration;
  perception_options.flat_area_m2 = flat_area;
  Perception perception;
  try {
    perception = perceive(depth, camera, perception_options);
  } catch (const InputError& e) {
    throw InputError(options.depth + ": " + e.what());
  }
  const HeightMap& map = perception.height_map;
  const std::vector<Wrinkle>& wrinkles = perception.wrinkles;
  const Flatness& flatness = perception.flatness;
  if (cv::countNonZero(map.mask) == 0) spdlog::warn("{}: no cloth found above the table", options.depth);

  const SensorParams params = sensor_params(perception.sensor);
  nlohmann::json parameters;
  if (perception.clustering) {
    const ClusteringParams& p = params.clustering;
    parameters = {{"parameter_set", to_string(perception.sensor)},
                  {"patch_sizes_px", p.patch_sizes_px},
                  {"smoothing_sigma_px", p.smoothing_sigma_px},
                  {"threshold_std", p.threshold_std},
                  {"min_feature_mm", p.min_feature_mm},
                  {"threshold_mm", perception.clustering->threshold_mm},
                  {"pixels_per_cluster", p.pixels_per_cluster},
                  {"kmeans_clusters", perception.clustering->cluster_centres_px.size()},
                  {"merge_distance_px", p.merge_distance_px},
                  {"min_wrinkle_pixels", p.min_wrinkle_pixels}};
  } else {
    const GeometryParams& p = params.geometry;
    parameters = {{"parameter_set", to_string(perception.sensor)},
                  {"patch_size_px", p.patch_size_px},
                  {"tilings", p.tilings},
                  {"derivative_sigma_px", p.derivative_sigma_px},
                  {"pyramid_levels", p.pyramid_levels},
                  {"min_wrinkle_length_px", p.min_wrinkle_length_px},
                  {"min_wrinkle_height_mm", p.min_wrinkle_height_mm},
                  {"triplet_to_foot", p.triplet_to_foot}};
  }

  nlohmann::json out = perception_json(options.method, map, flatness, wrinkles);
  out["depth_file"] = options.depth;
  out["camera_file"] = options.camera.empty() ? nlohmann::json(nullptr) : nlohmann::json(options.camera);
  out["scene_file"] = options.scene.empty() ? nlohmann::json(nullptr) : nlohmann::json(options.scene);
  out["calibration_file"] = options.calibration.empty() ? nlohmann::json(nullptr) : nlohmann::json(options.calibration);
  out["flat_area_m2"] = flat_area;
  out["parameters"] = parameters;
  out["timing_ms"] = {{"read", read_ms},
                      {"height_map", perception.height_map_ms},
                      {"wrinkles", perception.wrinkles_ms},
                      {"flatness", perception.flatness_ms}};
  write_file_atomically(options.out, out.dump(2) + "\n");

  if (!options.overlay.empty()) {
    // Geometry: its shape-topology view; clustering: the depth colour map. Ranked curves on top.
    cv::Mat3b image = perception.geometry ? draw_geometry(*perception.geometry) : depth_colour_map(depth);
    char caption[160];
    std::snprintf(caption, sizeof caption, "%s: %zu wrinkles, global wrinkledness %.3f, coverage %.2f",
                  options.method.c_str(), wrinkles.size(), flatness.global.raw, flatness.coverage.raw);
    draw_overlay(image, wrinkle_overlay(wrinkles, caption));
    write_image(options.overlay, image);
  }
  spdlog::info("{}: {} wrinkles ({}), global wrinkledness {:.3f}, coverage {:.3f}; {:.0f} ms; wrote {}{}",
               options.depth, wrinkles.size(), options.method, flatness.global.raw, flatness.coverage.raw,
               milliseconds_since(start), options.out, options.overlay.empty() ? "" : " and " + options.overlay);
}

}  // namespace

void add_perceive_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("perceive", "Find the wrinkles and flatness of the cloth in a depth image");
  auto options = std::make_shared<PerceiveOptions>();
  cmd->add_option("--depth", options->depth, "Depth image: 16-bit PNG in mm (0 = none) or float32 TIFF in m")->required();
  cmd->add_option("--camera", options->camera,
                  "Camera YAML (default: the scene's camera with --scene, else Kinect v1 intrinsics and the "
                  "table plane fitted by RANSAC)");
  cmd->add_option("--scene", options->scene,
                  "Scene YAML the image was rendered from: its table pose (e.g. tilt_deg), sensor noise model "
                  "and cloth size are used (a camera file holds no table pose)");
  cmd->add_option("--method", options->method, "Wrinkle analysis: geometry (paper §3.3, default) or clustering (§3.2)")
      ->check(CLI::IsMember({std::string(name_of(PlannerMethod::clustering)), std::string(name_of(PlannerMethod::geometry))}));
  cmd->add_option("--out", options->out, "Output perception JSON")->required();
  cmd->add_option("--overlay", options->overlay, "Output PNG: depth colour map with the ranked wrinkles");
  cmd->add_option("--calibration", options->calibration, "Calibration JSON: normalises the flatness indexes to 0-100 %");
  cmd->add_option("--flat-area", options->flat_area_m2,
                  "Area of the flat cloth for coverage (m^2; default: the calibration's, else the default scene's cloth)")
      ->check(finite_range(1e-6, 1000));
  cmd->callback([options, &global] {
    configure_logging(global);
    perceive(*options);
  });
}

}  // namespace clothloop::app
