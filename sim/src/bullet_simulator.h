// The Bullet backend: Bullet's classic position-based soft body (btSoftBody in a
// btSoftRigidDynamicsWorld) integrates the cloth; the table is a static Bullet box; contact
// with it is either clothloop's Coulomb contact layer (`sim.contact: coulomb`, default) or
// Bullet's own rigid contact (`sim.contact: bullet`). Self-collision always comes from the
// contact layer. Internal to sim/: nothing outside includes Bullet.
#pragma once

#include <memory>

#include "clothloop/sim/simulator.h"

namespace clothloop::sim_detail {

std::unique_ptr<ClothSimulator> make_bullet_simulator(const Scene& scene, const ClothState& initial);

class ContactLayer;
/// The contact layer of a Bullet simulator (measurements: its stage observer and statistics),
/// or null if `sim` is another backend.
ContactLayer* bullet_contact_layer(ClothSimulator& sim);

}  // namespace clothloop::sim_detail
