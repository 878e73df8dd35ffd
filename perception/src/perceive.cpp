#include "clothloop/perception/perceive.h"

#include <chrono>
#include <string>

#include "clothloop/core/errors.h"

namespace clothloop {
namespace {

using Clock = std::chrono::steady_clock;
double milliseconds_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

HeightMapOptions height_map_options(const PerceptionOptions& options) {
  HeightMapOptions h;
  h.plane_source = options.table_source;
  h.table_in_world = options.table_in_world;
  h.ransac_seed = options.ransac_seed;
  return h;
}

}  // namespace

const char* to_string(DepthSensor sensor) {
  switch (sensor) {
    case DepthSensor::exact: return "exact";
    case DepthSensor::kinect_v1: return "kinect_v1";
    case DepthSensor::kinect_model: return "kinect_model";
  }
  return "?";
}

const char* to_string(WrinkleMethod method) {
  switch (method) {
    case WrinkleMethod::geometry: return "geometry";
    case WrinkleMethod::clustering: return "clustering";
  }
  return "?";
}

SensorParams sensor_params(DepthSensor sensor) {
  SensorParams p;
  switch (sensor) {
    case DepthSensor::exact:
      p.mask = ClothMaskOptions::simulated();
      break;
    case DepthSensor::kinect_v1:
      p.mask = ClothMaskOptions::sensor();
      p.geometry = kinect_geometry_params();
      break;
    case DepthSensor::kinect_model:
      p.mask = ClothMaskOptions::sensor();
      p.mask.threshold_mm = 1.0;
      p.geometry = kinect_geometry_params();
      p.normals.smoothing_sigma_px = 2.0;
      break;
  }
  return p;
}

PerceptionOptions PerceptionOptions::known_table(const Plane& table_in_world, double flat_area_m2) {
  PerceptionOptions o;
  o.table_source = TablePlaneSource::from_pose;
  o.table_in_world = table_in_world;
  o.flat_area_m2 = flat_area_m2;
  return o;
}

double wrinkle_strength_mm_px(const Wrinkle& wrinkle, WrinkleMethod method) {
  return method == WrinkleMethod::geometry ? wrinkle.score : wrinkle.score * kGeometryScorePerClusteringScore;
}

PerceptionOptions PerceptionOptions::for_table(const Table& table, double flat_area_m2) {
  return known_table(Plane{table.normal_W(), table.top_offset_W()}, flat_area_m2);
}

Perception perceive(const cv::Mat1f& depth_m, const Camera& camera, const PerceptionOptions& options) {
  if (!(options.flat_area_m2 > 0))
    throw InputError("perception: the flat cloth area must be positive, got " + std::to_string(options.flat_area_m2) +
                     " m^2");
  Perception p;
  auto start = Clock::now();
  // The plane's source decides the sensor when none is given (a fitted plane means a real
  // image); the sensor then decides the cloth mask.
  HeightMapOptions h = height_map_options(options);
  h.plane_source = resolved_plane_source(camera, h);
  p.sensor = options.sensor.value_or(h.plane_source == TablePlaneSource::ransac ? DepthSensor::kinect_v1
                                                                                  : DepthSensor::exact);
  const SensorParams params = sensor_params(p.sensor);
  h.mask = params.mask;
  p.height_map = make_height_map(depth_m, camera, h);
  p.height_map_ms = milliseconds_since(start);

  // Wrinkles of the method; the geometry analysis also gives the local flatness index (§4.2).
  start = Clock::now();
  if (options.method == WrinkleMethod::geometry || options.local_flatness)
    p.geometry = analyse_geometry(p.height_map, params.geometry);
  if (options.method == WrinkleMethod::clustering) {
    p.clustering = analyse_clustering(p.height_map, params.clustering);
    p.wrinkles = p.clustering->wrinkles;
  } else {
    p.wrinkles = p.geometry->wrinkles;
  }
  p.wrinkles_ms = milliseconds_since(start);

  start = Clock::now();
  const std::optional<double> local = p.geometry ? std::optional<double>(p.geometry->local_wrinkledness) : std::nullopt;
  p.flatness = make_flatness(global_wrinkledness(p.height_map, params.normals), local,
                             coverage_from_mask(p.height_map, options.flat_area_m2), options.calibration);
  p.flatness_ms = milliseconds_since(start);
  return p;
}

}  // namespace clothloop
