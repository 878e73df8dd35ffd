// Measurements of the material model that docs/simulation.md quotes (not a test: each number is
// a whole simulation, and the targets are not met yet). Usage:
//   material_study drape PRESET NODES BACKEND [OUT.ply]   drape coefficient over a 0.18 m table
//   material_study curtain NODES                          a tilted sheet dropped at dt 1/240, 1/480, 1/960
#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "clothloop/core/fabric.h"
#include "clothloop/core/scene.h"
#include "clothloop/sim/cloth_state.h"
#include "clothloop/sim/drape.h"
#include "clothloop/sim/simulator.h"
#include "clothloop/sim/state_report.h"

namespace {

using namespace clothloop;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// The preset's fabric at its typical weight draped over a 0.18 m table (run_drape).
int drape(const std::string& preset_name, int nodes, const std::string& backend, const char* out) {
  const FabricPreset* preset = find_fabric_preset(preset_name);
  if (!preset) {
    std::fprintf(stderr, "unknown preset '%s'\n", preset_name.c_str());
    return 2;
  }
  Scene scene = default_scene();
  scene.sim.backend = parse_choice<SimBackend>(backend, "BACKEND");
  scene.cloth.material = preset_name;
  scene.cloth.fabric = preset->material;
  scene.cloth.mass = preset->areal_density * scene.cloth.size[0] * scene.cloth.size[1];
  DrapeSetup setup;
  setup.nodes = nodes;
  const auto start = std::chrono::steady_clock::now();
  const DrapeResult d = run_drape(scene, setup);
  std::printf("drape %s %s %dx%d: DC %.4f, largest strain %.1f %%, %s after %.2f s (%.1f s wall)\n",
              preset_name.c_str(), backend.c_str(), nodes, nodes, d.coefficient, 100 * d.max_strain,
              d.settled ? "settled" : "NOT settled", d.settle_time, seconds_since(start));
  if (out) save_state(out, d.state);
  return 0;
}

/// The default cloth stood up on its −y border, leaning 20° towards +y, and let fall: a
/// deterministic drop whose outcome should not depend on the timestep.
int curtain(int nodes) {
  for (const double dt : {1.0 / 240, 1.0 / 480, 1.0 / 960}) {
    Scene scene = default_scene();
    scene.cloth.resolution = {nodes, nodes};
    scene.sim.timestep = dt;
    ClothState s = flat_cloth(scene, 0.0);
    const double lean = 20 * M_PI / 180;
    for (Eigen::Vector3d& x : s.mesh.positions) {
      const double up = x.y() + scene.cloth.size[1] / 2;
      x = Eigen::Vector3d(x.x(), -0.1 + up * std::sin(lean), 0.01 + up * std::cos(lean));
    }
    const auto start = std::chrono::steady_clock::now();
    auto sim = make_simulator(scene, s);
    run_for(*sim, 1.0);
    settle(*sim, scene.sim);
    const ClothState end = sim->state();
    double height = 0;
    for (const Eigen::Vector3d& x : end.mesh.positions) height += x.z() / double(end.size());
    std::printf("curtain %dx%d dt 1/%.0f: coverage %.4f, mean height %.2f mm (%.1f s wall)\n", nodes, nodes, 1 / dt,
                projected_area(end) / (scene.cloth.size[0] * scene.cloth.size[1]), 1000 * height,
                seconds_since(start));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "";
  if (what == "drape" && (argc == 5 || argc == 6))
    return drape(argv[2], std::atoi(argv[3]), argv[4], argc == 6 ? argv[5] : nullptr);
  if (what == "curtain" && argc == 3) return curtain(std::atoi(argv[2]));
  std::fprintf(stderr, "usage: material_study drape PRESET NODES BACKEND [OUT.ply] | curtain NODES\n");
  return 2;
}
