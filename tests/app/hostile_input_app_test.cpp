// Hostile input to render, perceive, flatten, calibrate and bench (issue 17): exit code 2 at
// once naming the file (and line or key), outputs never overwrite inputs, a killed run leaves
// no partial video and no orphaned episode.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;
using testing::read_bytes;
using testing::run_clothloop_bounded;
using testing::run_command;
using testing::scratch_dir;
using testing::write_text;

void expect_refused(const std::string& arguments, const std::vector<std::string>& mentions, int seconds = 20) {
  const auto result = run_clothloop_bounded(arguments, seconds);
  EXPECT_EQ(result.exit_code, 2) << arguments << "\n" << result.output;
  for (const auto& m : mentions) EXPECT_NE(result.output.find(m), std::string::npos) << m << " in:\n" << result.output;
}

/// A flat 0.3 m square of 2 triangles 20 mm above the table, a small scene, and one render of it.
class HostileApp : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch_dir();
    write_text(dir_ / "flat.obj", "v -0.15 -0.15 0.02\nv 0.15 -0.15 0.02\nv 0.15 0.15 0.02\nv -0.15 0.15 0.02\n"
                                  "f 1 2 3\nf 1 3 4\n");
    write_text(dir_ / "sc.yaml", kScene);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string file(const std::string& name, const std::string& text) const {
    write_text(dir_ / name, text);
    return path(name);
  }
  /// Renders flat.obj to d.png (+ d.yaml) once.
  void render_depth() const {
    const auto r = run_clothloop_bounded("-q render --state " + path("flat.obj") + " --depth " + path("d.png"), 60);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static constexpr const char* kScene = "cloth: {resolution: [8, 8], size: [0.3, 0.3]}\nsim: {settle_max_time: 0.5}\n";
  fs::path dir_;
};

TEST_F(HostileApp, RenderRefusesNonFiniteAndOversizedCameras) {
  const std::string pose = "pose: [1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 1, 0, 0, 0, 1]\n";
  const std::string state = "render --state " + path("flat.obj") + " --depth " + path("o.png") + " --camera ";
  expect_refused(state + file("nan.yaml", "width: 64\nheight: 48\nfx: 50\nfy: 50\ncx: .nan\ncy: 23.5\n" + pose),
                 {"nan.yaml:5", "'cx'"});
  expect_refused(state + file("big.yaml", "width: 60000\nheight: 60000\nfx: 50\nfy: 50\ncx: 1\ncy: 1\n" + pose),
                 {"big.yaml:1", "'width'"});
  expect_refused(state + file("dup.yaml", "width: 64\nwidth: 64\nheight: 48\nfx: 50\nfy: 50\ncx: 1\ncy: 1\n" + pose),
                 {"dup.yaml:2", "'width'", "twice"});
  expect_refused(state + file("key.yaml", "[width]: 64\nheight: 48\n"), {"key.yaml:1", "plain name"});
}

TEST_F(HostileApp, CrumpleUntilAFlatnessNeedsACalibrationAndEnoughDrops) {
  // sc.yaml has no calibration beside it: there is nothing to read the flatness against.
  expect_refused("crumple --scene " + path("sc.yaml") + " --drops 1 --until-flatness 40 --out " + path("c.ply"),
                 {"--until-flatness", "calibration"});
  expect_refused("crumple --scene " + path("sc.yaml") + " --drops 3 --until-flatness 40 --max-drops 2 --out " +
                     path("c.ply"),
                 {"--max-drops", "--drops"});
  expect_refused("crumple --scene " + path("sc.yaml") + " --max-drops 2 --out " + path("c.ply"), {"--max-drops"});
  EXPECT_FALSE(fs::exists(dir_ / "c.ply"));
}

TEST_F(HostileApp, RenderNeverOverwritesItsInputs) {
  const std::string scene_text = read_bytes(dir_ / "sc.yaml");
  // The camera YAML goes beside the depth image: sc.png would write sc.yaml, the scene.
  expect_refused("render --scene " + path("sc.yaml") + " --state " + path("flat.obj") + " --depth " + path("sc.png"),
                 {"sc.yaml", "refusing"});
  EXPECT_EQ(read_bytes(dir_ / "sc.yaml"), scene_text);
  const std::string obj = read_bytes(dir_ / "flat.obj");
  expect_refused("render --state " + path("flat.obj") + " --depth " + path("o.png") + " --cloud " + path("flat.obj"),
                 {"flat.obj", "refusing"});
  fs::create_symlink(dir_ / "flat.obj", dir_ / "link.png");
  expect_refused("render --state " + path("flat.obj") + " --depth " + path("o.png") + " --rgb " + path("link.png"),
                 {"link.png", "flat.obj"});
  EXPECT_EQ(read_bytes(dir_ / "flat.obj"), obj);
}

TEST_F(HostileApp, PerceiveRefusesNanAreaBadCalibrationsAndOutputsOntoInputs) {
  render_depth();
  const std::string perceive = "perceive --depth " + path("d.png") + " --camera " + path("d.yaml");
  expect_refused(perceive + " --flat-area nan --out " + path("p.json"), {"--flat-area", "nan"});
  expect_refused(perceive + " --flat-area -1 --out " + path("p.json"), {"--flat-area"});
  expect_refused(perceive + " --calibration " + file("dup.json", "{\"flat_area_m2\": 0.09, \"flat_area_m2\": 1}") +
                     " --out " + path("p.json"),
                 {"dup.json", "'flat_area_m2'", "twice"});
  expect_refused(perceive + " --calibration " + file("big.json", "{\"flat_area_m2\": 1e400}") + " --out " + path("p.json"),
                 {"big.json", "malformed"});
  expect_refused(perceive + " --calibration " + file("inner.json", "{\"global\": {\"min\": 1, \"min\": 2, \"max\": 3}}") +
                     " --out " + path("p.json"),
                 {"inner.json", "'min'", "twice"});
  const std::string depth = read_bytes(dir_ / "d.png");
  expect_refused(perceive + " --out " + path("d.png"), {"d.png", "refusing"});
  expect_refused(perceive + " --out " + path("p.json") + " --overlay " + path("d.png"), {"d.png", "refusing"});
  expect_refused(perceive + " --out " + path("d.yaml"), {"d.yaml", "refusing"});
  EXPECT_EQ(read_bytes(dir_ / "d.png"), depth);
  EXPECT_FALSE(fs::exists(dir_ / "p.json"));
}

TEST_F(HostileApp, FlattenAndCalibrateNeverWriteOverTheirInputs) {
  const std::string scene_text = read_bytes(dir_ / "sc.yaml");
  expect_refused("calibrate --drops 1 --scene " + path("sc.yaml") + " --out " + path("sc.yaml"), {"sc.yaml", "refusing"});
  expect_refused("flatten --scene " + path("sc.yaml") + " --state " + path("flat.obj") + " --out " + dir_.string(),
                 {dir_.string(), "holds the input"});
  fs::create_directories(dir_ / "episode");
  write_text(dir_ / "episode" / "final.ply", "");
  expect_refused("flatten --state " + path("episode/final.ply") + " --out " + path("episode/sub/.."),
                 {"final.ply", "holds the input"});
  expect_refused("run --scene " + path("sc.yaml") + " --out " + dir_.string(), {"sc.yaml", "holds the input"});
  EXPECT_EQ(read_bytes(dir_ / "sc.yaml"), scene_text);
}

TEST_F(HostileApp, FlattenRemovesThePartialVideoOfAKilledRun) {
  file("episode.yaml", std::string(kScene) + "planner: {max_iterations: 0}\n");
  fs::create_directories(dir_ / "out");
  // What a flatten --video killed mid-run leaves: its temporary, named with its (gone) pid.
  write_text(dir_ / "out" / ".video.tmp4194305.mp4", "partial");
  const auto r = run_clothloop_bounded("-q flatten --scene " + path("episode.yaml") + " --state " + path("flat.obj") +
                                           " --video --out " + path("out"), 120);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out" / ".video.tmp4194305.mp4"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "video.mp4"));
}

/// A suite of one crumpled state with a calibration, so bench starts its episodes at once.
void make_suite(const fs::path& suite, const std::string& scene) {
  fs::create_directories(suite);
  write_text(suite / "scene.yaml", scene);
  write_text(suite / "scene.calibration.json",
             "{\"global\": {\"min\": 0.0, \"max\": 1.0}, \"local\": null, \"coverage\": null, \"flat_area_m2\": 0.09}\n");
  const auto r = run_clothloop_bounded("-q crumple --drops 1 --scene " + (suite / "scene.yaml").string() + " --out " +
                                           (suite / "exp1.ply").string(), 120);
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

TEST_F(HostileApp, BenchRefusesNoMethodsBadStateNamesAndAnOutputInsideTheSuite) {
  const fs::path suite = dir_ / "suite";
  make_suite(suite, kScene);
  const std::string bench = "bench --suite " + suite.string() + " --out ";
  expect_refused(bench + path("b") + " --methods ''", {"--methods", "no method"});
  expect_refused(bench + path("b") + " --methods ,", {"--methods", "no method"});
  expect_refused(bench + suite.string(), {"holds the input"});
  expect_refused(bench + (suite / "results").string() + "/..", {"holds the input"});
  expect_refused("compare --checks-only --suite " + suite.string() + " --out " + suite.string(), {"holds the input"});
  fs::copy_file(suite / "exp1.ply", suite / "expX.ply");
  expect_refused(bench + path("b"), {"expX.ply", "exp<N>.ply"});
  EXPECT_FALSE(fs::exists(dir_ / "b" / "episodes"));
}

TEST_F(HostileApp, EpisodesOfAKilledBenchDieWithIt) {
  const fs::path suite = dir_ / "suite";
  make_suite(suite, std::string(kScene) + "planner: {max_iterations: 200}\n");
  // Start bench, wait for its episode process, kill bench with SIGKILL (no handler runs),
  // then the episode must be gone too: dead, or a zombie waiting for its new parent.
  const std::string script =
      std::string(CLOTHLOOP_EXE) + " -q bench --jobs 1 --methods geometry --suite " + suite.string() + " --out " +
      path("b") + " & b=$!; c=; for i in $(seq 200); do c=$(pgrep -P $b); [ -n \"$c\" ] && break; sleep 0.05; done; "
      "[ -z \"$c\" ] && { echo NO_CHILD; kill -9 $b; exit 0; }; kill -9 $b; "
      "for i in $(seq 100); do s=$(awk '{print $3}' /proc/$c/stat 2>/dev/null); "
      "{ [ -z \"$s\" ] || [ \"$s\" = Z ]; } && { echo GONE; exit 0; }; sleep 0.05; done; echo ALIVE; kill -9 $c";
  write_text(dir_ / "kill_bench.sh", script);
  const auto r = run_command("timeout -s KILL 60 bash " + path("kill_bench.sh"));
  EXPECT_NE(r.output.find("GONE"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace clothloop
