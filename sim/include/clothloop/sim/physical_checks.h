// The reference experiments of the simulator (docs/simulation.md, tests/sim): rest on the
// table, Coulomb friction on a tilted table, a fold, a corner drag, and speed. Any backend
// runs them; `clothloop compare` reports them side by side. Lengths in mm where named so.
#pragma once

#include <cmath>
#include <string>

#include "clothloop/core/scene.h"
#include "clothloop/sim/cloth_state.h"

namespace clothloop {

/// A flat cloth dropped from 5 cm settles on the table.
struct RestCheck {
  bool settled = false;
  double settle_time_s = 0;   ///< simulated
  double lowest_mm = 0;       ///< lowest node centre above the table
  double highest_mm = 0;      ///< highest node centre above the table
  double strain = 0;          ///< largest structural strain at rest (relative)
};

/// A flat cloth on a table tilted by 20°: with μ = 0.2 it slides for 0.6 s; with μ = 0.5 it
/// sticks for 2 s. No air damping, so the analytic law g (sin θ − μ cos θ) applies.
struct FrictionCheck {
  double expected_acceleration = 0;  ///< m/s², μ = 0.2
  double measured_acceleration = 0;  ///< m/s², from the centre's travel s = a t² / 2
  double relative_error = 0;         ///< |measured − expected| / expected
  double stick_travel_mm = 0;        ///< centre travel in 2 s with μ = 0.5 (analytic: 0)
};

/// How the two layers of a settled folded_cloth() lie on each other, away from the crease:
/// each upper-layer node against the lower-layer node of its row nearest to it in x.
struct FoldLayers {
  int upper_nodes = 0;       ///< upper-layer nodes away from the crease
  int compared_nodes = 0;    ///< of those, the ones with a lower node within one edge length in x
  int above = 0;             ///< compared nodes more than half a thickness above their lower node
  double min_gap = INFINITY; ///< smallest upper − lower height over the compared nodes (m)
  double max_gap = -INFINITY;///< largest (m)
};
FoldLayers measure_fold_layers(const ClothState& settled, double radius, double thickness);

/// Half the cloth folded over the other half (5 mm crease radius), settled.
struct FoldCheck {
  int intersecting_triangle_pairs = 0;  ///< of non-adjacent triangles (0 = no interpenetration)
  int compared_nodes = 0;               ///< upper-layer nodes away from the crease with a node below
  double upper_layer_above = 0;         ///< fraction of those above the lower layer
};

/// A corner grasped and dragged 10 cm along +x on the table, then settled.
struct DragCheck {
  double target_error_mm = 0;  ///< corner's distance from its target after settling
  double peak_strain = 0;      ///< largest structural strain during the move
  double final_strain = 0;     ///< after settling
};

struct PhysicalChecks {
  SimBackend backend = SimBackend::bullet;
  RestCheck rest;
  FrictionCheck friction;
  FoldCheck fold;
  DragCheck drag;
  double ms_per_step = 0;  ///< wall time per step of the scene's cloth after one grasp-and-drop
  double wall_s = 0;       ///< wall time of all the checks
};

/// The scene's flat cloth folded along x: the left half on the table, the right half turned
/// over a half circle of `radius` (m) onto it, 2·radius above. Arc length along x is kept, so
/// every link starts at its rest length.
ClothState folded_cloth(const Scene& scene, double radius);

/// Runs every check with the scene's cloth, table and solver settings on `scene.sim.backend`
/// (friction and tilt are set per check). Throws SimulationError if a check blows up.
PhysicalChecks run_physical_checks(const Scene& scene);

}  // namespace clothloop
