// Simulator speed: ms per step of the 40 × 40 default cloth with friction and self-collision
// (Bullet and mass-spring backends), and wall time to settle after a typical pull. Reported in
// docs/performance.md and docs/massspring.md.
#include <benchmark/benchmark.h>

#include "clothloop/sim/simulator.h"

namespace clothloop {
namespace {

/// The default cloth after one grasp-and-drop: layers touching, so self-collision works.
const ClothState& crumpled_cloth() {
  static const ClothState state = [] {
    const Scene scene = default_scene();
    auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
    crumple(*sim, scene, 1, 3);
    return sim->state();
  }();
  return state;
}

void BM_StepCrumpled40x40(benchmark::State& bench) {
  const Scene scene = default_scene();
  auto sim = make_simulator(scene, crumpled_cloth());
  for (auto _ : bench) sim->step();
  bench.SetLabel("ms/step: see real_time");
}
BENCHMARK(BM_StepCrumpled40x40)->Unit(benchmark::kMillisecond)->Iterations(480);

// The same without the crossing guard (cloth.crossing_guard: false): what the guard costs.
void BM_StepCrumpled40x40NoGuard(benchmark::State& bench) {
  Scene scene = default_scene();
  scene.cloth.crossing_guard = false;
  auto sim = make_simulator(scene, crumpled_cloth());
  for (auto _ : bench) sim->step();
}
BENCHMARK(BM_StepCrumpled40x40NoGuard)->Unit(benchmark::kMillisecond)->Iterations(480);

void BM_StepFlat40x40(benchmark::State& bench) {
  const Scene scene = default_scene();
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  for (auto _ : bench) sim->step();
}
BENCHMARK(BM_StepFlat40x40)->Unit(benchmark::kMillisecond)->Iterations(480);

/// Cost as the cloth grows (docs/performance.md "Scaling"): N × N nodes on the default 0.5 m
/// cloth, dropped from 1 cm so table contact and the self-collision passes run; the first
/// 0.1 s (the fall) is set-up, then `Iterations` steps are timed.
void BM_StepDroppedNxN(benchmark::State& bench) {
  Scene scene = default_scene();
  const int n = int(bench.range(0));
  scene.cloth.resolution = {n, n};
  auto sim = make_simulator(scene, flat_cloth(scene, 0.01));
  run_for(*sim, 0.1);
  for (auto _ : bench) sim->step();
  bench.counters["nodes"] = double(n) * n;
}
BENCHMARK(BM_StepDroppedNxN)->Unit(benchmark::kMillisecond)->Arg(20)->Arg(40)->Arg(80)->Arg(120)->Iterations(60);

/// The paper's mass-spring backend (sim.backend: massspring) on the same crumpled state as
/// BM_StepCrumpled40x40, so both backends are measured in one run (docs/massspring.md).
Scene massspring_scene() {
  Scene scene = default_scene();
  scene.sim.backend = SimBackend::massspring;
  return scene;
}

void BM_StepCrumpled40x40MassSpring(benchmark::State& bench) {
  auto sim = make_simulator(massspring_scene(), crumpled_cloth());
  for (auto _ : bench) sim->step();
  bench.SetLabel("ms/step: see real_time");
}
BENCHMARK(BM_StepCrumpled40x40MassSpring)->Unit(benchmark::kMillisecond)->Iterations(480);

/// The same with one contact pass per step (massspring.contact_passes: 1), the cheaper setting.
void BM_StepCrumpled40x40MassSpringOnePass(benchmark::State& bench) {
  Scene scene = massspring_scene();
  scene.massspring.contact_passes = 1;
  auto sim = make_simulator(scene, crumpled_cloth());
  for (auto _ : bench) sim->step();
}
BENCHMARK(BM_StepCrumpled40x40MassSpringOnePass)->Unit(benchmark::kMillisecond)->Iterations(480);

void BM_StepFlat40x40MassSpring(benchmark::State& bench) {
  const Scene scene = massspring_scene();
  auto sim = make_simulator(scene, flat_cloth(scene, 0.0));
  for (auto _ : bench) sim->step();
}
BENCHMARK(BM_StepFlat40x40MassSpring)->Unit(benchmark::kMillisecond)->Iterations(480);

/// A planner-sized pull (8 cm drag of a border point, 5 cm lift) on the crumpled cloth, then
/// settling: the simulation part of one flattening iteration.
void BM_PullAndSettle40x40(benchmark::State& bench) {
  const Scene scene = default_scene();
  double settle_sim_s = 0;
  for (auto _ : bench) {
    bench.PauseTiming();
    auto sim = make_simulator(scene, crumpled_cloth());
    const Eigen::Vector2d grasp = crumpled_cloth().mesh.positions[0].head<2>();
    bench.ResumeTiming();
    execute_drag(*sim, scene.gripper, scene.cloth.thickness, grasp, scene.gripper.lift_height, {-0.08, 0});
    settle_sim_s = settle(*sim, scene.sim).duration_s;
  }
  bench.counters["settle_sim_s"] = settle_sim_s;
}
BENCHMARK(BM_PullAndSettle40x40)->Unit(benchmark::kSecond)->Iterations(3);

}  // namespace
}  // namespace clothloop

BENCHMARK_MAIN();
