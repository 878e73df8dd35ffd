// The broad phases kept across steps (the self-collision passes' node–face pairs and the crossing
// guard's vertex–face and edge–edge pairs, sim/src/contact_layer.h and crossing_guard.h): how
// far their boxes reach sets how often they are found again, never what a step does. A step
// takes exactly its own pairs from them and corrects them in the order of their ids.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "contact_layer.h"   // sim/src
#include "crossing_guard.h"  // sim/src

namespace clothloop::sim_detail {
namespace {

using V = Eigen::Vector3d;

/// Separate triangles about 8 mm across, one in each cell of a 12 mm lattice (none touching),
/// and for each of `steps` steps a random motion of every node of up to `reach` (m) per axis.
struct Swarm {
  std::vector<std::array<int, 3>> faces;
  std::vector<V> x;
  std::vector<std::vector<V>> motions;
};

Swarm swarm(int per_side, int steps, double reach) {
  Swarm s;
  std::mt19937 random(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < per_side; ++i)
    for (int j = 0; j < per_side; ++j)
      for (int k = 0; k < per_side; ++k) {
        const V centre = 0.012 * V(i, j, k);
        const int first = int(s.x.size());
        for (int corner = 0; corner < 3; ++corner)
          s.x.push_back(centre + 0.004 * V(unit(random), unit(random), unit(random)));
        s.faces.push_back({first, first + 1, first + 2});
      }
  s.motions.resize(size_t(steps));
  for (auto& motion : s.motions)
    for (size_t n = 0; n < s.x.size(); ++n) motion.push_back(reach * V(unit(random), unit(random), unit(random)));
  return s;
}

struct GuardRun {
  std::vector<V> x;
  GuardStats stats;
};

/// The swarm moved step after step, the guard correcting every step's end positions.
GuardRun guarded_swarm(const Swarm& s, double minimum_margin, bool partial_updates = true) {
  CrossingGuard guard(s.faces, 0.008, 1e-4, 5e-4);
  guard.set_minimum_margin(minimum_margin);
  guard.set_partial_updates(partial_updates);
  const size_t n = s.x.size();
  const std::vector<double> inverse_mass(n, 1.0);
  const std::vector<char> on_table(n, 0);
  std::vector<char> touched(n, 0);
  std::vector<V> x = s.x;
  for (const auto& motion : s.motions) {
    const std::vector<V> x_start = x;
    for (size_t k = 0; k < n; ++k) x[k] += motion[k];
    guard.apply(x, x_start, inverse_mass, {on_table, V::UnitZ()}, touched);
  }
  return {x, guard.stats()};
}

TEST(BroadPhase, TheGuardsMarginsSetHowOftenItsPairsAreFoundNotWhereTheNodesEnd) {
  const Swarm s = swarm(6, 40, 0.003);
  const GuardRun tight = guarded_swarm(s, 0.001);
  const GuardRun loose = guarded_swarm(s, 0.006);
  EXPECT_LT(loose.stats.broad_phases, tight.stats.broad_phases);
  EXPECT_GT(loose.stats.edge_edge_pairs / loose.stats.broad_phases,
            tight.stats.edge_edge_pairs / tight.stats.broad_phases);
  // Many corrections, several of them on the same nodes in one step: their order matters.
  EXPECT_GT(tight.stats.impacts, 100);
  EXPECT_EQ(loose.stats.impacts, tight.stats.impacts);
  for (size_t k = 0; k < s.x.size(); ++k) ASSERT_EQ(loose.x[k], tight.x[k]) << "node " << k;
}

/// The swarm with about one triangle in 25 moving each step, the others at rest: triangles
/// next to each other in the lattice (k and k + 1) move together, so moving ones meet too.
Swarm few_moving(Swarm s) {
  std::mt19937 random(11);
  for (auto& motion : s.motions) {
    std::vector<char> moves(motion.size() / 3, 0);
    for (size_t triangle = 0; triangle + 1 < moves.size(); ++triangle)
      if (random() % 50 == 0) moves[triangle] = moves[triangle + 1] = 1;
    for (size_t triangle = 0; triangle < moves.size(); ++triangle)
      if (!moves[triangle])
        for (size_t corner = 0; corner < 3; ++corner) motion[3 * triangle + corner].setZero();
  }
  return s;
}

// A few triangles move each step, the others rest: the guard finds again only the pairs of the
// nodes that left their margins, and those must be the pairs a whole broad phase finds (a pair
// missed changes where the corrections leave the nodes; one found twice, how often they run).
TEST(BroadPhase, TheGuardsPartialUpdatesFindThePairsOfAWholeBroadPhase) {
  const Swarm s = few_moving(swarm(8, 80, 0.005));
  const GuardRun whole = guarded_swarm(s, 0.001, false);
  const GuardRun partial = guarded_swarm(s, 0.001, true);
  EXPECT_EQ(whole.stats.partial_updates, 0);
  EXPECT_GT(partial.stats.partial_updates, 30);
  EXPECT_LT(partial.stats.broad_phases, whole.stats.broad_phases / 2);
  EXPECT_GT(whole.stats.impacts, 30);
  EXPECT_EQ(partial.stats.impacts, whole.stats.impacts);
  EXPECT_EQ(partial.stats.vertex_face_crossings, whole.stats.vertex_face_crossings);
  EXPECT_EQ(partial.stats.edge_edge_crossings, whole.stats.edge_edge_crossings);
  for (size_t k = 0; k < s.x.size(); ++k) ASSERT_EQ(partial.x[k], whole.x[k]) << "node " << k;
}

struct LayerRun {
  std::vector<V> x, v;
  SelfContactStats passes;
  GuardStats guard;
};

/// The swarm moved step after step through the contact layer (self-collision passes and the
/// guard; no table).
LayerRun layered_swarm(const Swarm& s, double broad_phase_margin) {
  ContactParams params;
  params.table_contact = false;
  params.layer_distance = 0.002;
  params.broad_phase_margin = broad_phase_margin;
  std::vector<V> rest = s.x;
  for (size_t k = 0; k < rest.size(); ++k) rest[k] += V(double(k / 3), 0, 0);  // no neighbours in the rest shape
  ContactLayer layer(s.faces, rest, 0.008, params);
  const size_t n = s.x.size();
  const std::vector<double> inverse_mass(n, 1.0);
  const double dt = 1.0 / 480;
  LayerRun run{s.x, std::vector<V>(n, V::Zero()), {}, {}};
  for (const auto& motion : s.motions) {
    const std::vector<V> x_start = run.x;
    for (size_t k = 0; k < n; ++k) run.x[k] += motion[k];
    layer.apply({run.x, x_start, run.v, inverse_mass}, dt, 1.0);
  }
  run.passes = layer.self_contact_stats();
  run.guard = layer.guard_stats();
  return run;
}

TEST(BroadPhase, TheContactLayersMarginsSetHowOftenItsPairsAreFoundNotWhatAStepDoes) {
  const Swarm s = swarm(6, 40, 0.003);
  const LayerRun tight = layered_swarm(s, 0.001);
  const LayerRun loose = layered_swarm(s, 0.006);
  EXPECT_LT(loose.passes.broad_phases, tight.passes.broad_phases);
  EXPECT_GT(loose.passes.kept_pairs, tight.passes.kept_pairs);
  // The same pairs every step, the same corrections in the same order.
  EXPECT_EQ(loose.passes.pairs, tight.passes.pairs);
  EXPECT_GT(tight.passes.corrections, 1000);
  EXPECT_EQ(loose.passes.corrections, tight.passes.corrections);
  EXPECT_EQ(loose.guard.impacts, tight.guard.impacts);
  for (size_t k = 0; k < s.x.size(); ++k) {
    ASSERT_EQ(loose.x[k], tight.x[k]) << "node " << k;
    ASSERT_EQ(loose.v[k], tight.v[k]) << "node " << k;
  }
}

}  // namespace
}  // namespace clothloop::sim_detail
