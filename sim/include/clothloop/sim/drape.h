// The drape test of fabric (Cusick's drape tester: a 30 cm disc on an 18 cm pedestal, squared
// to fit the box table) on the simulator (docs/simulation.md "Drape and timestep convergence").
#pragma once

#include "clothloop/core/scene.h"
#include "clothloop/sim/cloth_state.h"

namespace clothloop {

/// A square cloth of the scene's fabric and areal density (cloth.mass over cloth.size),
/// centred flat 1 mm above a square table, settled with the scene's contact settings.
/// As in the tester (BS 5058, ISO 9073-9), the part over the table is clamped (its nodes held
/// where they start), so the flaps hang from the table's edge: unclamped, a stiff fabric's
/// flaps lift the cloth off the top until it rests on the frictionless rim, and it slides off
/// (denim at 30², once the bending held at the rim; docs/simulation.md "Drape").
struct DrapeSetup {
  int nodes = 30;                ///< nodes along each side
  double cloth_side = 0.3;       ///< m
  double table_side = 0.18;      ///< m
  double settle_max_time = 5.0;  ///< s
  bool clamp = true;             ///< hold the nodes over the table
};

struct DrapeResult {
  bool settled = false;
  double settle_time = 0;   ///< s simulated
  /// DC = (projected area − table area) / (cloth area − table area): 1 for a cloth that
  /// stays flat, 0 for one that hangs straight down from the table's edge.
  double coefficient = 0;
  double max_strain = 0;    ///< largest structural strain at rest
  ClothState state;         ///< the settled drape
};

/// Runs the test on `scene.sim.backend` with the scene's fabric, timestep and solver settings.
DrapeResult run_drape(const Scene& scene, const DrapeSetup& setup);

}  // namespace clothloop
