// How perception sees a scene: the one place where a scene's table and sensor become
// PerceptionOptions, used by episodes, calibration and the benchmark alike (so a calibration
// measures what the episodes it normalises measure).
#pragma once

#include <string>

#include "clothloop/core/scene.h"
#include "clothloop/perception/calibration.h"
#include "clothloop/perception/height_map.h"
#include "clothloop/perception/perceive.h"

namespace clothloop::app {

/// The scene table's top face in the world frame (Table: normal_W, top_offset_W).
Plane table_top_in_world(const Scene& scene);

/// The depth sensor perception assumes for the scene's camera: kinect_model (clothloop's
/// Kinect-like noise) for camera.noise kinect, exact otherwise.
DepthSensor scene_depth_sensor(const Scene& scene);

/// Perception options for depth images of `scene`: the table plane from its known pose, the
/// scene's sensor, the local index always measured (paper §4.2), normalised by `calibration`,
/// coverage relative to the calibration's flat area (else the scene's cloth size).
PerceptionOptions scene_perception_options(const Scene& scene, WrinkleMethod method,
                                           const Calibration& calibration = {});

}  // namespace clothloop::app
