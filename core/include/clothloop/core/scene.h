// The scene: every parameter of an experiment, read from YAML (docs/design.md "File formats", docs/scenes.md).
// Every field is optional; the defaults below are the embedded default scene
// (scenes/default.yaml). Units are SI unless a name says otherwise.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "clothloop/core/fabric.h"

namespace clothloop {

// Choices. Each has one name table (scene.cpp): YAML, the command line and every file that
// writes a choice use its names, and nothing downstream compares strings.

/// Which sensor imperfections to simulate (camera.noise).
enum class SensorNoise {
  none,    ///< the exact rendered depth
  kinect,  ///< structured-light depth camera (Kinect v1 like), render/sensor_noise.h
};

/// How the depth image is made (camera.depth_source).
enum class DepthSource {
  mesh,    ///< OSMesa rasterises the cloth's triangles
  points,  ///< the paper's path: visible particles, hidden-point removal, cubic range map
};

/// The flattening planner (planner.method, `--method`): the paper's two perception methods,
/// two baselines, and the look-ahead upper bound (issue 15 item 3: the geometry planner's pulls
/// tried on copies of the simulated state, the best outcome executed; app/lookahead.h).
enum class PlannerMethod { geometry, clustering, random, corner, lookahead };

/// How a planned pull is executed (planner.mode).
enum class PullMode {
  drag,   ///< kinematic: grasp, lift, move by the planned distance, release
  force,  ///< the paper's: a force of the planned magnitude for gripper.force_duration
};

/// How the heuristic sizes a pull (planner.pull_sizing, docs/flattening.md "Pull sizing").
enum class PullSizing {
  strength,  ///< the paper's: force and distance grow linearly with the wrinkle's strength
  slack,     ///< distance = the cloth length the wrinkle holds, lift from its height
};

/// The simulator that integrates the cloth (sim.backend, `--backend`).
enum class SimBackend {
  bullet,      ///< Bullet's classic soft body with clothloop's contact layer (docs/simulation.md)
  massspring,  ///< the paper's own mass-spring simulator (docs/massspring.md)
};

/// Who resolves cloth–table contact on the Bullet backend (sim.contact).
enum class TableContact {
  coulomb,  ///< clothloop's contact layer: exact Coulomb friction (docs/contact.md)
  bullet,   ///< Bullet's own rigid contact, for comparison (mass-spring refuses it)
};

/// How node speed is measured for settling (sim.settle_rule, docs/simulation.md "Settling").
enum class SettleRule {
  means,  ///< each node's mean position over the last window against its mean over the one before
  pairs,  ///< positions averaged over two steps, compared a window apart (the rule before issue 13)
};

/// How the mass-spring backend integrates (massspring.integrator).
enum class MassSpringIntegrator {
  implicit_euler,    ///< "implicit": backward Euler, one CG solve per step (Baraff and Witkin 1998)
  symplectic_euler,  ///< "explicit": symplectic Euler substeps under the stability bound
};

/// The name of a choice, as YAML and the command line write it.
std::string_view name_of(SensorNoise value);
std::string_view name_of(DepthSource value);
std::string_view name_of(PlannerMethod value);
std::string_view name_of(PullMode value);
std::string_view name_of(PullSizing value);
std::string_view name_of(SimBackend value);
std::string_view name_of(TableContact value);
std::string_view name_of(SettleRule value);
std::string_view name_of(MassSpringIntegrator value);

/// The choice called `name`; nothing if no value has that name. Defined for the enums above.
template <typename Choice>
std::optional<Choice> choice_named(std::string_view name);

/// The names for messages: "geometry, clustering, random or corner".
template <typename Choice>
std::string choice_names();

/// choice_named(name), or InputError "`where`: must be <names>, not '<name>'".
template <typename Choice>
Choice parse_choice(std::string_view name, const std::string& where);

/// The cloth: a rectangular grid of nodes in the table plane before it is dropped.
/// Its material is physical (fabric.h): `material` names a preset, the FabricMaterial keys
/// override it. The position-based keys below are Bullet's own link stiffnesses, an expert
/// escape hatch whose effect depends on mesh, timestep and solver iterations.
struct ClothParams {
  std::array<double, 2> size{0.5, 0.5};  ///< extent along x and y (m)
  std::array<int, 2> resolution{40, 40}; ///< nodes along x and y (≥ 2)
  double mass = 0.1;                     ///< total mass (kg)
  double thickness = 0.002;              ///< contact thickness (m): rest height on the table, layer gap
  std::string material = "cotton";       ///< preset (fabric_presets()) the fabric starts from
  FabricMaterial fabric;                 ///< the material both backends simulate
  double friction = 0.5;                 ///< cloth–cloth Coulomb μ (self-collision)
  bool self_collision = true;
  /// With self_collision: check every step continuously so the cloth never passes through
  /// itself (sim/src/crossing_guard.h); false leaves only the proximity passes (faster, but a
  /// crumple can end with intersecting triangles).
  bool crossing_guard = true;
  // Expert, Bullet only, resolution-dependent (docs/scenes.md):
  std::optional<double> stretch;         ///< structural link stiffness kLST in (0, 1]; unset: from fabric
  std::optional<double> shear;           ///< shear link kLST in [0, 1]; unset: from fabric
  /// kLST of Bullet's distance-2 links in [0, 1]; 0 = none. At 0.05 they add < 0.1 % of any
  /// preset's bending rigidity but let the position solver converge stretch over the cloth
  /// (docs/simulation.md "Material").
  double bend = 0.05;
  /// Absolute velocity damping rate (1/s): v decays as exp(−damping·t) on both backends. Not
  /// a material property (it slows sliding and falling alike); 0 = off.
  double damping = 0.0;
};

/// The table: a static box whose top face is the plane z = 0 (before tilting).
struct TableParams {
  std::array<double, 2> size{1.2, 1.2};  ///< top face extent (m)
  double friction = 0.8;                 ///< cloth–table Coulomb μ
  double tilt_deg = 0.0;                 ///< rotation about the world x axis (degrees)
};

/// Time stepping and solver options.
struct SimParams {
  SimBackend backend = SimBackend::bullet;
  TableContact contact = TableContact::coulomb;
  double timestep = 1.0 / 480.0;      ///< s (docs/simulation.md "Timestep")
  int solver_iterations = 15;         ///< Bullet position iterations per step
  double settle_speed = 0.005;        ///< m/s: settled when every node is slower than this...
  double settle_window = 0.1;         ///< ...for this long (s)
  /// How node speed is measured for settling: `means` lets contact jitter of any period up to
  /// the window cancel (docs/simulation.md "Settling").
  SettleRule settle_rule = SettleRule::means;
  double settle_max_time = 2.0;       ///< s: give up settling after this
  std::uint64_t seed = 1;
};

/// The single-arm gripper.
struct GripperParams {
  double radius = 0.02;        ///< m: nodes within this distance of the grasp point are held
  double speed = 0.5;          ///< m/s: speed of kinematic (drag) motions
  double force_duration = 0.5; ///< s: how long a `force` action pushes
  double lift_height = 0.05;   ///< m: how high a `drag` action lifts
};

/// The virtual depth camera above the table centre.
struct CameraParams {
  double distance = 1.0;        ///< m above the table top
  int width = 640;
  int height = 480;
  double fx = 525.0;
  double fy = 525.0;
  SensorNoise noise = SensorNoise::none;
  DepthSource depth_source = DepthSource::mesh;
};

/// Grasp-and-drop crumpling.
struct CrumpleParams {
  int drops = 3;                               ///< 1..20
  std::array<double, 2> lift_height{0.2, 0.4}; ///< m, uniform range
  double lateral = 0.1;  ///< m: the lifted node is carried over a random point at most this far from the table's centre
};

/// The flattening planner.
struct PlannerParams {
  PlannerMethod method = PlannerMethod::geometry;
  PullMode mode = PullMode::drag;              ///< how a pull is executed
  PullSizing pull_sizing = PullSizing::strength;  ///< how long and how strong a pull is
  double force_min = 0.5;                      ///< N
  double force_max = 3.0;                      ///< N
  /// Wrinkle strength (ridge height mm × length px, one unit for both methods:
  /// wrinkle_strength_mm_px, perception/perceive.h) that earns force_max; lower strengths scale
  /// linearly from force_min (paper §3.4: the magnitude grows with the wrinkle).
  double score_for_max = 2000.0;
  double pull_min = 0.04;                      ///< m: drag distance at force_min
  double pull_max = 0.24;                      ///< m: drag distance at force_max
  int max_iterations = 40;
  std::optional<double> halt_global_flatness;  ///< % normalised global flatness; none = off
  // `method: lookahead` only (docs/flattening.md "Look-ahead"):
  /// K: the top-K wrinkles by score whose geometry pulls are tried (1..10).
  int lookahead_candidates = 3;
  /// Drag distances tried per wrinkle, as factors of the distance the geometry heuristic plans
  /// for it (1 = the heuristic's own pull; each in (0, 4], 1..8 of them). Factors, not metres,
  /// so the candidates follow pull_sizing and the workspace rule, and the heuristic's own
  /// choice is always among them (with 1 listed).
  std::vector<double> lookahead_distances{0.5, 1.0, 2.0};
  /// Threads that simulate the candidates (1..64); each has its own simulator and renderer.
  /// Results do not depend on it (tested).
  int lookahead_threads = 2;
};

/// The paper's own simulator (`sim.backend: massspring`, docs/massspring.md): particles joined
/// by the springs of Provot (1995), each held in a band around its rest length, integrated by
/// implicit Euler (Baraff and Witkin 1998). Unused by the Bullet backend.
struct MassSpringParams {
  /// Spring constants (N/m per spring). Unset: derived from cloth.fabric (docs/massspring.md);
  /// set: the paper's per-spring constants, an expert escape hatch. 0 = no springs of that kind.
  std::optional<double> structural_stiffness;
  std::optional<double> shear_stiffness;
  std::optional<double> bending_stiffness;  ///< unset: no bending springs (fabric bending is used)
  /// The paper's "offset that limits the range of distances": after each step every spring is
  /// brought back into |l − l0| ≤ limit·l0 (Provot's inverse dynamics), per kind.
  double structural_limit = 0.1;
  double shear_limit = 0.3;
  double bending_limit = 1.0;           ///< 1: a fold may bring the two ends together
  int limit_iterations = 20;            ///< strain-limiting passes per step; 0 = no band
  /// Band-then-contact passes per step (1 = one contact pass, as the Bullet backend does).
  int contact_passes = 2;
  MassSpringIntegrator integrator = MassSpringIntegrator::implicit_euler;
  int substeps = 0;                     ///< explicit only; 0 = from the stability bound
  int cg_iterations = 200;              ///< implicit only: most conjugate-gradient iterations per step
  double cg_tolerance = 1e-4;           ///< implicit only: relative residual that ends the solve
};

struct Scene {
  ClothParams cloth;
  TableParams table;
  SimParams sim;
  MassSpringParams massspring;
  GripperParams gripper;
  CameraParams camera;
  CrumpleParams crumple;
  PlannerParams planner;
  std::string source = "<default scene>";  ///< file the scene came from, for messages
};

/// Parses scene YAML. `source` names the file in error messages. Unknown keys, wrong types
/// and out-of-range values throw InputError naming the file, line and key.
Scene parse_scene(const std::string& yaml_text, const std::string& source);

/// One change of a scene: `section.key` set to `value_yaml`, a YAML value as text ("0.05",
/// "[30, 30]", "slack"). An empty `key` sets the top-level entry `section` itself.
struct SceneOverride {
  std::string section, key, value_yaml;
};

/// Parses "SECTION.KEY=VALUE" (the command line's `--set`); InputError naming `option`.
SceneOverride parse_scene_override(const std::string& assignment, const std::string& option);

/// parse_scene of `yaml_text` with `overrides` written into it, in order: a bad key or value
/// gets the scene file's own message, under the source "<source> with overrides". The text
/// that was parsed goes to `merged_yaml` when given.
Scene parse_scene_with_overrides(const std::string& yaml_text, const std::string& source,
                                 const std::vector<SceneOverride>& overrides, std::string* merged_yaml = nullptr);

/// Reads a scene file (InputError if missing).
Scene load_scene(const std::filesystem::path& path);

/// The embedded default scene (scenes/default.yaml compiled in).
Scene default_scene();
const std::string& default_scene_yaml();

/// load_scene(path) if `path` is non-empty, else default_scene().
Scene scene_or_default(const std::filesystem::path& path);

}  // namespace clothloop
