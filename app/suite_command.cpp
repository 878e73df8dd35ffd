// `clothloop suite make`: a benchmark suite of any size (docs/benchmark.md "Suites of any
// size"): N crumpled initial states by grasp-and-drop (paper §4.1), their drops and seeds in a
// manifest, the scene and its calibration. Deterministic (configuration k depends only on the
// suite seed and k, so a larger N extends a suite), parallel (one process per state, as
// `bench`) and resumable (a state file is written atomically; existing ones are kept).
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <charconv>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "app/common_options.h"
#include "app/process_pool.h"
#include "app/seed_mixing.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "clothloop/core/scene.h"

namespace clothloop::app {
namespace {

namespace fs = std::filesystem;

struct DropRange {
  int low = 1, high = 5;
};

DropRange parse_drops(const std::string& text) {
  DropRange r;
  const auto dash = text.find('-');
  auto whole = [](std::string_view part, int& value) {
    const auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), value);
    return !part.empty() && error == std::errc() && end == part.data() + part.size();
  };
  const bool ok = dash == std::string::npos
                      ? whole(text, r.low) && (r.high = r.low, true)
                      : whole(std::string_view(text).substr(0, dash), r.low) &&
                            whole(std::string_view(text).substr(dash + 1), r.high);
  if (!ok || r.low < 0 || r.high > 20 || r.low > r.high)
    throw InputError("--drops: expected A-B (or A) with 0 ≤ A ≤ B ≤ 20, not '" + text + "'");
  return r;
}

/// Configuration k (1-based) of a suite: its crumpling seed and number of drops.
struct Configuration {
  int k = 0, drops = 0;
  std::uint64_t seed = 0;
};

Configuration configuration(std::uint64_t suite_seed, int k, const DropRange& drops) {
  const std::uint64_t seed = splitmix64(suite_seed ^ splitmix64(std::uint64_t(k)));
  return {k, drops.low + int(splitmix64(seed) % std::uint64_t(drops.high - drops.low + 1)), seed};
}

/// Writes `text` to `path`, or checks that the file there already holds it (a resumed suite
/// must be the same suite).
void write_or_match(const fs::path& path, const std::string& text, const std::string& what) {
  if (fs::exists(path)) {
    if (read_file(path) != text)
      throw InputError(path.string() + ": the folder holds a suite with a different " + what +
                       "; use another --out (or the same options as before)");
    return;
  }
  write_file_atomically(path, text);
}

/// A manifest field; null when absent (e.g. until_flatness of a suite made without it).
nlohmann::json field(const nlohmann::json& manifest, const char* key) {
  return manifest.contains(key) ? manifest[key] : nlohmann::json();
}

/// The crumple report of configuration k (`crumple --report`), beside its state.
std::string report_name(int k) { return fmt::format("exp{}.crumple.json", k); }

}  // namespace

void add_suite_command(CLI::App& app, const GlobalOptions& global) {
  auto* suite = app.add_subcommand("suite", "Benchmark suites");
  suite->require_subcommand(1);
  auto* cmd = suite->add_subcommand("make", "Make a suite of N crumpled initial states, its manifest, scene and "
                                            "calibration (deterministic, parallel, resumable)");
  auto configs = std::make_shared<int>(0);
  auto drops = std::make_shared<std::string>("1-5");
  auto seed = std::make_shared<std::uint64_t>(1);
  auto out = std::make_shared<std::string>();
  auto scene_path = std::make_shared<std::string>();
  auto backend = std::make_shared<std::string>();
  auto jobs = std::make_shared<int>(int(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN))));
  auto calibration_drops = std::make_shared<int>(20);
  cmd->add_option("--configs", *configs, "Number of initial states")->required()->check(CLI::Range(1, 100000));
  cmd->add_option("--drops", *drops, "Grasp-and-drops per state: a range A-B drawn per state, or one number")
      ->capture_default_str();
  cmd->add_option("--seed", *seed, "Suite seed (each state's own seed is derived from it)")
      ->capture_default_str()->check(seed_value());
  cmd->add_option("--out", *out, "Suite folder")->required();
  add_scene_option(cmd, *scene_path);
  add_backend_option(cmd, *backend);
  cmd->add_option("--jobs", *jobs, "States made in parallel (default: one per core)")->check(CLI::Range(1, 64));
  cmd->add_option("--calibration-drops", *calibration_drops, "Grasp-and-drops of the calibration's crumpled value")
      ->capture_default_str()->check(CLI::Range(1, 100));
  auto until = std::make_shared<double>(-1);
  auto max_drops = std::make_shared<int>(20);
  add_until_flatness_options(cmd, *until, *max_drops, "each state's cloth");
  cmd->callback([=, &global] {
    configure_logging(global);
    const DropRange range = parse_drops(*drops);
    const fs::path dir = *out;
    refuse_overwriting_inputs({*scene_path}, {}, {dir});
    // The suite's scene: the given file's text, or the embedded default's; checked by loading.
    const std::string scene_text = scene_path->empty() ? default_scene_yaml() : read_file(*scene_path);
    load_scene_option(*scene_path, *backend);
    fs::create_directories(dir);
    write_or_match(dir / "scene.yaml", scene_text, "scene");

    const bool filtered = *until >= 0;
    if (filtered && *max_drops < range.high)
      throw InputError(fmt::format("--max-drops ({}) is below the largest of --drops ({})", *max_drops, range.high));
    nlohmann::json manifest{{"seed", *seed}, {"drops", fmt::format("{}-{}", range.low, range.high)},
                            {"backend", *backend}, {"calibration_drops", *calibration_drops}};
    if (filtered) {
      manifest["until_flatness"] = *until;
      manifest["max_drops"] = *max_drops;
    }
    std::vector<ProcessJob> work;
    const std::string scene = (dir / "scene.yaml").string();
    auto with_backend = [&](std::vector<std::string> args) {
      if (!backend->empty()) args.insert(args.end(), {"--backend", *backend});
      return args;
    };
    for (int k = 1; k <= *configs; ++k) {
      const Configuration c = configuration(*seed, k, range);
      const std::string state = fmt::format("exp{}.ply", k);
      manifest["states"].push_back({{"state", state}, {"drops", c.drops}, {"seed", c.seed}});
      if (fs::exists(dir / state)) continue;
      std::vector<std::string> args{"--quiet", "crumple", "--scene", scene, "--drops", std::to_string(c.drops),
                                    "--seed", std::to_string(c.seed), "--out", (dir / state).string()};
      if (filtered)
        args.insert(args.end(), {"--until-flatness", fmt::format("{}", *until), "--max-drops",
                                 std::to_string(*max_drops), "--report", (dir / report_name(k)).string()});
      work.push_back({with_backend(args), "state " + state});
    }
    // The manifest's header must match an earlier run's; its state list may grow (a larger N
    // extends the suite with the same first states).
    const fs::path manifest_path = dir / "manifest.json";
    if (fs::exists(manifest_path)) {
      nlohmann::json before = nlohmann::json::parse(read_file(manifest_path), nullptr, false);
      if (before.is_discarded() || !before.is_object())
        throw InputError(manifest_path.string() + ": not a valid suite manifest");
      for (const char* key : {"seed", "drops", "backend", "calibration_drops", "until_flatness", "max_drops"})
        if (field(before, key) != field(manifest, key))
          throw InputError(manifest_path.string() + ": field '" + key + "' differs from this run's (" +
                           field(before, key).dump() + " there, " + field(manifest, key).dump() +
                           " here); use another --out");
      if (before["states"].size() > manifest["states"].size())
        throw InputError(manifest_path.string() + ": the suite has " + std::to_string(before["states"].size()) +
                         " states; --configs must be at least that");
    }
    write_file_atomically(manifest_path, manifest.dump(2) + "\n");
    // The calibration (the longest job: many drops) first, beside the states; before them when
    // the states are measured against it (--until-flatness).
    const bool calibrated = fs::exists(dir / "scene.calibration.json");
    spdlog::info("suite make: {} states, {} to make{}, {} jobs", *configs, work.size(),
                 calibrated ? "" : " (with the calibration)", *jobs);
    std::vector<ProcessJob> calibration;
    if (!calibrated)
      calibration.push_back({with_backend({"--quiet", "calibrate", "--scene", scene, "--drops",
                                           std::to_string(*calibration_drops)}),
                             "calibration"});
    if (filtered) {
      if (run_process_pool(calibration, *jobs) > 0) throw std::runtime_error("the calibration failed; rerun to retry");
    } else {
      work.insert(work.begin(), calibration.begin(), calibration.end());
    }
    const int failures = run_process_pool(work, *jobs);
    if (failures > 0) throw std::runtime_error(std::to_string(failures) + " jobs failed; rerun to retry them");
    if (filtered) {
      // Each state's drops in all and its first image's reading, from the crumple reports.
      for (int k = 1; k <= *configs; ++k) {
        const fs::path path = dir / report_name(k);
        const nlohmann::json report = nlohmann::json::parse(read_file(path), nullptr, false);
        if (report.is_discarded() || !report.contains("drops") || !report.contains("first_image"))
          throw InputError(path.string() + ": not a crumple report (delete it and exp" + std::to_string(k) +
                           ".ply, then rerun)");
        nlohmann::json& entry = manifest["states"][size_t(k - 1)];
        entry["drops_made"] = report["drops"];
        entry["first_image_global_flatness"] = report["first_image"]["global"]["normalised"];
        entry["reached"] = report["reached"];
      }
      write_file_atomically(manifest_path, manifest.dump(2) + "\n");
    }
    spdlog::info("suite make: {} ready (bench --suite {})", dir.string(), dir.string());
  });
}

}  // namespace clothloop::app
