// The paper's mass-spring cloth (§3.1.1): Newton's laws for particles joined by Provot's (1995)
// structural, shear and bending springs, each restricted to a band around its rest length,
// under gravity, with the table's static and sliding friction after Bridson, Fedkiw and
// Anderson (2002). docs/massspring.md explains the choices and gives the measurements.
//
// One step (dt = sim.timestep):
//  1. implicit Euler (Baraff and Witkin 1998, §4–5): solve (M − dt² ∂f/∂x) Δv = dt (f + dt ∂f/∂x v)
//     by conjugate gradients, held nodes filtered out; then v ← e^(−damping·dt) (v + Δv) and
//     x ← x + dt v, so v = Δx/dt holds for every node;
//  2. Provot's inverse dynamics: every spring outside its band is brought back to it by moving
//     its ends (held ends stay), Gauss–Seidel passes; velocities follow the corrected positions;
//  3. the shared contact layer (contact_layer.h): table contact with Coulomb friction and
//     self-collision, set up exactly as the Bullet backend sets it up.
//  Steps 2 and 3 alternate `massspring.contact_passes` times (default 2), ending with contact.
#include "massspring_simulator.h"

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
#include "simulation_checks.h"

namespace clothloop::sim_detail {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

const Vector3d kGravity_W = gravity_W();

/// A link of the cloth with its spring constant and the band its length must stay in.
struct Spring {
  int a = 0, b = 0;
  double rest = 0;                // m
  double stiffness = 0;           // N/m
  double shortest = 0, longest = 0;  // m: Provot's band (1 ∓ limit)·rest
};

/// Spring constants from the fabric (cloth_links.h), unless massspring.* sets them; bending
/// springs only when massspring.bending_stiffness asks for them (the fabric bends by bending.h).
std::vector<Spring> make_springs(const std::vector<Link>& links, const MassSpringParams& p,
                                 const FabricMaterial& fabric) {
  std::vector<Spring> springs;
  for (const Link& link : links) {
    const double k = link.kind == LinkKind::kStructural
                         ? p.structural_stiffness.value_or(membrane_spring_constant(link.kind, fabric))
                     : link.kind == LinkKind::kShear
                         ? p.shear_stiffness.value_or(membrane_spring_constant(link.kind, fabric))
                         : p.bending_stiffness.value_or(0.0);
    const double limit = link.kind == LinkKind::kStructural ? p.structural_limit
                         : link.kind == LinkKind::kShear    ? p.shear_limit
                                                            : p.bending_limit;
    if (k <= 0) continue;  // a zero stiffness means no springs of that kind (as with Bullet)
    springs.push_back({link.a, link.b, link.rest_length, k, link.rest_length * (1 - limit),
                       link.rest_length * (1 + limit)});
  }
  return springs;
}

/// A spring's stiffness block K_s = along·d̂d̂ᵀ + across·I (see compute_stiffness_blocks).
struct SpringStiffness {
  Vector3d direction;  // d̂
  double along = 0, across = 0;
  Vector3d times(const Vector3d& y) const { return along * direction.dot(y) * direction + across * y; }
  Matrix3d matrix() const { return along * direction * direction.transpose() + across * Matrix3d::Identity(); }
};

double dot(const std::vector<Vector3d>& u, const std::vector<Vector3d>& v) {
  double sum = 0;
  for (size_t i = 0; i < u.size(); ++i) sum += u[i].dot(v[i]);
  return sum;
}

class MassSpringSimulator final : public ClothSimulator {
 public:
  MassSpringSimulator(const Scene& scene, const ClothState& initial);

  void step() override;
  ClothState state() const override;
  void set_positions_velocities(const std::vector<Vector3d>& positions,
                                const std::vector<Vector3d>& velocities) override;
  double time() const override { return time_; }
  double timestep() const override { return dt_; }
  double max_speed() const override;
  void grasp(const std::vector<int>& nodes) override;
  void move_grasped(const Vector3d& displacement) override { held_displacement_ += displacement; }
  void release() override;
  void apply_force(const std::vector<int>& nodes, const Vector3d& force) override;

  const MassSpringStats& stats() const { return stats_; }

 private:
  void add_forces(const std::vector<Vector3d>& x, std::vector<Vector3d>& f) const;
  void integrate_implicit();
  void integrate_explicit();
  void compute_stiffness_blocks();
  void apply_stiffness(const std::vector<Vector3d>& y, std::vector<Vector3d>& out) const;
  void apply_system(const std::vector<Vector3d>& y, std::vector<Vector3d>& out) const;
  void solve_velocity_change();
  void limit_strain();
  void enforce_band();
  void place_held_nodes();
  int stable_substeps() const;
  /// Held by the gripper or pinned (massless): kinematic, out of the solve and the band.
  bool held(size_t i) const { return inverse_mass_[i] == 0; }
  double free_inverse_mass(size_t i) const { return mass_[i] > 0 ? 1 / mass_[i] : 0.0; }
  /// The velocity of a kinematic node this step: the gripper's, or zero for a pinned node.
  Vector3d kinematic_velocity(size_t i) const { return gripped_[i] ? Vector3d(held_displacement_ / dt_) : Vector3d::Zero(); }

  MassSpringParams params_;
  double dt_, time_ = 0.0, damping_factor_, damping_rate_;
  // The fabric's bending (bending.h): force −G Q x, Rayleigh damping −β K v on every stiffness.
  Eigen::SparseMatrix<double> bending_;
  Eigen::VectorXd bending_diagonal_;  // Q_ii, for the preconditioner
  double rigidity_, rayleigh_beta_, air_drag_;
  /// dt² + dt β: the weight of K in the implicit system M + (dt² + dt β) K.
  double stiffness_weight() const { return dt_ * dt_ + dt_ * rayleigh_beta_; }
  ClothState topology_;  // faces, masses, rest spacing, explicit constraints of the initial state
  std::vector<Link> links_;
  std::vector<Spring> springs_;
  std::unique_ptr<ContactLayer> contact_;
  std::vector<int> held_;
  Vector3d held_displacement_ = Vector3d::Zero();
  std::vector<Vector3d> x_, v_, external_;
  std::vector<double> mass_, inverse_mass_;
  std::vector<char> gripped_;  // 1 = held by the gripper this step
  bool explicit_ = false;
  int substeps_ = 1;
  MassSpringStats stats_;
  // scratch reused across steps
  std::vector<Vector3d> x_start_, x_predicted_, force_, rhs_, dv_, r_, z_, p_, q_;
  std::vector<SpringStiffness> stiffness_;
  std::vector<Matrix3d> preconditioner_;
  std::vector<int> band_moved_;  // per node: the last band pass that moved it
  mutable std::vector<Vector3d> bending_scratch_;
  std::vector<char> exempt_;
};

MassSpringSimulator::MassSpringSimulator(const Scene& scene, const ClothState& initial)
    : params_(scene.massspring),
      dt_(scene.sim.timestep),
      damping_factor_(std::exp(-scene.cloth.damping * scene.sim.timestep)),
      damping_rate_(scene.cloth.damping),
      bending_(bending_matrix_of(initial)),
      bending_diagonal_(bending_.diagonal()),
      rigidity_(scene.cloth.fabric.bending_rigidity),
      rayleigh_beta_(scene.cloth.fabric.internal_damping),
      air_drag_(scene.cloth.fabric.air_drag),
      topology_(initial),
      links_(cloth_links(initial)),
      springs_(make_springs(links_, scene.massspring, scene.cloth.fabric)),
      x_(initial.mesh.positions),
      v_(initial.velocities),
      mass_(initial.masses) {
  const size_t n = initial.size();
  if (v_.size() != n || mass_.size() != n)
    throw InputError("the initial cloth state has " + std::to_string(n) + " nodes but " +
                     std::to_string(v_.size()) + " velocities and " + std::to_string(mass_.size()) + " masses");
  inverse_mass_.resize(n);
  gripped_.assign(n, 0);
  // A node without mass is pinned where it is (inverse mass 0), as in the Bullet backend.
  for (size_t i = 0; i < n; ++i) inverse_mass_[i] = free_inverse_mass(i);
  external_.assign(n, Vector3d::Zero());
  dv_.assign(n, Vector3d::Zero());

  // At the table's edge the band alone cannot hold a hanging part (it pulls the node at the
  // edge into the table box, the box pushes it out sideways and its friction keeps it there):
  // the contact layer alternates link projections with the table there, as for Bullet.
  contact_ = make_contact_layer(scene, initial, links_, true);
  explicit_ = params_.integrator == MassSpringIntegrator::symplectic_euler;
  substeps_ = explicit_ ? (params_.substeps > 0 ? params_.substeps : stable_substeps()) : 1;
  stats_.substeps = substeps_;
}

// ---------------------------------------------------------------------------------------------
// Forces and their derivatives

/// Gravity, the external (gripper) forces of this step and the spring forces
/// f_a = −k (|d| − l0) d/|d| with d = x_a − x_b (Hooke's law along the spring; f_b = −f_a).
void MassSpringSimulator::add_forces(const std::vector<Vector3d>& x, std::vector<Vector3d>& f) const {
  const size_t n = x.size();
  f.resize(n);
  for (size_t i = 0; i < n; ++i) f[i] = mass_[i] * kGravity_W + external_[i];
  for (const Spring& s : springs_) {
    const Vector3d d = x[size_t(s.a)] - x[size_t(s.b)];
    const double length = d.norm();
    if (length < 1e-12) continue;  // no direction: both ends on one point
    const Vector3d t = (s.stiffness * (length - s.rest) / length) * d;
    f[size_t(s.a)] -= t;
    f[size_t(s.b)] += t;
  }
  if (rigidity_ > 0) {
    multiply(bending_, x, bending_scratch_);
    for (size_t i = 0; i < n; ++i) f[i] -= rigidity_ * bending_scratch_[i];
  }
}

/// K_s = −∂f_a/∂x_a of every spring at the start of the step:
/// k (d̂d̂ᵀ + max(0, 1 − l0/|d|)(I − d̂d̂ᵀ)). The transverse term of a compressed spring is
/// negative and would make the system indefinite; dropping it (Choi and Ko 2002) keeps
/// M − dt² ∂f/∂x symmetric positive definite, so conjugate gradients apply. Stored as
/// K_s = along·d̂d̂ᵀ + across·I (4 numbers instead of 9).
void MassSpringSimulator::compute_stiffness_blocks() {
  stiffness_.resize(springs_.size());
  for (size_t k = 0; k < springs_.size(); ++k) {
    const Spring& s = springs_[k];
    const Vector3d d = x_[size_t(s.a)] - x_[size_t(s.b)];
    const double length = d.norm();
    SpringStiffness& K = stiffness_[k];
    if (length < 1e-12) {
      K = {Vector3d::Zero(), 0.0, 0.0};
      continue;
    }
    const double across = s.stiffness * std::max(0.0, 1 - s.rest / length);
    K = {d / length, s.stiffness - across, across};
  }
}

/// out = K y, K the assembled stiffness: out_a += K_s (y_a − y_b), out_b −= K_s (y_a − y_b)
/// for the springs, plus G Q y for bending.
void MassSpringSimulator::apply_stiffness(const std::vector<Vector3d>& y, std::vector<Vector3d>& out) const {
  if (rigidity_ > 0) {
    multiply(bending_, y, out);
    for (auto& o : out) o *= rigidity_;
  } else {
    out.assign(y.size(), Vector3d::Zero());
  }
  for (size_t k = 0; k < springs_.size(); ++k) {
    const Spring& s = springs_[k];
    const Vector3d t = stiffness_[k].times(y[size_t(s.a)] - y[size_t(s.b)]);
    out[size_t(s.a)] += t;
    out[size_t(s.b)] -= t;
  }
}

/// out = A y with A = M + (dt² + dt β) K, rows of held nodes zeroed (Baraff and Witkin's filter).
void MassSpringSimulator::apply_system(const std::vector<Vector3d>& y, std::vector<Vector3d>& out) const {
  apply_stiffness(y, out);
  const double w = stiffness_weight();
  for (size_t i = 0; i < y.size(); ++i) out[i] = held(i) ? Vector3d::Zero() : Vector3d(mass_[i] * y[i] + w * out[i]);
}

// ---------------------------------------------------------------------------------------------
// Integrators

/// Preconditioned conjugate gradients on A Δv = b for the free nodes; the held nodes' Δv is
/// prescribed (their kinematic velocity) and enters through the initial residual, as in
/// Baraff and Witkin's modified PCG (§5.3). Block-Jacobi preconditioner (3×3 diagonal blocks).
void MassSpringSimulator::solve_velocity_change() {
  const size_t n = x_.size();
  preconditioner_.assign(n, Matrix3d::Zero());
  for (size_t k = 0; k < springs_.size(); ++k) {
    const Matrix3d block = stiffness_[k].matrix();
    preconditioner_[size_t(springs_[k].a)] += block;
    preconditioner_[size_t(springs_[k].b)] += block;
  }
  for (size_t i = 0; i < n; ++i) preconditioner_[i] += rigidity_ * bending_diagonal_[i] * Matrix3d::Identity();
  const double w = stiffness_weight();
  for (size_t i = 0; i < n; ++i)
    if (!held(i)) preconditioner_[i] = (mass_[i] * Matrix3d::Identity() + w * preconditioner_[i]).inverse();
  auto precondition = [&](const std::vector<Vector3d>& in, std::vector<Vector3d>& out) {
    out.resize(n);
    for (size_t i = 0; i < n; ++i) out[i] = held(i) ? Vector3d::Zero() : Vector3d(preconditioner_[i] * in[i]);
  };

  apply_system(dv_, q_);
  r_.resize(n);
  for (size_t i = 0; i < n; ++i) r_[i] = held(i) ? Vector3d::Zero() : Vector3d(rhs_[i] - q_[i]);
  for (size_t i = 0; i < n; ++i)
    if (held(i)) rhs_[i].setZero();
  precondition(rhs_, z_);
  const double goal = params_.cg_tolerance * params_.cg_tolerance * dot(rhs_, z_);
  precondition(r_, z_);
  p_ = z_;
  double rz = dot(r_, z_);
  int iteration = 0;
  while (iteration < params_.cg_iterations && rz > goal) {
    apply_system(p_, q_);
    const double pq = dot(p_, q_);
    if (!(pq > 0)) break;  // converged to round-off
    const double alpha = rz / pq;
    for (size_t i = 0; i < n; ++i) {
      dv_[i] += alpha * p_[i];
      r_[i] -= alpha * q_[i];
    }
    precondition(r_, z_);
    const double rz_next = dot(r_, z_);
    const double beta = rz_next / rz;
    rz = rz_next;
    for (size_t i = 0; i < n; ++i) p_[i] = z_[i] + beta * p_[i];
    ++iteration;
  }
  stats_.last_cg_iterations = iteration;
  stats_.last_relative_residual = goal > 0 ? std::sqrt(rz / goal) * params_.cg_tolerance : 0.0;
  stats_.total_cg_iterations += iteration;
}

/// Implicit (backward) Euler, linearised once per step (Baraff and Witkin 1998, eq. 15) with
/// Rayleigh damping C = β K: (M + (dt² + dt β) K) Δv = dt f − (dt² + dt β) K v, ∂f/∂x = −K
/// (springs and bending). Unconditionally
/// stable at the scene's 1/240 s however stiff the springs, and x ← x + dt v, the same
/// update the contact layer assumes (it recomputes v as Δx/dt).
void MassSpringSimulator::integrate_implicit() {
  const size_t n = x_.size();
  add_forces(x_, force_);
  compute_stiffness_blocks();
  apply_stiffness(v_, rhs_);  // K v
  const double w = stiffness_weight();
  for (size_t i = 0; i < n; ++i) {
    rhs_[i] = dt_ * force_[i] - w * rhs_[i];
    if (held(i)) dv_[i] = kinematic_velocity(i) - v_[i];  // prescribed
  }
  solve_velocity_change();
  for (size_t i = 0; i < n; ++i) {
    // exp(−damping·dt) per step: v decays as exp(−damping·t), the cloth.damping contract
    v_[i] = held(i) ? kinematic_velocity(i) : Vector3d(damping_factor_ * (v_[i] + dv_[i]));
    x_[i] += dt_ * v_[i];
  }
}

/// Symplectic (semi-implicit) Euler with substeps, kept for comparison (docs/massspring.md):
/// stable only for substeps h < 2/ω_max, and its end velocity differs from Δx/dt, which the
/// once-per-step contact layer assumes.
void MassSpringSimulator::integrate_explicit() {
  const size_t n = x_.size();
  const double h = dt_ / substeps_, damping = std::exp(-damping_rate_ * h);
  for (int k = 0; k < substeps_; ++k) {
    add_forces(x_, force_);
    for (size_t i = 0; i < n; ++i) {
      v_[i] = held(i) ? kinematic_velocity(i) : Vector3d(damping * (v_[i] + h * inverse_mass_[i] * force_[i]));
      x_[i] += h * v_[i];
    }
  }
}

/// Substeps for the explicit integrator from Gershgorin's bound on the largest eigenvalue of
/// M⁻¹K, λ ≤ max_i 2 Σ k_s / m_i, and symplectic Euler's stability limit h ω < 2 (with a 0.8
/// safety factor for stretched springs and contact).
int MassSpringSimulator::stable_substeps() const {
  std::vector<double> row(x_.size(), 0.0);
  for (const Spring& s : springs_) {
    row[size_t(s.a)] += 2 * s.stiffness;
    row[size_t(s.b)] += 2 * s.stiffness;
  }
  for (int col = 0; col < bending_.outerSize(); ++col)  // G Σ_j |Q_ij|
    for (Eigen::SparseMatrix<double>::InnerIterator it(bending_, col); it; ++it)
      row[size_t(it.row())] += rigidity_ * std::abs(it.value());
  double lambda = 0;
  for (size_t i = 0; i < row.size(); ++i)
    if (mass_[i] > 0) lambda = std::max(lambda, row[i] / mass_[i]);
  return std::max(1, int(std::ceil(dt_ * std::sqrt(lambda) / (0.8 * 2))));
}

/// Provot's (1995) inverse dynamics, the paper's "offset that limits the range of distances":
/// a spring longer than (1 + limit) l0 or shorter than (1 − limit) l0 is set back to the band
/// edge by moving its two ends along it in proportion to their inverse masses (a held end does
/// not move). Gauss–Seidel passes alternate their direction so corrections travel both ways
/// along the cloth; they stop early once every spring is within the band.
void MassSpringSimulator::limit_strain() {
  constexpr double kTolerance = 1e-9;  // relative to the rest length
  // A spring satisfied when last checked stays so until one of its nodes moves: after the first
  // pass only springs with a node moved in this or the previous pass are looked at again.
  band_moved_.assign(x_.size(), 0);
  for (int pass = 1; pass <= params_.limit_iterations; ++pass) {
    bool violated = false;
    const bool forward = pass % 2 == 1;
    for (size_t j = 0; j < springs_.size(); ++j) {
      const Spring& s = springs_[forward ? j : springs_.size() - 1 - j];
      const size_t a = size_t(s.a), b = size_t(s.b);
      if (pass > 1 && std::max(band_moved_[a], band_moved_[b]) < pass - 1) continue;
      const Vector3d d = x_[a] - x_[b];
      const double length = d.norm();
      const double target = std::clamp(length, s.shortest, s.longest);
      if (std::abs(length - target) <= kTolerance * s.rest || length < 1e-12) continue;
      const double wa = inverse_mass_[a], wb = inverse_mass_[b];
      if (wa + wb == 0) continue;
      violated = true;
      const Vector3d correction = ((length - target) / (length * (wa + wb))) * d;
      x_[a] -= wa * correction;
      x_[b] += wb * correction;
      band_moved_[a] = band_moved_[b] = pass;
    }
    if (!violated) break;
  }
}

// ---------------------------------------------------------------------------------------------
// Stepping

void MassSpringSimulator::step() {
  x_start_ = x_;
  apply_air_drag(x_, topology_.mesh.faces, inverse_mass_, air_drag_, dt_, v_);
  if (explicit_) integrate_explicit();
  else integrate_implicit();
  // The band and the contact layer alternate: the band restores springs the contact corrections
  // stretched, the next contact pass removes the penetrations the band caused; the step ends
  // with a contact pass, as in the Bullet backend (docs/massspring.md has the measurements).
  for (int pass = 0; pass < params_.contact_passes; ++pass) {
    place_held_nodes();
    enforce_band();
    // A blown-up or fallen cloth must stop here with SimulationError, before the contact
    // layer's spatial hash tries to cover positions kilometres apart.
    const ContactParams& contact = contact_->params();
    check_before_contact(x_, x_start_,
                         {links_, inverse_mass_, contact.table_to_world.col(2), contact.table_thickness, dt_},
                         time_ + dt_);
    mark_overstretched(x_, links_, kSelfCollisionReleaseStretch, exempt_);
    contact_->apply({x_, x_start_, v_, inverse_mass_, &exempt_}, dt_, 1.0);
  }
  place_held_nodes();
  std::fill(external_.begin(), external_.end(), Vector3d::Zero());
  held_displacement_.setZero();
  time_ += dt_;
  ++stats_.steps;
  check_finite(x_, time_);
  check_strain(x_, links_, time_);
}

/// Held nodes are kinematic: exactly where the gripper put them.
void MassSpringSimulator::place_held_nodes() {
  for (int i : held_) x_[size_t(i)] = x_start_[size_t(i)] + held_displacement_;
}

/// The band, then Provot's velocity fix-up: the position corrections become velocity changes.
void MassSpringSimulator::enforce_band() {
  x_predicted_ = x_;
  limit_strain();
  for (size_t i = 0; i < x_.size(); ++i)
    if (!held(i)) v_[i] += (x_[i] - x_predicted_[i]) / dt_;
}

double MassSpringSimulator::max_speed() const {
  double speed2 = 0;
  for (const auto& v : v_) speed2 = std::max(speed2, v.squaredNorm());
  return std::sqrt(speed2);
}

ClothState MassSpringSimulator::state() const {
  ClothState s = topology_;
  s.mesh.positions = x_;
  s.velocities = v_;
  return s;
}

void MassSpringSimulator::set_positions_velocities(const std::vector<Vector3d>& positions,
                                                   const std::vector<Vector3d>& velocities) {
  if (positions.size() != x_.size() || velocities.size() != positions.size())
    throw std::invalid_argument("set_positions_velocities: node count differs from the cloth's");
  x_ = positions;
  v_ = velocities;
  std::fill(dv_.begin(), dv_.end(), Vector3d::Zero());  // the warm start belongs to the old motion
  contact_->positions_replaced();
}

void MassSpringSimulator::grasp(const std::vector<int>& nodes) {
  release();
  for (int i : nodes)
    if (i < 0 || size_t(i) >= x_.size()) throw std::invalid_argument("grasp: node " + std::to_string(i) + " does not exist");
  held_ = nodes;
  for (int i : held_) {
    inverse_mass_[size_t(i)] = 0;  // kinematic: only the gripper moves them
    gripped_[size_t(i)] = 1;
  }
}

void MassSpringSimulator::release() {
  for (int i : held_) {
    inverse_mass_[size_t(i)] = free_inverse_mass(size_t(i));
    gripped_[size_t(i)] = 0;
  }
  held_.clear();
  held_displacement_.setZero();
}

void MassSpringSimulator::apply_force(const std::vector<int>& nodes, const Vector3d& force) {
  if (nodes.empty()) return;
  const Vector3d share = force / double(nodes.size());
  for (int i : nodes) external_.at(size_t(i)) += share;  // held nodes ignore it: they are kinematic
}

}  // namespace

std::unique_ptr<ClothSimulator> make_massspring_simulator(const Scene& scene, const ClothState& initial) {
  if (scene.sim.contact != TableContact::coulomb)
    throw InputError(scene.source + ": sim.contact '" + std::string(name_of(scene.sim.contact)) +
                     "' needs sim.backend: bullet (the massspring backend always uses clothloop's contact layer)");
  return std::make_unique<MassSpringSimulator>(scene, initial);
}

const MassSpringStats* massspring_stats(const ClothSimulator& sim) {
  const auto* massspring = dynamic_cast<const MassSpringSimulator*>(&sim);
  return massspring ? &massspring->stats() : nullptr;
}

}  // namespace clothloop::sim_detail
