#include "app/scene_perception.h"

#include <cmath>

#include "clothloop/core/table.h"

namespace clothloop::app {

Plane table_top_in_world(const Scene& scene) {
  const Table table(scene.table);
  return {table.normal_W(), table.top_offset_W()};
}

DepthSensor scene_depth_sensor(const Scene& scene) {
  return scene.camera.noise == SensorNoise::kinect ? DepthSensor::kinect_model : DepthSensor::exact;
}

PerceptionOptions scene_perception_options(const Scene& scene, WrinkleMethod method, const Calibration& calibration) {
  const double flat_area = calibration.flat_area_m2.value_or(scene.cloth.size[0] * scene.cloth.size[1]);
  PerceptionOptions options = PerceptionOptions::for_table(Table(scene.table), flat_area);
  options.method = method;
  options.sensor = scene_depth_sensor(scene);
  options.local_flatness = true;
  options.calibration = calibration;
  return options;
}

}  // namespace clothloop::app
