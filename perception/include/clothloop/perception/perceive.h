// The perception pipeline as one call (docs/perception.md "One entry point"):
//
//   depth image (m) + camera -> height map above the table plane (known pose, or fitted)
//   -> wrinkles of the chosen method (clustering §3.2 or geometry §3.3)
//   -> flatness indexes (§4.2: global, local, coverage; normalised by a calibration).
//
// Episodes, `clothloop perceive`, `clothloop calibrate` and the benchmarks all call perceive(),
// so a calibration measures exactly what the episodes it normalises measure.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "clothloop/core/camera.h"
#include "clothloop/core/table.h"
#include "clothloop/perception/calibration.h"
#include "clothloop/perception/clustering.h"
#include "clothloop/perception/flatness.h"
#include "clothloop/perception/geometry.h"
#include "clothloop/perception/height_map.h"
#include "clothloop/perception/wrinkle.h"

namespace clothloop {

/// The kind of depth sensor an image comes from. It selects every sensor-dependent parameter
/// of perception at once (sensor_params()), so no caller picks them one by one.
enum class DepthSensor {
  exact,         ///< exact rendered depth (simulation without sensor noise)
  kinect_v1,     ///< a real Kinect v1 (disparity steps of ~4 mm at 1.2 m, streaks beside edges)
  /// clothloop's Kinect-like noise model on rendered depth (scene key camera.noise: kinect;
  /// render/sensor_noise.h): σ = 1.5 mm at 1 m growing with z², 1 mm quantisation, drop-outs
  /// at depth jumps. Finer steps than the real sensor's, so its mask keeps a 2 mm flat cloth.
  kinect_model,
};

/// Lower-case name ("exact", "kinect_v1", "kinect_model"), as written to perception JSON.
const char* to_string(DepthSensor sensor);

/// Every parameter of perception that depends on the sensor.
struct SensorParams {
  ClothMaskOptions mask;           ///< how the cloth is cut out of the height map
  GeometryParams geometry;         ///< geometry-based analysis (paper §3.3)
  ClusteringParams clustering;     ///< clustering-based analysis (paper §3.2)
  NormalHistogramParams normals;   ///< global wrinkledness (paper §4.2)
};

/// exact: ClothMaskOptions::simulated() and the paper's defaults. kinect_v1:
/// ClothMaskOptions::sensor() and kinect_geometry_params() (chosen on the real images).
/// kinect_model: kinect_geometry_params() and the sensor mask with a 1 mm threshold (its noise
/// smoothed over σ = 2 px is ≈ 0.2 mm, so 1 mm separates a 2 mm cloth from the table, where
/// the real sensor's 2 mm would cut a flat cloth apart), normals smoothed over σ = 2 px.
SensorParams sensor_params(DepthSensor sensor);

/// The wrinkle analysis whose wrinkles perceive() returns (and a planner acts on).
enum class WrinkleMethod {
  geometry,    ///< paper §3.3: B-spline surface, shape index, ridges, triplets
  clustering,  ///< paper §3.2: deviation feature, k-means, single linkage
};

/// Lower-case name ("geometry", "clustering").
const char* to_string(WrinkleMethod method);

/// Geometry score (height mm × length px) per clustering score (Σ feature mm over the wrinkle's
/// pixels), 1/px: the reciprocal of the width over which the deviation feature sums a ridge.
/// Measured on synthetic Gaussian ridges 5–30 mm high, σ 5–20 mm, 0.15–0.3 m long, seen from
/// 1 m: the ratio of the two analyses' scores of one ridge lay in 0.185–0.221
/// (tests/planner/pull_strength_test.cpp). Mean feature × length, the other candidate, varied
/// by a factor of two with the ridge's width.
inline constexpr double kGeometryScorePerClusteringScore = 0.2;

/// A wrinkle's strength with one meaning for both analyses, the quantity the planner scales its
/// pull by (paper §3.4: the pull grows with the wrinkle): ridge height (mm) × length (px), the
/// unit of the geometry score. Geometry: its score. Clustering, which measures no height: its
/// score × kGeometryScorePerClusteringScore. Each method's Wrinkle::score keeps its own unit.
double wrinkle_strength_mm_px(const Wrinkle& wrinkle, WrinkleMethod method);

/// What perceive() does with a depth image.
struct PerceptionOptions {
  WrinkleMethod method = WrinkleMethod::geometry;
  /// Where the table plane comes from: `from_pose` when the table's pose is known (simulation,
  /// or a camera file with a calibrated pose), `ransac` to fit it to the image, `automatic` to
  /// decide by the camera pose (see TablePlaneSource).
  TablePlaneSource table_source = TablePlaneSource::automatic;
  /// The table top in the world frame (unit normal up, offset in metres) for `from_pose`.
  Plane table_in_world{Eigen::Vector3d(0, 0, 1), 0.0};
  /// The sensor. Unset: kinect_v1 when the plane is fitted (a real image), exact otherwise.
  std::optional<DepthSensor> sensor;
  /// Run the geometry analysis for the local flatness index (paper §4.2) even when `method` is
  /// clustering, so every method is measured the same way. false: local stays empty then.
  bool local_flatness = true;
  Calibration calibration;    ///< normalisation ranges; empty ranges leave indexes raw
  double flat_area_m2 = 0.0;  ///< area of the flat cloth (m², > 0), the unit of coverage
  std::uint64_t ransac_seed = 1;  ///< the plane fit is deterministic for a given seed

  /// Options for a scene whose table pose is known: `table_in_world` is its top plane.
  static PerceptionOptions known_table(const Plane& table_in_world, double flat_area_m2);
  /// The same for a Table: its top face (Table::normal_W, top_offset_W).
  static PerceptionOptions for_table(const Table& table, double flat_area_m2);
};

/// What perception made of one depth image.
struct Perception {
  HeightMap height_map;           ///< heights above the table, cloth mask, table plane
  DepthSensor sensor = DepthSensor::exact;  ///< the parameter set that was used
  std::vector<Wrinkle> wrinkles;  ///< of options.method, sorted by score, largest first
  Flatness flatness;              ///< local empty when the geometry analysis did not run
  /// The geometry analysis, when it ran (method geometry, or local_flatness).
  std::optional<GeometryResult> geometry;
  /// The clustering analysis, when it ran (method clustering).
  std::optional<ClusteringResult> clustering;
  /// Wall time of the stages (ms).
  double height_map_ms = 0.0, wrinkles_ms = 0.0, flatness_ms = 0.0;
};

/// The whole perception of one depth image (m, NaN = no reading; the camera's size). Throws
/// InputError when the image does not match the camera, holds too few readings to fit a plane,
/// or flat_area_m2 is not positive. An empty cloth mask (nothing on the table) is no error: no
/// wrinkles, coverage 0.
Perception perceive(const cv::Mat1f& depth_m, const Camera& camera, const PerceptionOptions& options);

}  // namespace clothloop
