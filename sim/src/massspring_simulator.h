// The paper's own simulator (§3.1.1–3.1.2, `sim.backend: massspring`): particles joined by the
// structural, shear and bending springs of Provot (1995), each kept within a band around its
// rest length by Provot's inverse-dynamics strain limiting, integrated by implicit Euler with a
// conjugate-gradient solve (Baraff and Witkin 1998). Table friction and self-collision come from
// the contact layer shared with the Bullet backend. Internal to sim/ (docs/massspring.md).
#pragma once

#include <memory>

#include "clothloop/sim/simulator.h"

namespace clothloop::sim_detail {

/// What the backend did so far, for tests and measurements.
struct MassSpringStats {
  long steps = 0;
  int substeps = 1;                     ///< explicit integrator: substeps per step
  long total_cg_iterations = 0;         ///< implicit integrator: summed over all steps
  int last_cg_iterations = 0;           ///< of the last step
  double last_relative_residual = 0.0;  ///< preconditioned residual / right-hand side, last step
};

/// Throws InputError for settings this backend cannot honour (sim.contact: bullet).
std::unique_ptr<ClothSimulator> make_massspring_simulator(const Scene& scene, const ClothState& initial);

/// The statistics of a massspring simulator; null for other backends.
const MassSpringStats* massspring_stats(const ClothSimulator& sim);

}  // namespace clothloop::sim_detail
