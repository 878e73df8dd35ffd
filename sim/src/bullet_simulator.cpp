#include "bullet_simulator.h"

#include <BulletSoftBody/btDefaultSoftBodySolver.h>
#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "air_drag.h"
#include "bending.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/table.h"
#include "cloth_links.h"
#include "contact_layer.h"
#include "shear.h"
#include "simulation_checks.h"

namespace clothloop::sim_detail {
namespace {

btVector3 to_bt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d from_bt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

/// Bullet's link solver moves a link's ends by the fraction kLST of its length error per
/// position iteration. A spring of constant k (N/m) stepped by backward Euler, which is XPBD's
/// compliance 1/k, removes the fraction f = w / (w + 1/(k dt²)) of it per step, w = 1/m_a + 1/m_b;
/// kLST = f. Real fabrics' membrane stiffness (10²–10⁴ N/m) against cloth-scale node masses
/// (tens of mg) gives f ≈ 0.95–1: the links act as the inextensibility constraints they
/// physically are at these loads (docs/simulation.md "Material").
double link_stiffness_for(double k, double node_mass, double dt) {
  if (k <= 0) return 0.0;
  const double w = 2 / node_mass, compliance = 1 / (k * dt * dt);
  return std::clamp(w / (w + compliance), 1e-6, 1.0);
}

class BulletClothSimulator final : public ClothSimulator {
 public:
  BulletClothSimulator(const Scene& scene, const ClothState& initial);
  ~BulletClothSimulator() override;

  void step() override;
  ClothState state() const override;
  void set_positions_velocities(const std::vector<Eigen::Vector3d>& positions,
                                const std::vector<Eigen::Vector3d>& velocities) override;
  double time() const override { return time_; }
  double timestep() const override { return dt_; }
  double max_speed() const override;
  void grasp(const std::vector<int>& nodes) override;
  void move_grasped(const Eigen::Vector3d& displacement) override { held_displacement_ += displacement; }
  void release() override;
  void apply_force(const std::vector<int>& nodes, const Eigen::Vector3d& force) override;
  ContactLayer& contact_layer() { return *contact_; }

 private:
  void build_world(const Scene& scene);
  void build_cloth(const Scene& scene, const ClothState& initial);
  void set_inverse_mass(int node, double inverse_mass);
  void advance_soft_body();

  bool bullet_contact_ = false;  // sim.contact: bullet (Bullet's own table contact)

  double dt_, time_ = 0.0, damping_factor_;
  ClothState topology_;  // faces, masses, rest spacing of the initial state
  std::vector<Link> links_;
  std::unique_ptr<ContactLayer> contact_;
  std::vector<int> held_;
  Eigen::Vector3d held_displacement_ = Eigen::Vector3d::Zero();
  // scratch
  std::vector<Eigen::Vector3d> x_, x_start_, v_;
  std::vector<Eigen::Vector3d> x_predicted_;  // before Bullet's link solve (ParticleView::x_predicted)
  std::vector<double> inverse_mass_;
  std::vector<char> exempt_;  // nodes released from self-collision this step
  std::unique_ptr<ImplicitBending> bending_;
  std::unique_ptr<ImplicitShear> shear_;
  std::vector<Eigen::Vector3d> external_;  // N per node, for the next step (apply_force)
  double air_drag_;

  std::unique_ptr<btSoftBodyRigidBodyCollisionConfiguration> collision_config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btDefaultSoftBodySolver> soft_solver_;
  std::unique_ptr<btSoftRigidDynamicsWorld> world_;
  std::unique_ptr<btBoxShape> table_shape_;
  std::unique_ptr<btRigidBody> table_;
  std::unique_ptr<btSoftBody> cloth_;
};

BulletClothSimulator::BulletClothSimulator(const Scene& scene, const ClothState& initial)
    : dt_(scene.sim.timestep),
      // Bullet damps by v ← (1 − kDP)·Δx/dt each step; pick kDP so v decays as exp(−damping·t).
      damping_factor_(std::exp(-scene.cloth.damping * scene.sim.timestep)),
      topology_(initial),
      air_drag_(scene.cloth.fabric.air_drag) {
  build_world(scene);
  build_cloth(scene, initial);
}

BulletClothSimulator::~BulletClothSimulator() {
  if (cloth_) world_->removeSoftBody(cloth_.get());
  if (table_) world_->removeRigidBody(table_.get());
}

void BulletClothSimulator::build_world(const Scene& scene) {
  // Bullet's default pools hold 4,096 contact manifolds and collision algorithms (7.6 MB) for
  // worlds of many bodies; this one has a cloth and a table, and only `sim.contact: bullet`
  // lets the world find contacts at all. A pool that runs out falls back to the heap.
  btDefaultCollisionConstructionInfo pools;
  pools.m_defaultMaxPersistentManifoldPoolSize = 16;
  pools.m_defaultMaxCollisionAlgorithmPoolSize = 16;
  collision_config_ = std::make_unique<btSoftBodyRigidBodyCollisionConfiguration>(pools);
  dispatcher_ = std::make_unique<btCollisionDispatcher>(collision_config_.get());
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  solver_ = std::make_unique<btSequentialImpulseConstraintSolver>();
  soft_solver_ = std::make_unique<btDefaultSoftBodySolver>();
  world_ = std::make_unique<btSoftRigidDynamicsWorld>(dispatcher_.get(), broadphase_.get(), solver_.get(),
                                                      collision_config_.get(), soft_solver_.get());
  const btVector3 gravity(0, 0, -kGravity);
  world_->setGravity(gravity);
  btSoftBodyWorldInfo& info = world_->getWorldInfo();
  info.m_gravity = gravity;
  info.m_dispatcher = dispatcher_.get();
  info.m_broadphase = broadphase_.get();
  info.m_sparsesdf.Initialize();

  // The table: a static box whose top face is the plane z = 0 of the table frame.
  const Table table(scene.table);
  table_shape_ = std::make_unique<btBoxShape>(btVector3(table.half_size[0], table.half_size[1], table.depth / 2));
  table_shape_->setMargin(0);
  const Eigen::Matrix3d& R = table.X_WT.linear();
  const Eigen::Vector3d centre_W = table.X_WT * Eigen::Vector3d(0, 0, -table.depth / 2);  // the box's centre
  btTransform pose;
  pose.setBasis(btMatrix3x3(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)));
  pose.setOrigin(btVector3(centre_W.x(), centre_W.y(), centre_W.z()));
  btRigidBody::btRigidBodyConstructionInfo info_table(0, nullptr, table_shape_.get());
  info_table.m_startWorldTransform = pose;
  table_ = std::make_unique<btRigidBody>(info_table);
  table_->setFriction(table.friction);
  world_->addRigidBody(table_.get());
}

void BulletClothSimulator::build_cloth(const Scene& scene, const ClothState& initial) {
  const size_t n = initial.size();
  links_ = cloth_links(initial);
  std::vector<btVector3> x(n);
  std::vector<btScalar> mass(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = to_bt(initial.mesh.positions[i]);
    mass[i] = initial.masses[i];
  }
  cloth_ = std::make_unique<btSoftBody>(&world_->getWorldInfo(), int(n), x.data(), mass.data());
  const FabricMaterial& fabric = scene.cloth.fabric;
  double node_mass = 0;  // the state's mean node mass: what Bullet's links act between
  for (double m : initial.masses) node_mass += m / double(n);
  auto stiffness = [&](LinkKind kind) {
    return link_stiffness_for(membrane_spring_constant(kind, fabric), node_mass, dt_);
  };
  btSoftBody::Material* structural = cloth_->m_materials[0];
  structural->m_kLST = scene.cloth.stretch.value_or(stiffness(LinkKind::kStructural));
  // Shear is the fabric's S as an implicit force (shear.h), not Bullet's position-based links,
  // which kept every cell a rigid square; the expert `cloth.shear` (a kLST) brings those back.
  btSoftBody::Material* shear = cloth_->appendMaterial();
  shear->m_kLST = scene.cloth.shear.value_or(0.0);
  btSoftBody::Material* bending = cloth_->appendMaterial();
  bending->m_kLST = scene.cloth.bend;
  for (const Link& link : links_) {
    btSoftBody::Material* material =
        link.kind == LinkKind::kStructural ? structural : link.kind == LinkKind::kShear ? shear : bending;
    if (material->m_kLST <= 0) continue;  // a zero stiffness means no such links
    cloth_->appendLink(link.a, link.b, material, false);
    btSoftBody::Link& added = cloth_->m_links[cloth_->m_links.size() - 1];
    // Rest lengths come from the flat cloth, not from the (possibly crumpled) initial shape.
    added.m_rl = link.rest_length;
    added.m_c1 = link.rest_length * link.rest_length;
  }
  for (const auto& f : initial.mesh.faces) cloth_->appendFace(f[0], f[1], f[2]);
  // Bullet would recompute every rest length from the current shape on its next step
  // (updateConstants → resetLinkRestLengths); set the other constants here and clear the flag.
  cloth_->updateLinkConstants();
  cloth_->updateArea();
  cloth_->m_bUpdateRtCst = false;

  btSoftBody::Config& cfg = cloth_->m_cfg;
  cfg.piterations = scene.sim.solver_iterations;
  cfg.kDP = 1 - damping_factor_;
  cfg.kKHR = 1.0;
  cfg.kDF = 1.0;  // Bullet's friction = kDF × table friction (used with sim.contact: bullet)
  bullet_contact_ = scene.sim.contact == TableContact::bullet;
  cfg.collisions = bullet_contact_ ? btSoftBody::fCollision::SDF_RS : 0;
  cloth_->getCollisionShape()->setMargin(scene.cloth.thickness / 2);
  world_->addSoftBody(cloth_.get());

  for (size_t i = 0; i < n; ++i) cloth_->m_nodes[int(i)].m_v = to_bt(initial.velocities[i]);

  contact_ = make_contact_layer(scene, initial, links_, !bullet_contact_);
  bending_ = std::make_unique<ImplicitBending>(bending_matrix_of(initial),
                                               initial.masses, fabric.bending_rigidity,
                                               fabric.internal_damping, dt_);
  shear_ = std::make_unique<ImplicitShear>(links_, initial.masses,
                                           scene.cloth.shear ? 0.0 : membrane_spring_constant(LinkKind::kShear, fabric),
                                           fabric.internal_damping, dt_);
  external_.assign(n, Eigen::Vector3d::Zero());

  x_.resize(n);
  x_start_.resize(n);
  x_predicted_.resize(n);
  v_ = initial.velocities;
  inverse_mass_.resize(n);
  for (size_t i = 0; i < n; ++i) inverse_mass_[i] = initial.masses[i] > 0 ? 1 / initial.masses[i] : 0;
}

void BulletClothSimulator::step() {
  btAlignedObjectArray<btSoftBody::Node>& nodes = cloth_->m_nodes;
  const int n = nodes.size();
  for (int i = 0; i < n; ++i) x_start_[size_t(i)] = from_bt(nodes[i].m_x);
  // Held nodes are kinematic (inverse mass 0): Bullet moves them by v·dt and nothing else.
  const btVector3 held_velocity = to_bt(held_displacement_ / dt_);
  for (int i : held_) nodes[i].m_v = held_velocity;
  // What Bullet's soft body lacks acts on the velocities: air drag, the fabric's shear and
  // bending (implicit, shear.h and bending.h) and applied forces; Bullet then adds gravity,
  // moves the nodes and solves the structural links. Order: the damping solves on the velocity
  // the step starts with (zero at rest, so they leave a rest state alone), then the applied
  // forces, then the elastic solves, as on the mass-spring backend, where applied forces are
  // part of the implicit solve. Applied after the elastic solves (Bullet's addForce, before),
  // a force on a few nodes would balance the solves' smoothed response M (M + dt² S L)⁻¹ f at
  // rest instead of the force f itself; applied before the damping, the damping took part of
  // it. Shear last: its prediction y = x + dt v then includes the bending's velocity, which it
  // passes on where that keeps the diagonals' lengths and resists where it would stretch them.
  // The other order (the bending's matrix smoothing the shear's velocity) converged worse with
  // the mesh: drape DC 0.759 / 0.656 / 0.621 at 20² / 30² / 40² against 0.781 / 0.720 / 0.702.
  for (int i = 0; i < n; ++i) v_[size_t(i)] = from_bt(nodes[i].m_v);
  apply_air_drag(x_start_, topology_.mesh.faces, inverse_mass_, air_drag_, dt_, v_);
  shear_->damp(x_start_, v_, inverse_mass_);
  bending_->damp(v_, inverse_mass_);
  for (int i = 0; i < n; ++i) {
    v_[size_t(i)] += dt_ * inverse_mass_[size_t(i)] * external_[size_t(i)];
    external_[size_t(i)].setZero();
  }
  bending_->push(x_start_, v_, inverse_mass_);
  shear_->push(x_start_, v_, inverse_mass_);
  for (int i = 0; i < n; ++i) nodes[i].m_v = to_bt(v_[size_t(i)]);

  advance_soft_body();

  for (int i = 0; i < n; ++i) {
    x_[size_t(i)] = from_bt(nodes[i].m_x);
    v_[size_t(i)] = from_bt(nodes[i].m_v);
  }
  const ContactParams& contact = contact_->params();  // blown up or fallen: stop before the contact layer
  check_before_contact(x_, x_start_,
                       {links_, inverse_mass_, contact.table_to_world.col(2), contact.table_thickness, dt_},
                       time_ + dt_);
  mark_overstretched(x_, links_, kSelfCollisionReleaseStretch, exempt_);
  contact_->apply({x_, x_start_, v_, inverse_mass_, &exempt_, bullet_contact_ ? nullptr : &x_predicted_}, dt_,
                  damping_factor_);
  for (int i : held_) x_[size_t(i)] = x_start_[size_t(i)] + held_displacement_;  // exactly where put
  for (int i = 0; i < n; ++i) {
    nodes[i].m_x = to_bt(x_[size_t(i)]);
    nodes[i].m_v = to_bt(v_[size_t(i)]);
  }
  held_displacement_.setZero();
  time_ += dt_;
  check_finite(x_, time_);
  check_strain(x_, links_, time_);
}

// Bullet's soft-body step: gravity, the prediction x + dt v, then its position solve of the
// links (btSoftBody::solveConstraints). With Bullet's own table contact that is the world's
// step. Without it the world holds nothing else to step (the contact layer does the table),
// and its step would add only collision detection that finds nothing, node and face trees,
// bounds and normals nobody reads (about 6 % of a step's profile): so the soft body's own two
// stages are run as btSoftRigidDynamicsWorld runs them, predictMotion's arithmetic repeated to
// the bit (the world hands Bullet the step as a float, so Bullet's dt is float(dt)).
void BulletClothSimulator::advance_soft_body() {
  if (bullet_contact_) {
    world_->stepSimulation(dt_, 0, dt_);
    return;
  }
  btSoftBody& body = *cloth_;
  if (body.m_bUpdateRtCst)  // would reset every rest length to the current shape (build_cloth)
    throw std::logic_error("Bullet cloth: link constants flagged for a reset");
  const btScalar dt = btScalar(float(dt_)) * body.m_cfg.timescale;
  body.m_sst.sdt = dt;
  body.m_sst.isdt = 1 / dt;
  body.m_sst.velmrg = dt * 3;
  body.m_sst.radmrg = body.getCollisionShape()->getMargin();
  body.m_sst.updmrg = body.m_sst.radmrg * btScalar(0.25);
  const btVector3 gravity_dv = body.getWorldInfo()->m_gravity * dt;
  const btScalar max_dv = body.getWorldInfo()->m_maxDisplacement / dt;
  btAlignedObjectArray<btSoftBody::Node>& nodes = body.m_nodes;
  for (int i = 0; i < nodes.size(); ++i) {
    btSoftBody::Node& node = nodes[i];
    if (node.m_im > 0) node.m_v += gravity_dv;
    node.m_q = node.m_x;
    btVector3 dv = node.m_f * node.m_im * dt;  // Bullet's applied forces (none are given it)
    for (int c = 0; c < 3; ++c) dv[c] = std::clamp(dv[c], -max_dv, max_dv);
    node.m_v += dv;
    node.m_x += node.m_v * dt;
    node.m_f = btVector3(0, 0, 0);
    x_predicted_[size_t(i)] = from_bt(node.m_x);
  }
  body.solveConstraints();  // no contacts to solve: only collision detection would make them
}

double BulletClothSimulator::max_speed() const {
  double speed2 = 0;
  for (const auto& v : v_) speed2 = std::max(speed2, v.squaredNorm());
  return std::sqrt(speed2);
}

ClothState BulletClothSimulator::state() const {
  ClothState s = topology_;
  const btAlignedObjectArray<btSoftBody::Node>& nodes = cloth_->m_nodes;
  for (int i = 0; i < nodes.size(); ++i) {
    s.mesh.positions[size_t(i)] = from_bt(nodes[i].m_x);
    s.velocities[size_t(i)] = from_bt(nodes[i].m_v);
  }
  return s;
}

void BulletClothSimulator::set_positions_velocities(const std::vector<Eigen::Vector3d>& positions,
                                                    const std::vector<Eigen::Vector3d>& velocities) {
  btAlignedObjectArray<btSoftBody::Node>& nodes = cloth_->m_nodes;
  if (positions.size() != size_t(nodes.size()) || velocities.size() != positions.size())
    throw std::invalid_argument("set_positions_velocities: node count differs from the cloth's");
  for (int i = 0; i < nodes.size(); ++i) {
    nodes[i].m_x = nodes[i].m_q = to_bt(positions[size_t(i)]);
    nodes[i].m_v = to_bt(velocities[size_t(i)]);
  }
  v_ = velocities;
  contact_->positions_replaced();
}

void BulletClothSimulator::set_inverse_mass(int node, double inverse_mass) {
  cloth_->m_nodes[node].m_im = inverse_mass;
  inverse_mass_[size_t(node)] = inverse_mass;
}

void BulletClothSimulator::grasp(const std::vector<int>& nodes) {
  release();
  held_ = nodes;
  // Not btSoftBody::setMass: it flags Bullet to reset every rest length to the current shape.
  for (int i : held_) set_inverse_mass(i, 0);
  cloth_->updateLinkConstants();
}

void BulletClothSimulator::release() {
  if (held_.empty()) return;
  for (int i : held_) {
    const double m = topology_.masses[size_t(i)];
    set_inverse_mass(i, m > 0 ? 1 / m : 0);
  }
  held_.clear();
  held_displacement_.setZero();
  cloth_->updateLinkConstants();
}

void BulletClothSimulator::apply_force(const std::vector<int>& nodes, const Eigen::Vector3d& force) {
  if (nodes.empty()) return;
  const Eigen::Vector3d share = force / double(nodes.size());
  for (int i : nodes) external_.at(size_t(i)) += share;  // held nodes ignore it: they are kinematic
}

}  // namespace

std::unique_ptr<ClothSimulator> make_bullet_simulator(const Scene& scene, const ClothState& initial) {
  return std::make_unique<BulletClothSimulator>(scene, initial);
}

ContactLayer* bullet_contact_layer(ClothSimulator& sim) {
  auto* bullet = dynamic_cast<BulletClothSimulator*>(&sim);
  return bullet ? &bullet->contact_layer() : nullptr;
}

}  // namespace clothloop::sim_detail
