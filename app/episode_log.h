// The episode log (docs/design.md "File formats"): one typed record per iteration, written to
// and read from log.jsonl (one JSON object a line) here and nowhere else.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/pull_outcome.h"
#include "clothloop/core/scene.h"
#include "clothloop/perception/wrinkle.h"
#include "clothloop/planner/planner.h"
#include "clothloop/sim/state_report.h"

namespace clothloop::app {

/// Wall-clock seconds of one iteration's stages; execute and settle only when a pull ran.
struct StageTimes {
  double render = 0, perceive = 0, plan = 0;
  std::optional<double> execute, settle;
  double total() const { return render + perceive + plan + execute.value_or(0) + settle.value_or(0); }
};

/// The pull an iteration chose, as logged (the image end point of the pull is not logged).
struct LoggedAction {
  Action action;  ///< grasp_px, grasp_xy (m, world), direction, force (N), distance (m), rank
  PullMode mode = PullMode::drag;
};

/// One pull the look-ahead planner tried (app/lookahead.h, issue 15 item 3) and what the
/// simulator said it would do.
struct LookaheadCandidate {
  Action action;                      ///< the pull tried: method lookahead, its wrinkle_rank, scaled size
  double distance_factor = 1.0;       ///< its size over the geometry heuristic's pull for that wrinkle
  std::optional<Flatness> predicted;  ///< perceived flatness after it settled; none: the simulator failed
  double coverage_mesh = 0;           ///< ground-truth coverage after it (ratio to the flat area)
  std::optional<std::string> error;   ///< the SimulationError that ended it (such a candidate is never chosen)
};

/// What one look-ahead decision tried and which pull it executed, so a log shows why.
struct LookaheadDecision {
  std::vector<LookaheadCandidate> candidates;  ///< top-K wrinkles × distance factors, in that order
  int chosen = -1;                             ///< index of the executed candidate; −1: none
  int threads = 1;                             ///< threads that simulated the candidates
  double cpu_s = 0;                            ///< process CPU time of the decision (s, every thread)
};

/// One iteration of an episode: what perception measured, the state, the pull and its outcome.
struct EpisodeRecord {
  int iteration = 0;
  Flatness flatness;                       ///< of the observation before the pull
  double coverage_mesh = 0;                ///< ground truth from the simulated mesh
  StateReport state;                       ///< the simulated state before the pull
  int wrinkles = 0;                        ///< wrinkles perception found
  std::optional<LoggedAction> action;      ///< none: the episode halted here
  std::optional<double> drag_distance_m;   ///< drag mode: the distance executed (m, table-limited)
  std::optional<bool> settled;             ///< after the pull: did the cloth settle in time
  std::optional<std::string> error;        ///< the pull failed in the simulator (episode ends)
  std::optional<PullOutcome> outcome;      ///< what the pull did (none: no pull, or it failed)
  std::optional<LookaheadDecision> lookahead;  ///< method lookahead: what it tried
  double sim_time_s = 0;                   ///< simulated time after the iteration (s)
  StageTimes wall_s;
};

/// The JSON object of a record (one line of log.jsonl), and back. from_json throws
/// InputError("<where>: <field>: ...") for a missing or mistyped field.
nlohmann::json record_json(const EpisodeRecord& record);
EpisodeRecord record_from_json(const nlohmann::json& json, const std::string& where);

/// The pulls of an episode's log, counted by effect (pull_outcome.h).
PullTally tally_pulls(const std::vector<EpisodeRecord>& log);

/// Writes log.jsonl atomically: every record, one a line.
void write_episode_log(const std::filesystem::path& path, const std::vector<EpisodeRecord>& log);

/// Reads log.jsonl back. A missing file, a line that is not JSON or a record with a missing or
/// mistyped field throws InputError naming the file and line (exit code 2).
std::vector<EpisodeRecord> read_episode_log(const std::filesystem::path& path);

/// {"raw": r, "normalised": n | null} per index, as perception_json writes it, and back.
Flatness flatness_from_json(const nlohmann::json& json, const std::string& where);

}  // namespace clothloop::app
