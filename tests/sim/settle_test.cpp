// settle(): the rest criterion (docs/simulation.md "Settling"). A scripted simulator moves the
// nodes along known paths, so each test knows exactly when a cloth is at rest; one physical
// test checks the real backend against a long settle.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "clothloop/core/scene.h"
#include "clothloop/sim/simulator.h"

namespace clothloop {

// gtest prints a rule parameter by its name (found by argument-dependent lookup).
void PrintTo(SettleRule rule, std::ostream* out) { *out << name_of(rule); }

namespace {

/// A "simulator" whose node i sits at path(i, t) after each step; nothing else.
class ScriptedSimulator final : public ClothSimulator {
 public:
  using Path = std::function<Eigen::Vector3d(int node, double t)>;
  ScriptedSimulator(const ClothState& start, double dt, Path path) : state_(start), dt_(dt), path_(std::move(path)) {}
  void step() override {
    time_ += dt_;
    for (int i = 0; i < int(state_.size()); ++i) state_.mesh.positions[size_t(i)] = path_(i, time_);
  }
  ClothState state() const override { return state_; }
  void set_positions_velocities(const std::vector<Eigen::Vector3d>&, const std::vector<Eigen::Vector3d>&) override {}
  double time() const override { return time_; }
  double timestep() const override { return dt_; }
  double max_speed() const override { return 0; }
  void grasp(const std::vector<int>&) override {}
  void move_grasped(const Eigen::Vector3d&) override {}
  void release() override {}
  void apply_force(const std::vector<int>&, const Eigen::Vector3d&) override {}

 private:
  ClothState state_;
  double dt_, time_ = 0;
  Path path_;
};

class SettleRuleTest : public ::testing::TestWithParam<SettleRule> {
 protected:
  Scene scene() const {
    Scene s = default_scene();
    s.sim.settle_rule = GetParam();
    return s;
  }
  /// The default flat cloth scripted along `path`.
  ScriptedSimulator scripted(const Scene& s, ScriptedSimulator::Path path) const {
    return ScriptedSimulator(flat_cloth(s, 0.0), s.sim.timestep, std::move(path));
  }
};

// One node sliding at twice the speed limit, the rest still: not settled, however long.
TEST_P(SettleRuleTest, ASlidingNodeIsNotSettled) {
  const Scene s = scene();
  const ClothState flat = flat_cloth(s, 0.0);
  const double v = 2 * s.sim.settle_speed;
  ScriptedSimulator sim = scripted(s, [&](int i, double t) -> Eigen::Vector3d {
    return flat.mesh.positions[size_t(i)] + (i == 17 ? Eigen::Vector3d(v * t, 0, 0) : Eigen::Vector3d::Zero());
  });
  const SettleResult r = settle(sim, s.sim);
  EXPECT_FALSE(r.settled);
  EXPECT_NEAR(r.duration_s, s.sim.settle_max_time, 1e-9);
  EXPECT_NEAR(r.window_speed, v, 0.05 * v);  // the mean speed reported is the true drift speed
}

// A slow slide just above the limit, with jitter on top, is not settled either.
TEST_P(SettleRuleTest, ASlideUnderJitterIsNotSettled) {
  const Scene s = scene();
  const ClothState flat = flat_cloth(s, 0.0);
  const double v = 1.2 * s.sim.settle_speed, dt = s.sim.timestep;
  ScriptedSimulator sim = scripted(s, [&](int i, double t) -> Eigen::Vector3d {
    const long k = std::lround(t / dt);
    const double jitter = (k % 2 == 0 ? 3e-4 : -3e-4) * (i % 3 == 0);
    return flat.mesh.positions[size_t(i)] + Eigen::Vector3d(v * t, 0, jitter);
  });
  EXPECT_FALSE(settle(sim, s.sim).settled);
}

// Nodes at rest but jittering with the step (period 2) in tight contacts: settled within two
// windows and a step for `means`, within a window and a step for `pairs`.
TEST_P(SettleRuleTest, PeriodTwoJitterAtRestSettlesPromptly) {
  const Scene s = scene();
  const ClothState flat = flat_cloth(s, 0.0);
  const double dt = s.sim.timestep;
  ScriptedSimulator sim = scripted(s, [&](int i, double t) -> Eigen::Vector3d {
    const long k = std::lround(t / dt);
    return flat.mesh.positions[size_t(i)] + Eigen::Vector3d(0, 0, (k % 2 == 0 ? 4e-4 : -4e-4) * (i % 5 == 0));
  });
  const SettleResult r = settle(sim, s.sim);
  EXPECT_TRUE(r.settled);
  const double windows = GetParam() == SettleRule::means ? 2 : 1;
  EXPECT_LE(r.duration_s, windows * s.sim.settle_window + 2 * dt);
}

// A cloth that slides and then stops: never settled while it slides, settled soon after.
TEST_P(SettleRuleTest, SettlesOnlyAfterTheSlideStops) {
  const Scene s = scene();
  const ClothState flat = flat_cloth(s, 0.0);
  const double v = 0.05, stop = 0.6, dt = s.sim.timestep;
  ScriptedSimulator sim = scripted(s, [&](int i, double t) -> Eigen::Vector3d {
    return flat.mesh.positions[size_t(i)] + Eigen::Vector3d(v * std::min(t, stop), 0, 0);
  });
  const SettleResult r = settle(sim, s.sim);
  EXPECT_TRUE(r.settled);
  // Mean speed below the limit needs the moving part of the window to be short: the cloth
  // must have stopped for all but settle_speed/v of the window (the newer one for means).
  const double windows = GetParam() == SettleRule::means ? 2 : 1;
  EXPECT_GT(r.duration_s, stop + s.sim.settle_window * (1 - s.sim.settle_speed / v) - dt);
  EXPECT_LE(r.duration_s, stop + windows * s.sim.settle_window + s.sim.settle_window + 2 * dt);
}

INSTANTIATE_TEST_SUITE_P(Rules, SettleRuleTest, ::testing::Values(SettleRule::means, SettleRule::pairs),
                         [](const auto& info) { return std::string(name_of(info.param)); });

// Jitter of period 3 and 5 steps (tight contacts of crumpled states jitter by up to 3 mm a
// step) is motion to `pairs` but not to `means`, which settles within two windows and a step.
TEST(SettleMeans, LongerPeriodJitterAtRestSettles) {
  Scene s = default_scene();
  const ClothState flat = flat_cloth(s, 0.0);
  const double dt = s.sim.timestep;
  auto path = [&](int i, double t) -> Eigen::Vector3d {
    const long k = std::lround(t / dt);
    const double a = (i % 7 == 0) ? 8e-4 * std::sin(2 * M_PI * double(k) / 3.0)
                   : (i % 7 == 1) ? 2.5e-3 * std::sin(2 * M_PI * double(k) / 5.0) : 0.0;
    return flat.mesh.positions[size_t(i)] + Eigen::Vector3d(a, 0, 0.5 * a);
  };
  s.sim.settle_rule = SettleRule::means;
  ScriptedSimulator means(flat, dt, path);
  const SettleResult r = settle(means, s.sim);
  EXPECT_TRUE(r.settled);
  EXPECT_LE(r.duration_s, 2 * s.sim.settle_window + 2 * dt);
  s.sim.settle_rule = SettleRule::pairs;
  ScriptedSimulator pairs(flat, dt, path);
  EXPECT_FALSE(settle(pairs, s.sim).settled);
}

// The real backend: a cloth dropped from 3 cm comes to rest, and what `means` calls settled is
// where a settle four times as strict ends up, to a fraction of a millimetre.
TEST(SettleMeans, DroppedClothRestsWhereAStricterSettleEnds) {
  Scene s = default_scene();
  s.sim.settle_max_time = 3.0;
  auto sim = make_simulator(s, flat_cloth(s, 0.03));
  const SettleResult r = settle(*sim, s.sim);
  ASSERT_TRUE(r.settled);
  EXPECT_LT(r.duration_s, 1.5);
  const ClothState at_rest = sim->state();
  Scene strict = s;
  strict.sim.settle_speed = s.sim.settle_speed / 4;
  strict.sim.settle_window = 2 * s.sim.settle_window;
  settle(*sim, strict.sim);
  double largest = 0;
  for (size_t i = 0; i < at_rest.size(); ++i)
    largest = std::max(largest, (sim->state().mesh.positions[i] - at_rest.mesh.positions[i]).norm());
  EXPECT_LT(largest, 1e-3);
}

}  // namespace
}  // namespace clothloop
