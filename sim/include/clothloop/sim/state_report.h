// What a cloth state looks like physically: does it pass through itself, how stretched is it,
// is it still moving. `clothloop inspect` prints it; episodes log it per iteration.
#pragma once

#include "clothloop/sim/cloth_state.h"

namespace clothloop {

/// The strain beyond which StateReport counts a link (relative): the bound a crumpled state
/// should keep (issue 11; measured in docs/simulation.md, "Crumpled states are free of
/// self-intersection").
inline constexpr double kReportedStrain = 0.10;

struct StateReport {
  int nodes = 0;
  int faces = 0;
  /// Pairs of triangles that share no vertex and intersect: 0 = no interpenetration.
  int intersecting_triangle_pairs = 0;
  /// Largest |l − l0| / l0 over the structural links (relative; grid states, else 0), and the
  /// signed value there (> 0 stretched, < 0 compressed).
  double max_strain = 0;
  double max_strain_signed = 0;
  /// The largest stretch (l − l0) / l0 and the largest compression (l0 − l) / l0 over the
  /// structural links, each 0 when no link is so strained; and how many links are stretched,
  /// and how many compressed, by more than kReportedStrain.
  double max_stretch = 0;
  double max_compression = 0;
  int stretched_links = 0;
  int compressed_links = 0;
  double max_speed = 0;   ///< largest node speed (m/s) of the stored velocities
  double mean_speed = 0;  ///< mean node speed (m/s)
};

/// Measures `state`. Deterministic.
StateReport inspect_state(const ClothState& state);

/// Area (m²) the cloth covers seen from above (world z): the union of its triangles projected
/// onto the xy plane, rasterised on a grid of `cell` metres by testing each cell centre.
/// Overlapping layers count once; a triangle hanging vertically covers (almost) nothing. For
/// the drape coefficient and crumple coverage (docs/simulation.md).
double projected_area(const ClothState& state, double cell = 0.001);

}  // namespace clothloop
