// Contact study (issues 11 and 13): what keeps a crumpled cloth moving when it should be at rest,
// and which stage of the step moves it. docs/contact.md "Nodes that keep moving at rest" has the
// results. Not a test: a measurement of the Bullet backend's stages, read through the contact
// layer's stage observer (contact_layer.h).
//
// Usage:
//   contact_study STATE.ply STEPS [KEY=VALUE...]          a state at rest (e.g. `clothloop crumple`)
//   contact_study crumple DROPS SEED STEPS [KEY=VALUE...]  crumple the default cloth first
//   contact_study pull STATE.ply... [KEY=VALUE...]         per state: a pull, then settle()
//   contact_study fold STEPS [KEY=VALUE...]                the default cloth folded in half, settled
//   contact_study drag STATE.ply GX GY DX DY [KEY=VALUE...] a planner drag (grasp at GX GY, moved by
//                                                          DX DY, m), then settle(): guard counts step by step
// keys: out=PATH (save the crumpled state; for a state or a fold, the state at the window's end), top=N (nodes listed), warmup=STEPS (stepped before
// the window, default 0), iters, friction (cloth–cloth μ), guard (0/1), dt, res (nodes a side),
// size (m a side), tilt (table, degrees), lift_low (crumple lift, m), settle_max (s), shear (kLST of
// Bullet's shear links instead of the implicit shear, e.g. 0.97), inelastic (0/1: ContactParams::inelastic_self_contact), sides (0/1:
// ContactParams::sides_from_guard), guard_friction (0/1: ContactParams::guard_friction), stretch (iterations of the stretch solve after the passes,
// ContactParams::contact_stretch_iterations), stretch_tol (its tolerance), trace=N (pull: every N
// steps the kinetic energy and the fastest node; a state: every N steps of the window the kinetic
// energy, Σ m g z and the largest speed), table_mu (table friction), table_load (0/1:
// ContactParams::table_load_without_links); fabric keys S (N/m), G (N m), beta (s), and
// bend (kLST of Bullet's bending links), selfcol (0/1), massspring (0/1: the backend), slides (0/1:
// ContactParams::table_support_slides).
//
// Per stage of every step in the window (Bullet's own step split into its inertial part
// x0 + v0 dt and its solve, the table contact, the self-collision passes, the crossing guard)
// it sums each node's displacement by that stage, and after each stage the largest structural
// strain; at the end the nodes that moved most, what moved them, and whether the stages cancel
// (a see-saw: the solve pulls a node one way, a contact pushes it back).
// `pull`: grasps the state at node 0's place (as sim_bench's BM_PullAndSettle40x40), drags it
// 8 cm away from the cloth's middle (5 cm lift), and reports how long settle() takes, with the
// state it ends in: the simulation part of a flattening iteration without perception.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bullet_simulator.h"
#include "clothloop/core/scene.h"
#include "clothloop/sim/cloth_state.h"
#include "clothloop/sim/physical_checks.h"
#include "clothloop/sim/simulator.h"
#include "clothloop/sim/state_report.h"
#include "cloth_links.h"
#include "contact_layer.h"

namespace {

using namespace clothloop;
using sim_detail::ContactStage;
using Eigen::Vector3d;

/// Parts of a step: 0 inertia (v0 dt), 1 Bullet's solve (the rest of its step), 2 table,
/// 3 self-collision passes, 4 crossing guard.
constexpr int kParts = 5;
constexpr const char* kPartNames[kParts] = {"inertia", "solve", "table", "passes", "guard"};

struct NodeTrace {
  std::array<double, kParts> path{};  // Σ |Δ| per part (m)
  std::array<Vector3d, kParts> net{};  // Σ Δ per part
  double solve_dot_contact = 0;       // Σ Δ_solve · Δ_contact (contact = passes + guard)
  double solve_contact_norms = 0;     // Σ |Δ_solve| |Δ_contact|
  int moving_steps = 0;               // steps with |Δ| > 0.1 mm
  double step_path = 0;               // Σ |x_end − x0| over the steps
};

struct StepTrace {
  std::array<double, kParts> max_move{};  // largest |Δ| of a node per part
  std::array<double, kParts> strain{};    // largest structural strain after each part (0: after inertia)
};

double max_strain(const std::vector<Vector3d>& x, const std::vector<sim_detail::Link>& links, int* over10 = nullptr) {
  double largest = 0;
  int over = 0;
  for (const auto& link : links) {
    if (link.kind != SpringKind::kStructural) continue;
    const double s = std::abs((x[size_t(link.a)] - x[size_t(link.b)]).norm() / link.rest_length - 1);
    largest = std::max(largest, s);
    over += s > 0.1;
  }
  if (over10) *over10 = over;
  return largest;
}

/// Σ ½ m |v|² over the nodes (J).
double kinetic_energy(const ClothState& s) {
  double energy = 0;
  for (size_t i = 0; i < s.size(); ++i) energy += 0.5 * s.masses[i] * s.velocities[i].squaredNorm();
  return energy;
}

constexpr double kGravity = 9.81;  // m/s², the default scene's

/// Contact-layer switches of the study (applied to the simulator's layer); -1: the default.
int g_table_load = -1, g_inelastic = -1, g_sides = -1, g_node = -1, g_stretch = -1, g_guard_friction = -1, g_trace = 0, g_slides = -1;
double g_stretch_tolerance = 0.05;

void configure_layer(ClothSimulator& sim) {
  sim_detail::ContactLayer* layer = sim_detail::bullet_contact_layer(sim);
  if (layer && g_inelastic >= 0) layer->set_inelastic_self_contact(g_inelastic != 0);
  if (layer && g_sides >= 0) layer->set_sides_from_guard(g_sides != 0);
  if (layer && g_slides >= 0) layer->set_table_support_slides(g_slides != 0);
  if (layer && g_table_load >= 0) layer->set_table_load_without_links(g_table_load != 0);
  if (layer && g_guard_friction >= 0) layer->set_guard_friction(g_guard_friction != 0);
  if (layer && g_stretch >= 0) layer->set_contact_stretch(g_stretch, g_stretch_tolerance);
}

bool apply_key(Scene& scene, const std::string& kv, std::string& out, int& top, int& warmup) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos) return false;
  const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
  const double v = std::atof(value.c_str());
  if (key == "out") out = value;
  else if (key == "top") top = int(v);
  else if (key == "warmup") warmup = int(v);
  else if (key == "iters") scene.sim.solver_iterations = int(v);
  else if (key == "friction") scene.cloth.friction = v;
  else if (key == "guard") scene.cloth.crossing_guard = v != 0;
  else if (key == "dt") scene.sim.timestep = v;
  else if (key == "inelastic") g_inelastic = int(v);
  else if (key == "sides") g_sides = int(v);
  else if (key == "guard_friction") g_guard_friction = int(v);
  else if (key == "node") g_node = int(v);
  else if (key == "trace") g_trace = int(v);
  else if (key == "slides") g_slides = int(v);
  else if (key == "massspring") scene.sim.backend = v != 0 ? SimBackend::massspring : SimBackend::bullet;
  else if (key == "S") scene.cloth.fabric.shear_stiffness = v;
  else if (key == "G") scene.cloth.fabric.bending_rigidity = v;
  else if (key == "beta") scene.cloth.fabric.internal_damping = v;
  else if (key == "bend") scene.cloth.bend = v;
  else if (key == "selfcol") scene.cloth.self_collision = v != 0;
  else if (key == "stretch") g_stretch = int(v);
  else if (key == "stretch_tol") g_stretch_tolerance = v;
  else if (key == "res") scene.cloth.resolution = {int(v), int(v)};
  else if (key == "size") scene.cloth.size = {v, v};
  else if (key == "table_mu") scene.table.friction = v;
  else if (key == "table_load") g_table_load = int(v);
  else if (key == "tilt") scene.table.tilt_deg = v;
  else if (key == "lift_low") scene.crumple.lift_height[0] = v;
  else if (key == "settle_max") scene.sim.settle_max_time = v;
  else if (key == "shear") scene.cloth.shear = v;  // Bullet's position-based shear links back (kLST)
  else return false;
  return true;
}

/// The `pull` mode (see the top): one line per state.
int pull_and_settle(int argc, char** argv) {
  Scene scene = default_scene();
  std::string out;
  int top = 0, warmup = 0;
  std::vector<std::string> states;
  for (int arg = 2; arg < argc; ++arg)
    if (!apply_key(scene, argv[arg], out, top, warmup)) states.push_back(argv[arg]);
  std::vector<double> durations;
  int settled = 0;
  std::printf("%-28s %9s %8s %10s %10s %8s %6s %10s\n", "state", "settle_s", "settled", "win_speed", "max_speed",
              "strain%", "isect", "energy_J");
  for (const std::string& path : states) {
    auto sim = make_simulator(scene, load_state(path, {}, scene.cloth.mass, scene.cloth.thickness));
    configure_layer(*sim);
    const ClothState s = sim->state();
    Eigen::Vector2d middle = Eigen::Vector2d::Zero();
    for (const Vector3d& x : s.mesh.positions) middle += x.head<2>() / double(s.size());
    const Eigen::Vector2d grasp = s.mesh.positions[0].head<2>();
    Eigen::Vector2d away = grasp - middle;
    away = away.norm() > 1e-9 ? away.normalized() : Eigen::Vector2d(-1, 0);
    long step = 0;
    // trace=N: every N steps, the kinetic energy and the fastest node (where a pull keeps moving).
    auto trace = [&](const ClothSimulator& now) {
      if (g_trace <= 0 || step++ % g_trace) return;
      const ClothState c = now.state();
      const double energy = kinetic_energy(c);
      double fastest = 0, height = 0, mass = 0, low = 0, low_speed = 0;
      Vector3d centre = Vector3d::Zero();
      size_t at = 0;
      for (size_t i = 0; i < c.size(); ++i) {
        height += c.masses[i] * c.mesh.positions[i].z(), mass += c.masses[i];
        centre += c.masses[i] * c.mesh.positions[i];
        if (c.velocities[i].norm() > fastest) fastest = c.velocities[i].norm(), at = i;
        if (c.mesh.positions[i].z() < 0.0025) low += 1, low_speed += c.velocities[i].head<2>().norm();
      }
      const Vector3d& x = c.mesh.positions[at];
      centre /= mass;
      std::printf("  t %.3f kinetic %.3e J, m g z %.4e J, centre (%.4f %.4f %.4f); fastest node %4zu %.3f m/s at (%.3f %.3f %.3f); %.0f nodes on the table, mean speed %.4f m/s\n",
                  now.time(), energy, kGravity * height, centre.x(), centre.y(), centre.z(), at, fastest, x.x(), x.y(), x.z(), low, low > 0 ? low_speed / low : 0.0);
    };
    execute_drag(*sim, scene.gripper, scene.cloth.thickness, grasp, scene.gripper.lift_height, 0.08 * away, trace);
    const SettleResult r = settle(*sim, scene.sim, trace);
    const StateReport report = inspect_state(sim->state());
    if (!out.empty()) save_state(out, sim->state());  // out=PATH: the (last) state after settle()
    const double energy = kinetic_energy(sim->state());  // at the end of settle()
    std::printf("%-28s %9.3f %8d %10.4f %10.3f %8.1f %6d %10.2e\n", path.c_str(), r.duration_s, int(r.settled),
                r.window_speed, r.max_speed, 100 * report.max_strain, report.intersecting_triangle_pairs, energy);
    durations.push_back(r.duration_s), settled += r.settled;
    if (const sim_detail::ContactLayer* layer = sim_detail::bullet_contact_layer(*sim)) {
      std::printf("  edge stretch solve: %ld steps, %ld solves of %.0f steps\n", layer->stretch_stats().steps,
                  layer->stretch_stats().iterations, sim->time() / sim->timestep());
      const sim_detail::GuardStats& guard = layer->guard_stats();
      std::printf("  guard: %ld broad phases and %ld partial updates in %ld steps, %ld vertex-face + %ld edge-edge "
                  "pairs per broad phase\n",
                  guard.broad_phases, guard.partial_updates, guard.steps,
                  guard.vertex_face_pairs / std::max(1L, guard.broad_phases),
                  guard.edge_edge_pairs / std::max(1L, guard.broad_phases));
      const sim_detail::SelfContactStats& self = layer->self_contact_stats();
      std::printf("  passes: %ld broad phases in %ld steps, %.0f pairs kept and %.0f taken per step\n",
                  self.broad_phases, guard.steps, double(self.kept_pairs) / std::max(1L, guard.steps),
                  double(self.pairs) / std::max(1L, guard.steps));
    }
  }
  if (durations.empty()) return 2;
  double mean = 0;
  for (double d : durations) mean += d / double(durations.size());
  std::sort(durations.begin(), durations.end());
  const size_t m = durations.size() / 2;
  const double median = durations.size() % 2 ? durations[m] : 0.5 * (durations[m - 1] + durations[m]);
  std::printf("settle: median %.3f s, mean %.3f s simulated; %d of %zu settled\n", median, mean, settled,
              durations.size());
  return 0;
}

/// The `drag` mode (see the top): one planner drag, step by step, until it ends or blows up.
int drag_step_by_step(int argc, char** argv) {
  if (argc < 7) {
    std::fprintf(stderr, "usage: contact_study drag STATE.ply GX GY DX DY [KEY=VALUE...]\n");
    return 2;
  }
  Scene scene = default_scene();
  std::string out;
  int top = 0, warmup = 0;
  for (int arg = 7; arg < argc; ++arg)
    if (!apply_key(scene, argv[arg], out, top, warmup)) std::fprintf(stderr, "unknown key %s\n", argv[arg]);
  const ClothState initial = load_state(argv[2], {}, scene.cloth.mass, scene.cloth.thickness);
  auto sim = make_simulator(scene, initial);
  configure_layer(*sim);
  const std::vector<sim_detail::Link> links = sim_detail::cloth_links(initial);
  const sim_detail::ContactLayer* layer = sim_detail::bullet_contact_layer(*sim);
  sim_detail::GuardStats last = layer ? layer->guard_stats() : sim_detail::GuardStats{};
  int step = 0;
  auto observe = [&](const ClothSimulator& s) {
    const ClothState now = s.state();
    int over10 = 0;
    const double strain = max_strain(now.mesh.positions, links, &over10);
    const sim_detail::GuardStats stats = layer ? layer->guard_stats() : sim_detail::GuardStats{};
    std::printf("step %4d t %.4f strain %6.1f %% (%3d > 10 %%) impacts %3ld zone rounds %2ld frozen %3ld unresolved %ld\n",
                step++, s.time(), 100 * strain, over10, stats.impacts - last.impacts,
                stats.zone_rounds - last.zone_rounds, stats.frozen_nodes - last.frozen_nodes,
                stats.unresolved_pairs - last.unresolved_pairs);
    last = stats;
  };
  const Eigen::Vector2d grasp(std::atof(argv[3]), std::atof(argv[4])), move(std::atof(argv[5]), std::atof(argv[6]));
  try {
    execute_drag(*sim, scene.gripper, scene.cloth.thickness, grasp, scene.gripper.lift_height, move, observe);
    std::printf("released; settling\n");
    if (!out.empty()) save_state(out, sim->state());  // out=PATH: the state at the release
    settle(*sim, scene.sim, observe);
  } catch (const std::exception& e) {
    std::printf("failed: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "pull") return pull_and_settle(argc, argv);
  if (argc >= 2 && std::string(argv[1]) == "drag") return drag_step_by_step(argc, argv);
  if (argc < 3) {
    std::fprintf(stderr, "usage: contact_study STATE.ply STEPS [KEY=VALUE...]\n"
                         "       contact_study crumple DROPS SEED STEPS [KEY=VALUE...]\n");
    return 2;
  }
  Scene scene = default_scene();
  const bool make_crumple = std::string(argv[1]) == "crumple", make_fold = std::string(argv[1]) == "fold";
  int arg = make_crumple ? 4 : 2;
  if (argc <= arg) return 2;
  const int steps = std::atoi(argv[arg++]);
  std::string out;
  int top = 12, warmup = 0;
  for (; arg < argc; ++arg)
    if (!apply_key(scene, argv[arg], out, top, warmup)) {
      std::fprintf(stderr, "unknown key '%s'\n", argv[arg]);
      return 2;
    }
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<ClothSimulator> sim;
  if (make_crumple) {
    sim = make_simulator(scene, flat_cloth(scene, 0.0));
    configure_layer(*sim);
    const int drops = std::atoi(argv[2]);
    const auto seed = std::uint64_t(std::atoll(argv[3]));
    double settled_s = 0;
    int unsettled = 0;
    for (const SettleResult& r : crumple(*sim, scene, drops, seed)) settled_s += r.duration_s, unsettled += !r.settled;
    const ClothState crumpled = sim->state();
    const double coverage =
        projected_area(crumpled, 0.002) / (scene.cloth.size[0] * scene.cloth.size[1]);  // of the flat cloth
    std::printf("crumple %d drops seed %d: %.2f s simulated, settles %.2f s (%d not settled), coverage %.3f, "
                "%.1f s wall\n", drops, int(seed), sim->time(), settled_s, unsettled, coverage,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (!out.empty()) save_state(out, sim->state());
  } else if (make_fold) {
    sim = make_simulator(scene, folded_cloth(scene, 0.005));
    configure_layer(*sim);
    const SettleResult r = settle(*sim, scene.sim);
    std::printf("fold settled %d after %.2f s\n", int(r.settled), r.duration_s);
  } else {
    sim = make_simulator(scene, load_state(argv[1], {}, scene.cloth.mass, scene.cloth.thickness));
    configure_layer(*sim);
  }
  sim_detail::ContactLayer* layer = sim_detail::bullet_contact_layer(*sim);
  if (!layer) {
    std::fprintf(stderr, "contact_study needs the Bullet backend\n");
    return 2;
  }
  for (int k = 0; k < warmup; ++k) sim->step();
  const ClothState initial = sim->state();
  const std::vector<sim_detail::Link> links = sim_detail::cloth_links(initial);
  const size_t n = initial.size();
  const double dt = sim->timestep();
  {
    const StateReport r = inspect_state(initial);
    std::printf("start: %d intersecting pairs, max strain %.1f %%, max speed %.3f m/s, mean speed %.4f m/s\n",
                r.intersecting_triangle_pairs, 100 * r.max_strain, r.max_speed, r.mean_speed);
  }

  std::vector<NodeTrace> nodes(n);
  // Links strained by more than 10 % at the start: their mean strain after each part.
  std::vector<int> watched;
  for (size_t k = 0; k < links.size(); ++k) {
    const auto& link = links[k];
    if (link.kind != SpringKind::kStructural) continue;
    const double strain = (initial.mesh.positions[size_t(link.a)] - initial.mesh.positions[size_t(link.b)]).norm() /
                              link.rest_length - 1;
    if (std::abs(strain) > 0.1) watched.push_back(int(k));
  }
  std::vector<std::array<double, kParts>> watched_strain(watched.size());
  const auto watch = [&](int part, const std::vector<Vector3d>& x) {
    for (size_t k = 0; k < watched.size(); ++k) {
      const auto& link = links[size_t(watched[k])];
      watched_strain[k][size_t(part)] += (x[size_t(link.a)] - x[size_t(link.b)]).norm() / link.rest_length - 1;
    }
  };
  std::vector<StepTrace> trace;
  std::vector<Vector3d> x_stage, x_solver, x_contact_start;
  StepTrace current;
  std::vector<Vector3d> x0, v0;
  const sim_detail::GuardStats guard_before = layer->guard_stats();
  const sim_detail::SelfContactStats self_before = layer->self_contact_stats();
  layer->set_stage_observer([&](ContactStage stage, const std::vector<Vector3d>& x) {
    // The part that ends at this stage, and the positions it started from.
    int part;
    std::vector<Vector3d> from(n);
    if (stage == ContactStage::solver) {
      // inertia: x0 → x0 + v0 dt; the solve: from there to Bullet's result
      for (size_t i = 0; i < n; ++i) from[i] = x0[i] + v0[i] * dt;
      for (size_t i = 0; i < n; ++i) {
        const Vector3d d = from[i] - x0[i];
        nodes[i].path[0] += d.norm();
        nodes[i].net[0] += d;
        current.max_move[0] = std::max(current.max_move[0], d.norm());
      }
      current.strain[0] = max_strain(from, links);
      watch(0, from);
      part = 1;
      x_solver = x;
    } else {
      from = x_stage;
      part = stage == ContactStage::table ? 2 : stage == ContactStage::self_passes ? 3 : 4;
    }
    if (g_node >= 0 && trace.size() < 8) {
      const size_t i = size_t(g_node);
      const Vector3d d = x[i] - from[i];
      if (part == 1) std::printf("step %zu node %d start (%.2f %.2f %.2f) mm v0 (%.3f %.3f %.3f) m/s\n", trace.size(),
                                 g_node, 1000 * x0[i].x(), 1000 * x0[i].y(), 1000 * x0[i].z(), v0[i].x(), v0[i].y(),
                                 v0[i].z());
      std::printf("   %-7s (%7.3f %7.3f %7.3f) mm\n", kPartNames[part], 1000 * d.x(), 1000 * d.y(), 1000 * d.z());
    }
    for (size_t i = 0; i < n; ++i) {
      const Vector3d d = x[i] - from[i];
      nodes[i].path[size_t(part)] += d.norm();
      nodes[i].net[size_t(part)] += d;
      current.max_move[size_t(part)] = std::max(current.max_move[size_t(part)], d.norm());
    }
    current.strain[size_t(part)] = max_strain(x, links);
    watch(part, x);
    x_stage = x;
    if (stage == ContactStage::guard) {
      for (size_t i = 0; i < n; ++i) {
        const Vector3d solve = x_solver[i] - (x0[i] + v0[i] * dt), contact = x[i] - x_solver[i];
        nodes[i].solve_dot_contact += solve.dot(contact);
        nodes[i].solve_contact_norms += solve.norm() * contact.norm();
        nodes[i].moving_steps += (x[i] - x0[i]).norm() > 1e-4;
        nodes[i].step_path += (x[i] - x0[i]).norm();

      }
    }
  });
  for (int k = 0; k < steps; ++k) {
    const ClothState s = sim->state();
    x0 = s.mesh.positions;
    v0 = s.velocities;
    current = {};
    sim->step();
    trace.push_back(current);
    if (g_trace > 0 && k % g_trace == 0) {
      const ClothState now = sim->state();
      double potential = 0;
      for (size_t i = 0; i < now.size(); ++i) potential += now.masses[i] * kGravity * now.mesh.positions[i].z();
      std::printf("trace t %.4f kinetic %.3e J m g z %.6e J max speed %.3f m/s\n", sim->time(), kinetic_energy(now),
                  potential, sim->max_speed());
    }
  }
  layer->set_stage_observer({});
  const ClothState final_state = sim->state();
  if (!out.empty() && !make_crumple) save_state(out, final_state);
  const sim_detail::GuardStats& guard = layer->guard_stats();

  // Summary: per part, the mean over steps of the largest move and of the strain after it.
  std::printf("\n%d steps (%.2f s simulated) at rest; per part: mean over steps of the largest node move "
              "(mm) and of the largest strain after it (%%)\n",
              steps, steps * dt);
  for (int p = 0; p < kParts; ++p) {
    double move = 0, strain = 0;
    for (const StepTrace& t : trace) move += t.max_move[size_t(p)], strain += t.strain[size_t(p)];
    std::printf("  %-8s move %7.3f mm  strain after %6.1f %%\n", kPartNames[p], 1000 * move / steps,
                100 * strain / steps);
  }
  std::printf("guard: %ld broad phases, %ld vertex-face + %ld edge-edge pairs per broad phase, %.1f impacts/step, "
              "%ld zone rounds, %ld frozen node-steps\n",
              guard.broad_phases - guard_before.broad_phases,
              (guard.vertex_face_pairs - guard_before.vertex_face_pairs) /
                  std::max(1L, guard.broad_phases - guard_before.broad_phases),
              (guard.edge_edge_pairs - guard_before.edge_edge_pairs) /
                  std::max(1L, guard.broad_phases - guard_before.broad_phases),
              double(guard.impacts - guard_before.impacts) / steps, guard.zone_rounds - guard_before.zone_rounds,
              guard.frozen_nodes - guard_before.frozen_nodes);
  std::printf("guard: crossing or touching pairs met per step: %.1f vertex-face, %.1f edge-edge\n",
              double(guard.vertex_face_crossings - guard_before.vertex_face_crossings) / steps,
              double(guard.edge_edge_crossings - guard_before.edge_edge_crossings) / steps);

  const sim_detail::SelfContactStats& self = layer->self_contact_stats();
  std::printf("passes: %.0f candidate pairs/step, %.1f corrections/step (%.1f crossings undone, %.1f tangled)\n",
              double(self.pairs - self_before.pairs) / steps, double(self.corrections - self_before.corrections) / steps,
              double(self.crossings_undone - self_before.crossings_undone) / steps,
              double(self.tangled - self_before.tangled) / steps);
  const Vector3d pass_force = (self.momentum_dt - self_before.momentum_dt) / (dt * steps * dt);
  std::printf("passes' corrections alone: mean force on the cloth (%.4f %.4f %.4f) N\n", pass_force.x(),
              pass_force.y(), pass_force.z());
  std::printf("stretch solve after the passes: %ld steps, %ld solves\n", layer->contact_stretch_stats().steps,
              layer->contact_stretch_stats().iterations);
  // Motion over the window: total path per node, and the net displacement.
  double largest_net = 0;
  int moving = 0;
  std::vector<int> order(n);
  std::vector<double> path(n);
  for (size_t i = 0; i < n; ++i) {
    order[i] = int(i);
    path[i] = (final_state.mesh.positions[i] - initial.mesh.positions[i]).norm();  // net
    largest_net = std::max(largest_net, path[i]);
    moving += nodes[i].moving_steps > steps / 4;
  }
  // Ranked by the path the whole step moved them (Σ over steps of |x_end − x0|).
  std::vector<double> rank(n);
  for (size_t i = 0; i < n; ++i) rank[i] = nodes[i].step_path;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return rank[size_t(a)] > rank[size_t(b)] || (rank[size_t(a)] == rank[size_t(b)] && a < b); });
  const StateReport end = inspect_state(final_state);
  int over10 = 0;
  max_strain(final_state.mesh.positions, links, &over10);
  std::printf("end: %d intersecting pairs, max strain %.1f %% (%d links > 10 %%), max speed %.3f m/s, mean %.4f m/s; "
              "largest net move over the window %.2f mm; %d nodes moved > 0.1 mm in more than a quarter of the steps\n",
              end.intersecting_triangle_pairs, 100 * end.max_strain, over10, end.max_speed, end.mean_speed,
              1000 * largest_net, moving);
  std::printf("\nnodes pushed most (path over the window, mm, per part; net = |Σ Δ| of the whole step; "
              "cos = Σ Δsolve·Δcontact / Σ |Δsolve||Δcontact|, −1 = the contact undoes the solve)\n");
  std::printf("%6s %8s %8s %8s %8s %8s %8s %7s %6s\n", "node", "inertia", "solve", "table", "passes", "guard", "net",
              "cos", "moving");
  for (int k = 0; k < std::min<int>(top, int(n)); ++k) {
    const size_t i = size_t(order[size_t(k)]);
    const NodeTrace& t = nodes[i];
    std::printf("%6zu %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %7.2f %6d\n", i, 1000 * t.path[0], 1000 * t.path[1],
                1000 * t.path[2], 1000 * t.path[3], 1000 * t.path[4], 1000 * path[i],
                t.solve_contact_norms > 0 ? t.solve_dot_contact / t.solve_contact_norms : 0.0, t.moving_steps);
  }
  // Sums over all nodes.
  std::array<double, kParts> sum{};
  double dot = 0, norms = 0;
  for (const NodeTrace& t : nodes) {
    for (int p = 0; p < kParts; ++p) sum[size_t(p)] += t.path[size_t(p)];
    dot += t.solve_dot_contact, norms += t.solve_contact_norms;
  }
  std::printf("%6s %8.1f %8.1f %8.1f %8.1f %8.1f %8s %7.2f\n", "all", 1000 * sum[0], 1000 * sum[1], 1000 * sum[2],
              1000 * sum[3], 1000 * sum[4], "", norms > 0 ? dot / norms : 0.0);
  // Σ m Δx / dt of each part over the window, divided by the window: the mean force (N) it
  // exerted on the whole cloth. Internal forces sum to zero; the table's friction and gravity
  // are the only external ones (the inertia part is the momentum carried, not a force).
  std::printf("mean force on the cloth per part (N, x y z):");
  for (int p = 1; p < kParts; ++p) {
    Vector3d impulse = Vector3d::Zero();
    for (size_t i = 0; i < n; ++i) impulse += initial.masses[i] * nodes[i].net[size_t(p)] / dt;
    impulse /= steps * dt;
    std::printf("  %s (%.4f %.4f %.4f)", kPartNames[p], impulse.x(), impulse.y(), impulse.z());
  }
  std::printf("\n");
  std::printf("\nlinks strained > 10 %% at the start (%zu): mean strain (%%) after each part, and their nodes' "
              "paths (mm)\n", watched.size());
  for (size_t k = 0; k < std::min<size_t>(watched.size(), size_t(top)); ++k) {
    const auto& link = links[size_t(watched[k])];
    std::printf("  %5d-%-5d", link.a, link.b);
    for (int p = 0; p < kParts; ++p) std::printf(" %s %6.1f", kPartNames[p], 100 * watched_strain[k][size_t(p)] / steps);
    std::printf("  paths %.2f %.2f\n", 1000 * nodes[size_t(link.a)].step_path, 1000 * nodes[size_t(link.b)].step_path);
  }
  std::printf("wall %.1f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}
