// Crash consistency (issue 17 item 6): `flatten` and `bench` killed with SIGKILL at several
// points leave only valid visible files (every log line parses, no partial file), and a rerun
// into the same folder ends with the same results as a run never interrupted.
// Each run is a small scene (16 × 16 nodes, a 160 × 120 camera, two iterations) so a kill
// point is reached within a second or two.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <thread>

#include "support/episode_logs.h"
#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;
using testing::read_bytes;
using testing::without_wall_times;
using testing::run_clothloop;
using testing::write_text;

constexpr const char* kTinyScene =
    "cloth: {resolution: [16, 16], size: [0.3, 0.3]}\n"
    "camera: {width: 160, height: 120}\n"
    "sim: {settle_max_time: 0.5, seed: 4}\n"
    "planner: {max_iterations: 2}\n";

/// A clothloop process started in the background, its output to `log`.
pid_t start_clothloop(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all{CLOTHLOOP_EXE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!std::freopen(log.c_str(), "w", stdout) || ::dup2(::fileno(stdout), STDERR_FILENO) < 0) ::_exit(126);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

/// The processes whose parent is `parent` (the episode processes of a bench).
std::vector<pid_t> children_of(pid_t parent) {
  std::vector<pid_t> children;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator("/proc", error)) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    std::getline(stat, line);
    const size_t close = line.rfind(')');  // the command name may hold spaces
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    char state = 0;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent) children.push_back(pid_t(std::stol(name)));
  }
  return children;
}

/// True while `pid` runs (a zombie waiting for its parent to reap it has stopped).
bool running(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(stat, line);
  const size_t close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
}

/// Polls `ready` (every millisecond) while `pid` runs and kills it with SIGKILL once it holds;
/// the processes it started must die with it. False if `pid` ended first or 60 s passed.
bool kill_when(pid_t pid, const std::function<bool()>& ready) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  int status = 0;
  while (!ready()) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const std::vector<pid_t> children = children_of(pid);
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  // The episode processes of a killed bench die with it (PR_SET_PDEATHSIG): within 2 s, not
  // when their episode would have finished.
  const auto gone_by = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  for (pid_t child : children)
    while (running(child)) {
      if (std::chrono::steady_clock::now() > gone_by) {
        ADD_FAILURE() << "process " << child << " outlived its killed parent";
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  return true;
}

size_t lines_in(const fs::path& path) {
  std::ifstream in(path);
  size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

/// True if `folder` holds a hidden temporary (`.name.tmp<pid>.ext`) whose name ends with `ending`.
bool has_temporary(const fs::path& folder, const std::string& ending) {
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    const std::string name = entry.path().filename().string();
    if (name[0] == '.' && name.find(".tmp") != std::string::npos && name.size() >= ending.size() &&
        name.compare(name.size() - ending.size(), ending.size(), ending) == 0)
      return true;
  }
  return false;
}

/// Every visible file below `folder` is whole: no temporary in sight, every JSON and every log
/// line parses, images decode, videos open, states start with their header.
void expect_valid_files(const fs::path& folder) {
  if (!fs::exists(folder)) return;  // killed before it wrote anything
  for (const auto& entry : fs::recursive_directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    const fs::path& path = entry.path();
    const std::string name = path.filename().string(), ext = path.extension().string();
    if (name[0] == '.') continue;  // hidden temporaries are allowed after a kill
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << path << ": a visible temporary";
    const std::string bytes = read_bytes(path);
    EXPECT_FALSE(bytes.empty()) << path;
    if (ext == ".jsonl") {
      EXPECT_EQ(bytes.back(), '\n') << path << ": the last line is cut";
      std::istringstream in(bytes);
      int line_number = 0;
      for (std::string line; std::getline(in, line);)
        EXPECT_TRUE(nlohmann::json::accept(line)) << path << " line " << ++line_number << ": " << line;
    } else if (ext == ".json") {
      EXPECT_TRUE(nlohmann::json::accept(bytes)) << path;
    } else if (ext == ".png") {
      EXPECT_FALSE(cv::imread(path.string(), cv::IMREAD_UNCHANGED).empty()) << path;
    } else if (ext == ".mp4") {
      cv::VideoCapture video(path.string());
      EXPECT_TRUE(video.isOpened() && video.get(cv::CAP_PROP_FRAME_COUNT) > 0) << path;
    } else if (ext == ".h5") {
      EXPECT_EQ(bytes.rfind("\x89HDF\r\n\x1a\n", 0), 0u) << path << ": not an HDF5 file";
    } else if (ext == ".ply") {
      EXPECT_EQ(bytes.rfind("ply\n", 0), 0u) << path;
      EXPECT_NE(bytes.find("end_header\n"), std::string::npos) << path;
    }
  }
}

/// After a finished run nothing is left over, hidden or not.
void expect_no_temporaries(const fs::path& folder) {
  for (const auto& entry : fs::recursive_directory_iterator(folder))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path() << " left behind";
}


nlohmann::json summary_without_wall_time(const fs::path& path) {
  nlohmann::json summary = nlohmann::json::parse(read_bytes(path));
  summary.erase("wall_s");
  return summary;
}

/// A small scene and one crumpled state of it (a suite of two episodes with two methods).
class KilledRuns : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / "clothloop_tests" / ("killed_runs_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(suite());
    write_text(suite() / "scene.yaml", kTinyScene);
    const auto crumpled = run_clothloop("crumple --scene " + scene() + " --drops 1 --seed 1 --out " +
                                        (suite() / "exp1.ply").string());
    setup_failure_ = new std::string(crumpled.exit_code == 0 ? "" : "crumple failed:\n" + crumpled.output);
  }
  // A failed set-up fails every test of the fixture. An ASSERT in SetUpTestSuite would not: gtest
  // then reports the tests as "[  SKIPPED ]", which ctest counts as skipped (tests/CMakeLists.txt).
  void SetUp() override { ASSERT_TRUE(setup_failure_->empty()) << *setup_failure_; }
  static fs::path suite() { return *dir_ / "suite"; }
  static std::string scene() { return (suite() / "scene.yaml").string(); }
  static std::vector<std::string> flatten_args(const fs::path& out) {
    return {"--quiet", "flatten", "--scene", scene(), "--state", (suite() / "exp1.ply").string(),
            "--method", "geometry", "--video", "--record", "--out", out.string()};
  }
  static std::vector<std::string> bench_args(const fs::path& out) {
    return {"--quiet", "bench", "--suite", suite().string(), "--methods", "geometry,corner", "--jobs", "1",
            "--calibration-drops", "3", "--out", out.string()};
  }
  static std::string command_line(const std::vector<std::string>& args) {
    std::string line;
    for (const auto& a : args) line += (line.empty() ? "" : " ") + a;
    return line;
  }
  static fs::path* dir_;
  static std::string* setup_failure_;
};
fs::path* KilledRuns::dir_ = nullptr;
std::string* KilledRuns::setup_failure_ = nullptr;

TEST_F(KilledRuns, FlattenKilledAtEachStageResumesToTheSameEpisode) {
  const auto whole = *dir_ / "flatten_whole";
  const auto ran = run_clothloop(command_line(flatten_args(whole)));
  ASSERT_EQ(ran.exit_code, 0) << ran.output;
  ASSERT_GE(lines_in(whole / "log.jsonl"), 2u) << "the kill points below need two iterations";

  const auto out = *dir_ / "flatten_killed";
  // Kill points: while the video is being written before the first log record; mid-episode
  // with one record logged; after the final state, while the flatness plot is drawn.
  const std::vector<std::pair<std::string, std::function<bool()>>> points{
      {"video being written, no log yet", [&] { return has_temporary(out, ".mp4") && !fs::exists(out / "log.jsonl"); }},
      {"one iteration logged", [&] { return lines_in(out / "log.jsonl") >= 1; }},
      {"final state written, summary not yet",
       [&] { return fs::exists(out / "final.ply") && !fs::exists(out / "summary.json"); }}};
  for (const auto& [label, ready] : points) {
    const pid_t pid = start_clothloop(flatten_args(out), *dir_ / "flatten.out");
    ASSERT_TRUE(kill_when(pid, ready)) << "never reached: " << label;
    expect_valid_files(out);
    EXPECT_FALSE(fs::exists(out / "summary.json")) << label << ": a killed episode looks finished";
  }
  const auto rerun = run_clothloop(command_line(flatten_args(out)));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  expect_valid_files(out);
  expect_no_temporaries(out);
  EXPECT_EQ(without_wall_times(whole / "log.jsonl"), without_wall_times(out / "log.jsonl"));
  EXPECT_EQ(summary_without_wall_time(whole / "summary.json"), summary_without_wall_time(out / "summary.json"));
  EXPECT_EQ(read_bytes(whole / "final.ply"), read_bytes(out / "final.ply"));
  EXPECT_EQ(read_bytes(whole / "episode.h5"), read_bytes(out / "episode.h5"));
  EXPECT_EQ(cv::VideoCapture((whole / "video.mp4").string()).get(cv::CAP_PROP_FRAME_COUNT),
            cv::VideoCapture((out / "video.mp4").string()).get(cv::CAP_PROP_FRAME_COUNT));
}

TEST_F(KilledRuns, AFinishedFolderRerunAndKilledNoLongerLooksFinished) {
  // A finished episode folder run again and killed half-way must not pair the old summary with
  // the new, partial log (bench would take it for a finished episode).
  const auto out = *dir_ / "flatten_again";
  ASSERT_EQ(run_clothloop(command_line(flatten_args(out))).exit_code, 0);
  ASSERT_TRUE(fs::exists(out / "summary.json"));
  fs::remove(out / "log.jsonl");
  const pid_t pid = start_clothloop(flatten_args(out), *dir_ / "flatten_again.out");
  ASSERT_TRUE(kill_when(pid, [&] { return lines_in(out / "log.jsonl") >= 1; }));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "report.md"));
  expect_valid_files(out);
}

TEST_F(KilledRuns, BenchKilledAtEachStageResumesToTheSameTables) {
  const auto whole = *dir_ / "bench_whole";
  const auto ran = run_clothloop(command_line(bench_args(whole)));
  ASSERT_EQ(ran.exit_code, 0) << ran.output;

  const auto out = *dir_ / "bench_killed";
  std::chrono::steady_clock::time_point started;
  const auto episode = [&](const char* method, const char* experiment) {
    return out / "episodes" / method / experiment;
  };
  // Kill points: calibrating (the suite has none; 3 drops take about a second); mid-episode
  // (the first has logged a record); between episodes (the first finished); mid-way through
  // the last; writing the tables and plots.
  const std::vector<std::pair<std::string, std::function<bool()>>> points{
      {"calibrating", [&] { return std::chrono::steady_clock::now() > started + std::chrono::milliseconds(300); }},
      {"mid-episode", [&] { return lines_in(episode("geometry", "exp1") / "log.jsonl") >= 1; }},
      {"between episodes", [&] { return fs::exists(episode("geometry", "exp1") / "report.md"); }},
      {"last episode", [&] { return fs::exists(episode("corner", "exp1") / "log.jsonl"); }},
      {"writing the tables", [&] { return fs::exists(out / "table1_rni.csv") && !fs::exists(out / "report.md"); }}};
  for (const auto& [label, ready] : points) {
    started = std::chrono::steady_clock::now();
    const pid_t pid = start_clothloop(bench_args(out), *dir_ / "bench.out");
    ASSERT_TRUE(kill_when(pid, ready)) << "never reached: " << label;
    expect_valid_files(out);
  }
  // An episode killed between its summary and its report (flatten writes them last, in
  // that order) is not finished.
  fs::remove(episode("corner", "exp1") / "report.md");
  const auto rerun = run_clothloop(command_line(bench_args(out)));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_TRUE(fs::exists(episode("corner", "exp1") / "report.md")) << "taken as finished without its report";
  expect_valid_files(out);
  expect_no_temporaries(out);
  for (const char* table : {"table1_rni.csv", "table2_stability.csv", "highest_flatness.csv", "table1_rni.md",
                            "table2_stability.md", "highest_flatness.md"})
    EXPECT_EQ(read_bytes(whole / table), read_bytes(out / table)) << table;
  EXPECT_EQ(read_bytes(whole / "calibration.json"), read_bytes(out / "calibration.json"));
  for (const char* e : {"geometry/exp1", "corner/exp1"})
    EXPECT_EQ(without_wall_times(whole / "episodes" / e / "log.jsonl"),
              without_wall_times(out / "episodes" / e / "log.jsonl")) << e;
}

TEST_F(KilledRuns, SuiteMakeKilledAtEachStageResumesToTheSameSuite) {
  const auto args = [&](const fs::path& out) {
    return std::vector<std::string>{"--quiet", "suite", "make", "--configs", "3", "--drops", "1-2", "--seed", "5",
                                    "--calibration-drops", "3", "--jobs", "1", "--scene", scene(), "--out",
                                    out.string()};
  };
  const auto whole = *dir_ / "suite_whole";
  const auto ran = run_clothloop(command_line(args(whole)));
  ASSERT_EQ(ran.exit_code, 0) << ran.output;

  const auto out = *dir_ / "suite_killed";
  // Kill points: calibrating (the first job, 3 drops); with one state made (one job at a time).
  const std::vector<std::pair<std::string, std::function<bool()>>> points{
      {"calibrating", [&] { return fs::exists(out / "manifest.json") && !fs::exists(out / "scene.calibration.json"); }},
      {"one state made", [&] { return fs::exists(out / "exp1.ply") && !fs::exists(out / "exp3.ply"); }}};
  for (const auto& [label, ready] : points) {
    const pid_t pid = start_clothloop(args(out), *dir_ / "suite.out");
    ASSERT_TRUE(kill_when(pid, ready)) << "never reached: " << label;
    expect_valid_files(out);
  }
  const auto rerun = run_clothloop(command_line(args(out)));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  expect_no_temporaries(out);
  for (const char* f : {"exp1.ply", "exp2.ply", "exp3.ply", "manifest.json", "scene.yaml", "scene.calibration.json"})
    EXPECT_EQ(read_bytes(whole / f), read_bytes(out / f)) << f;
}

}  // namespace
}  // namespace clothloop
