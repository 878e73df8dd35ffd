// Measurements of the material model that docs/simulation.md quotes (not a test: each number is
// a whole simulation, and the targets are not met yet). Usage:
//   material_study drape PRESET NODES BACKEND [OUT.ply] [KEY=VALUE...]
//                                                         drape coefficient over a 0.18 m table
//     keys (diagnostics of issue 11): S (cloth shear stiffness, N/m), Y, G (N·m), beta (s), bullet_shear
//     (shear link kLST), bend (distance-2 kLST), iters, dt, cg_tol, settle_max, settle_speed, self_collision,
//     table_mu, thickness, shear_limit, structural_limit, clamp (0: the cloth lies free on the table)
//   material_study strip PRESET NODES BACKEND [OUT.ply] [KEY=VALUE...]  a 2-D drape: a strip over a long table
//   material_study curtain NODES                          a tilted sheet dropped at dt 1/240, 1/480, 1/960
//   material_study crumples NODES DROPS SEEDS DT_DENOMINATOR...
//                                                         seeded crumples (seeds 1..SEEDS) of the default cloth
//     at each dt = 1/DT_DENOMINATOR: coverage and mean node height, their means with 95 % intervals, and
//     each dt's difference from the first with its interval (Welch)
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "clothloop/core/errors.h"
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

/// Applies one KEY=VALUE diagnostic override (see the usage above); false if unknown.
bool override_key(Scene& scene, DrapeSetup& setup, const std::string& kv) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos) return false;
  const std::string key = kv.substr(0, eq);
  const double v = std::atof(kv.c_str() + eq + 1);
  if (key == "S") scene.cloth.fabric.shear_stiffness = v;
  else if (key == "Y") scene.cloth.fabric.stretch_stiffness = v;
  else if (key == "G") scene.cloth.fabric.bending_rigidity = v;
  else if (key == "beta") scene.cloth.fabric.internal_damping = v;
  else if (key == "bullet_shear") scene.cloth.shear = v;
  else if (key == "bend") scene.cloth.bend = v;
  else if (key == "iters") scene.sim.solver_iterations = int(v);
  else if (key == "dt") scene.sim.timestep = v;
  else if (key == "cg_tol") scene.massspring.cg_tolerance = v;
  else if (key == "settle_max") setup.settle_max_time = v;
  else if (key == "settle_speed") scene.sim.settle_speed = v;
  else if (key == "self_collision") scene.cloth.self_collision = v != 0;
  else if (key == "table_mu") scene.table.friction = v;
  else if (key == "thickness") scene.cloth.thickness = v;
  else if (key == "shear_limit") scene.massspring.shear_limit = v;
  else if (key == "structural_limit") scene.massspring.structural_limit = v;
  else if (key == "clamp") setup.clamp = v != 0;
  else return false;
  return true;
}

/// Where the settled drape's edges hang: the middle of a side (node at the middle of row 0) and
/// a corner (node 0), as horizontal distance beyond the table's edge and height (mm).
void print_edges(const ClothState& s, double table_side) {
  const int n = s.mesh.cols;
  const Eigen::Vector3d mid = s.mesh.positions[size_t(n / 2)], corner = s.mesh.positions[0];
  std::printf("  side middle: %.1f mm out, z %.1f mm; corner: (%.1f, %.1f) mm out, z %.1f mm\n",
              1000 * (-mid.y() - table_side / 2), 1000 * mid.z(), 1000 * (-corner.x() - table_side / 2),
              1000 * (-corner.y() - table_side / 2), 1000 * corner.z());
}

/// The preset's fabric at its typical weight draped over a 0.18 m table (run_drape).
int drape(const std::string& preset_name, int nodes, const std::string& backend, const char* out,
          const std::vector<std::string>& overrides) {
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
  for (const std::string& kv : overrides)
    if (!override_key(scene, setup, kv)) {
      std::fprintf(stderr, "unknown override '%s'\n", kv.c_str());
      return 2;
    }
  const auto start = std::chrono::steady_clock::now();
  const DrapeResult d = run_drape(scene, setup);
  std::printf("drape %s %s %dx%d: DC %.4f, largest strain %.1f %%, %s after %.2f s (%.1f s wall)\n",
              preset_name.c_str(), backend.c_str(), nodes, nodes, d.coefficient, 100 * d.max_strain,
              d.settled ? "settled" : "NOT settled", d.settle_time, seconds_since(start));
  print_edges(d.state, setup.table_side);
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

struct Sample {
  double mean = 0, half_width = 0;  ///< mean and the half-width of its 95 % interval (normal, 1.96 SE)
  double variance_of_mean = 0;
};

Sample sample_of(const std::vector<double>& values) {
  const double n = double(values.size());
  double mean = 0, squares = 0;
  for (double v : values) mean += v / n;
  for (double v : values) squares += (v - mean) * (v - mean);
  const double variance_of_mean = n > 1 ? squares / (n - 1) / n : 0;
  return {mean, 1.96 * std::sqrt(variance_of_mean), variance_of_mean};
}

/// Seeded grasp-and-drop crumples at several timesteps: does a crumple's outcome, as a
/// distribution over seeds, depend on dt (issue 11)? Single crumples are chaotic (a seed's
/// outcome at one dt says nothing of its outcome at another), so the seeds are independent
/// samples and the comparison is of means.
int crumples(int nodes, int drops, int seeds, const std::vector<double>& denominators) {
  std::vector<Sample> coverage, height;
  for (const double denominator : denominators) {
    std::vector<double> c, h;
    int failures = 0;
    const auto start = std::chrono::steady_clock::now();
    for (int seed = 1; seed <= seeds; ++seed) {
      Scene scene = default_scene();
      scene.cloth.resolution = {nodes, nodes};
      scene.sim.timestep = 1.0 / denominator;
      auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
      try {
        crumple(*sim, scene, drops, std::uint64_t(seed));
      } catch (const SimulationError& e) {  // counted and named, not a sample
        std::printf("seed %d dt 1/%.0f: failed: %s\n", seed, denominator, e.what());
        ++failures;
        continue;
      }
      const ClothState end = sim->state();
      double z = 0;
      for (const Eigen::Vector3d& x : end.mesh.positions) z += x.z() / double(end.size());
      c.push_back(projected_area(end) / (scene.cloth.size[0] * scene.cloth.size[1]));
      h.push_back(1000 * z);
      std::printf("seed %d dt 1/%.0f: coverage %.4f mean height %.2f mm\n", seed, denominator, c.back(), h.back());
      std::fflush(stdout);
    }
    coverage.push_back(sample_of(c)), height.push_back(sample_of(h));
    std::printf("dt 1/%.0f, %d seeds (%d failed): coverage %.4f ± %.4f, mean height %.2f ± %.2f mm (%.0f s wall)\n",
                denominator, int(c.size()), failures, coverage.back().mean, coverage.back().half_width, height.back().mean, height.back().half_width,
                seconds_since(start));
  }
  auto difference = [](const Sample& a, const Sample& b) {  // b − a relative to a, with its 95 % interval
    const double half = 1.96 * std::sqrt(a.variance_of_mean + b.variance_of_mean);
    return std::array<double, 3>{(b.mean - a.mean) / a.mean, (b.mean - a.mean - half) / a.mean,
                                 (b.mean - a.mean + half) / a.mean};
  };
  for (size_t k = 1; k < denominators.size(); ++k) {
    const auto dc = difference(coverage[0], coverage[k]), dh = difference(height[0], height[k]);
    std::printf("dt 1/%.0f against 1/%.0f: coverage %+.1f %% [%+.1f, %+.1f], mean height %+.1f %% [%+.1f, %+.1f]\n",
                denominators[k], denominators[0], 100 * dc[0], 100 * dc[1], 100 * dc[2], 100 * dh[0], 100 * dh[1],
                100 * dh[2]);
  }
  return 0;
}

/// A 0.3 m strip, `nodes` along it and enough across for square cells on a 24 mm width, laid
/// centred across a 0.18 m wide, long table: a two-dimensional drape whose flaps are heavy
/// elasticas hanging over the rim (no corners). Prints where the flap tips hang.
int strip(const std::string& preset_name, int nodes, const std::string& backend, const char* out,
          const std::vector<std::string>& overrides) {
  const FabricPreset* preset = find_fabric_preset(preset_name);
  if (!preset) return 2;
  Scene scene = default_scene();
  scene.sim.backend = parse_choice<SimBackend>(backend, "BACKEND");
  scene.cloth.material = preset_name;
  scene.cloth.fabric = preset->material;
  DrapeSetup setup;
  for (const std::string& kv : overrides)
    if (!override_key(scene, setup, kv)) return 2;
  const double length = 0.3, spacing = length / (nodes - 1);
  const int across = std::max(2, int(std::lround(0.024 / spacing)) + 1);
  scene.cloth.size = {length, spacing * (across - 1)};
  scene.cloth.resolution = {nodes, across};
  scene.cloth.mass = preset->areal_density * scene.cloth.size[0] * scene.cloth.size[1];
  scene.table.size = {0.18, 0.5};
  scene.sim.settle_max_time = setup.settle_max_time;
  const auto start = std::chrono::steady_clock::now();
  auto sim = make_simulator(scene, flat_cloth(scene, 0.001));
  const SettleResult settled = settle(*sim, scene.sim);
  const ClothState s = sim->state();
  const Eigen::Vector3d tip = s.mesh.positions[0], other = s.mesh.positions[size_t(nodes - 1)];
  std::printf("strip %s %s %dx%d: tips %.1f / %.1f mm out, z %.1f / %.1f mm, strain %.1f %%, %s after %.2f s (%.1f s wall)\n",
              preset_name.c_str(), backend.c_str(), nodes, across, 1000 * (-tip.x() - 0.09), 1000 * (other.x() - 0.09),
              1000 * tip.z(), 1000 * other.z(), 100 * max_structural_strain(s), settled.settled ? "settled" : "NOT settled",
              settled.duration_s, seconds_since(start));
  if (out) save_state(out, s);
  return 0;
}

/// Splits the arguments after the backend into KEY=VALUE overrides and an output path.
void split_arguments(int argc, char** argv, const char*& out, std::vector<std::string>& overrides) {
  for (int i = 5; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.find('=') != std::string::npos) overrides.push_back(arg);
    else out = argv[i];
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "";
  const char* out = nullptr;
  std::vector<std::string> overrides;
  split_arguments(argc, argv, out, overrides);
  if (what == "drape" && argc >= 5) return drape(argv[2], std::atoi(argv[3]), argv[4], out, overrides);
  if (what == "strip" && argc >= 5) return strip(argv[2], std::atoi(argv[3]), argv[4], out, overrides);
  if (what == "curtain" && argc == 3) return curtain(std::atoi(argv[2]));
  if (what == "crumples" && argc >= 6) {
    std::vector<double> denominators;
    for (int k = 5; k < argc; ++k) denominators.push_back(std::atof(argv[k]));
    return crumples(std::atoi(argv[2]), std::atoi(argv[3]), std::atoi(argv[4]), denominators);
  }
  std::fprintf(stderr, "usage: material_study drape|strip PRESET NODES BACKEND [OUT.ply] [KEY=VALUE...] | curtain NODES | "
                       "crumples NODES DROPS SEEDS DT_DENOMINATOR...\n");
  return 2;
}
