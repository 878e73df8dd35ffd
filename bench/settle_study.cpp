// Settle study (issue 13): how the cloth comes to rest after a planner pull, and what the camera
// perceives along the way. For every initial state given, `pulls` times: perceive, plan the
// geometry planner's pull, execute it as a drag, then step `--long` seconds; per step it writes
// motion statistics, and at fixed times after the release (and when a settle criterion first
// fires) the perceived flatness and coverage. docs/performance.md "Settling" has the results.
//
// Usage: settle_study SUITE_DIR PULLS LONG_S state1.ply [state2.ply …] > study.csv
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "app/calibration_io.h"
#include "app/depth_camera.h"
#include "app/scene_camera.h"
#include "app/scene_perception.h"
#include "clothloop/core/scene.h"
#include "clothloop/core/table.h"
#include "clothloop/perception/flatness.h"
#include "clothloop/perception/perceive.h"
#include "clothloop/planner/planner.h"
#include "clothloop/sim/simulator.h"
#include "clothloop/sim/cloth_state.h"

using namespace clothloop;

namespace {

struct Perceived {
  double global = 0, local = 0, coverage = 0, coverage_mesh = 0;
  std::optional<Action> action;
};

Perceived perceive_state(const Scene& scene, app::DepthCamera& camera, const PerceptionOptions& options,
                         const ClothState& state) {
  Perceived p;
  const Perception perception = perceive(camera.sense(state.mesh, 1), camera.camera(), options);
  p.global = perception.flatness.global.normalised.value_or(perception.flatness.global.raw);
  p.local = perception.flatness.local ? perception.flatness.local->normalised.value_or(perception.flatness.local->raw) : 0;
  p.coverage = perception.flatness.coverage.normalised.value_or(perception.flatness.coverage.raw);
  p.coverage_mesh = coverage_from_mesh(state.mesh, options.flat_area_m2);
  p.action = plan_heuristic(perception.height_map, perception.wrinkles, scene.planner, PlannerMethod::geometry);
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: settle_study SUITE_DIR PULLS LONG_S state.ply...\n");
    return 2;
  }
  const std::filesystem::path suite = argv[1];
  const int pulls = std::atoi(argv[2]);
  const double long_s = std::atof(argv[3]);
  const Scene scene = load_scene(suite / "scene.yaml");
  const Calibration calibration = app::calibration_for(suite / "scene.yaml", {});
  const PerceptionOptions options = app::scene_perception_options(scene, WrinkleMethod::geometry, calibration);
  app::DepthCamera camera(scene, app::scene_camera(scene));
  const Table table(scene.table);
  const std::vector<double> checkpoints{0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.6, 0.7,
                                        0.8,  1.0, 1.2,  1.5, 2.0,  2.5, 3.0, 4.0, 6.0};
  std::printf("kind,state,pull,t,a,b,c,d,e,f\n");
  for (int f = 4; f < argc; ++f) {
    auto sim = make_simulator(scene, load_state(argv[f], ImportOptions{}, scene.cloth.mass, scene.cloth.thickness));
    const double dt = sim->timestep();
    for (int pull = 0; pull < pulls; ++pull) {
      const Perceived before = perceive_state(scene, camera, options, sim->state());
      if (!before.action) break;
      const Action& a = *before.action;
      const double distance = table.distance_inside({a.grasp_xy.x(), a.grasp_xy.y(), 0.0},
                                                    {a.direction.x(), a.direction.y(), 0.0}, a.distance);
      execute_drag(*sim, scene.gripper, scene.cloth.thickness, a.grasp_xy, scene.gripper.lift_height,
                   distance * a.direction);
      // Motion statistics of the positions averaged over two steps (as settle() does).
      const long window = std::lround(scene.sim.settle_window / dt);
      std::vector<std::vector<Eigen::Vector3d>> history;  // two-step means, newest last
      std::vector<Eigen::Vector3d> previous = sim->state().mesh.positions;
      const long steps = std::lround(long_s / dt);
      size_t next_checkpoint = 0;
      for (long k = 1; k <= steps; ++k) {
        sim->step();
        const double t = double(k) * dt;
        const auto& x = sim->state().mesh.positions;
        std::vector<Eigen::Vector3d> mean(x.size());
        for (size_t i = 0; i < x.size(); ++i) mean[i] = 0.5 * (x[i] + previous[i]);
        previous = x;
        history.push_back(mean);
        if (long(history.size()) > 2 * window + 1) history.erase(history.begin());
        double ke = 0;
        for (const auto& v : sim->state().velocities) ke += v.squaredNorm();
        if (long(history.size()) > window) {
          // a: largest |mean(t) − mean(t − window)| / window; b: RMS of the same; c: 99th percentile
          const auto& old = history[history.size() - 1 - size_t(window)];
          std::vector<double> d(x.size());
          double sum2 = 0;
          for (size_t i = 0; i < x.size(); ++i) d[i] = (mean[i] - old[i]).norm(), sum2 += d[i] * d[i];
          std::vector<double> sorted = d;
          std::sort(sorted.begin(), sorted.end());
          const double w = double(window) * dt;
          double e = -1;  // largest distance between the means over the last two windows / window
          if (long(history.size()) == 2 * window + 1) {
            double largest = 0;
            for (size_t i = 0; i < x.size(); ++i) {
              Eigen::Vector3d m0 = Eigen::Vector3d::Zero(), m1 = Eigen::Vector3d::Zero();
              for (long j = 0; j < window; ++j) m0 += history[size_t(j)][i], m1 += history[size_t(j + window + 1)][i];
              largest = std::max(largest, (m1 - m0).norm() / double(window));
            }
            e = largest / w;
          }
          std::printf("step,%d,%d,%.5f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", f - 4, pull, t, sorted.back() / w,
                      std::sqrt(sum2 / double(x.size())) / w, sorted[size_t(0.99 * double(x.size()))] / w,
                      0.5 * ke / double(x.size()), e, sim->max_speed());
        }
        if (next_checkpoint < checkpoints.size() && t + 1e-9 >= checkpoints[next_checkpoint]) {
          const Perceived p = perceive_state(scene, camera, options, sim->state());
          std::printf("perceived,%d,%d,%.5f,%.6g,%.6g,%.6g,%.6g,0,0\n", f - 4, pull, t, p.global, p.local,
                      p.coverage, p.coverage_mesh);
          ++next_checkpoint;
        }
      }
      std::fflush(stdout);
    }
  }
  return 0;
}
