// The `massspring:` scene section (the paper's mass-spring backend): defaults, values, and every
// mistake named by file, line and key, like the other sections (scene_test.cpp).
#include <gtest/gtest.h>

#include "clothloop/core/errors.h"
#include "clothloop/core/scene.h"

namespace clothloop {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    parse_scene(yaml, "scene.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SceneMassSpring, EmptyFileGivesTheDocumentedDefaults) {
  const MassSpringParams p = parse_scene("", "empty.yaml").massspring;
  // unset: the springs follow the cloth's fabric, bending is the fabric's rigidity
  EXPECT_FALSE(p.structural_stiffness.has_value());
  EXPECT_FALSE(p.shear_stiffness.has_value());
  EXPECT_FALSE(p.bending_stiffness.has_value());
  EXPECT_DOUBLE_EQ(p.structural_limit, 0.1);
  EXPECT_DOUBLE_EQ(p.shear_limit, 0.3);
  EXPECT_DOUBLE_EQ(p.bending_limit, 1.0);
  EXPECT_EQ(p.limit_iterations, 20);
  EXPECT_EQ(p.contact_passes, 2);
  EXPECT_EQ(p.integrator, MassSpringIntegrator::implicit_euler);
  EXPECT_EQ(p.substeps, 0);
  EXPECT_EQ(p.cg_iterations, 200);
  EXPECT_DOUBLE_EQ(p.cg_tolerance, 1e-4);
}

TEST(SceneMassSpring, EmbeddedDefaultSceneMatchesTheStructDefaults) {
  const MassSpringParams embedded = default_scene().massspring, defaults;
  EXPECT_EQ(embedded.structural_stiffness, defaults.structural_stiffness);
  EXPECT_EQ(embedded.shear_stiffness, defaults.shear_stiffness);
  EXPECT_EQ(embedded.bending_stiffness, defaults.bending_stiffness);
  EXPECT_DOUBLE_EQ(embedded.structural_limit, defaults.structural_limit);
  EXPECT_DOUBLE_EQ(embedded.shear_limit, defaults.shear_limit);
  EXPECT_DOUBLE_EQ(embedded.bending_limit, defaults.bending_limit);
  EXPECT_EQ(embedded.limit_iterations, defaults.limit_iterations);
  EXPECT_EQ(embedded.contact_passes, defaults.contact_passes);
  EXPECT_EQ(embedded.integrator, defaults.integrator);
  EXPECT_EQ(embedded.substeps, defaults.substeps);
  EXPECT_EQ(embedded.cg_iterations, defaults.cg_iterations);
  EXPECT_DOUBLE_EQ(embedded.cg_tolerance, defaults.cg_tolerance);
}

TEST(SceneMassSpring, ReadsGivenValues) {
  const Scene scene = parse_scene(
      "sim: {backend: massspring}\n"
      "massspring:\n  structural_stiffness: 50\n  shear_stiffness: 0\n  bending_stiffness: 0.5\n"
      "  structural_limit: 0.05\n  shear_limit: 0.2\n  bending_limit: 0.9\n  limit_iterations: 0\n"
      "  contact_passes: 3\n"
      "  integrator: explicit\n  substeps: 12\n  cg_iterations: 40\n  cg_tolerance: 0.001\n",
      "s.yaml");
  EXPECT_EQ(scene.sim.backend, SimBackend::massspring);
  const MassSpringParams& p = scene.massspring;
  EXPECT_EQ(p.structural_stiffness, 50.0);
  EXPECT_EQ(p.shear_stiffness, 0.0);
  EXPECT_EQ(p.bending_stiffness, 0.5);
  EXPECT_DOUBLE_EQ(p.structural_limit, 0.05);
  EXPECT_DOUBLE_EQ(p.shear_limit, 0.2);
  EXPECT_DOUBLE_EQ(p.bending_limit, 0.9);
  EXPECT_EQ(p.limit_iterations, 0);
  EXPECT_EQ(p.contact_passes, 3);
  EXPECT_EQ(p.integrator, MassSpringIntegrator::symplectic_euler);
  EXPECT_EQ(p.substeps, 12);
  EXPECT_EQ(p.cg_iterations, 40);
  EXPECT_DOUBLE_EQ(p.cg_tolerance, 0.001);
}

TEST(SceneMassSpring, UnknownKeyIsNamedWithItsLine) {
  const std::string e = error_of("massspring:\n  structural_stiffness: 100\n  damping: 3\n");
  EXPECT_NE(e.find("scene.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("massspring"), std::string::npos) << e;
  EXPECT_NE(e.find("damping"), std::string::npos) << e;
}

TEST(SceneMassSpring, WrongTypeIsNamedWithItsLine) {
  const std::string e = error_of("cloth: {mass: 0.1}\nmassspring:\n  limit_iterations: many\n");
  EXPECT_NE(e.find("scene.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("limit_iterations"), std::string::npos) << e;
  EXPECT_NE(error_of("massspring: 5\n").find("mapping"), std::string::npos);
}

TEST(SceneMassSpring, OutOfRangeValuesAreNamedWithTheirLine) {
  struct Case {
    const char* yaml;
    const char* key;
  };
  const Case cases[] = {
      {"structural_stiffness: 0", "structural_stiffness"},
      {"structural_stiffness: -5", "structural_stiffness"},
      {"structural_stiffness: .nan", "structural_stiffness"},
      {"shear_stiffness: -1", "shear_stiffness"},
      {"bending_stiffness: 2e6", "bending_stiffness"},
      {"structural_limit: 0", "structural_limit"},
      {"structural_limit: 1.5", "structural_limit"},
      {"shear_limit: -0.1", "shear_limit"},
      {"bending_limit: .inf", "bending_limit"},
      {"limit_iterations: -1", "limit_iterations"},
      {"limit_iterations: 5000", "limit_iterations"},
      {"contact_passes: 0", "contact_passes"},
      {"contact_passes: 11", "contact_passes"},
      {"integrator: verlet", "integrator"},
      {"substeps: -2", "substeps"},
      {"cg_iterations: 0", "cg_iterations"},
      {"cg_tolerance: 0", "cg_tolerance"},
      {"cg_tolerance: 1", "cg_tolerance"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(std::string("sim: {seed: 2}\nmassspring:\n  ") + c.yaml + "\n");
    EXPECT_NE(e.find("scene.yaml:3"), std::string::npos) << c.yaml << " -> " << e;
    EXPECT_NE(e.find(std::string("'") + c.key + "'"), std::string::npos) << c.yaml << " -> " << e;
  }
}

TEST(SceneMassSpring, ZeroShearAndBendingStiffnessAreAllowed) {
  // 0 means "no springs of that kind", as cloth.shear = 0 does for Bullet.
  EXPECT_EQ(error_of("massspring: {shear_stiffness: 0, bending_stiffness: 0}\n"), "");
}

}  // namespace
}  // namespace clothloop
