#include "app/episode_log.h"

#include <fstream>

#include "app/json_fields.h"
#include "app/state_report_json.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "clothloop/perception/perception_json.h"

namespace clothloop::app {
namespace {

using nlohmann::json;

json pair(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }

json action_json(const LoggedAction& logged) {
  const Action& a = logged.action;
  json out = {{"method", std::string(name_of(a.method))},
          {"mode", std::string(name_of(logged.mode))},
          {"grasp_px", pair(a.grasp_px)},
          {"grasp_xy", pair(a.grasp_xy)},
          {"direction", pair(a.direction)},
          {"force_n", a.force},
          {"distance_m", a.distance},
          {"wrinkle_rank", a.wrinkle_rank}};
  if (a.lift) out["lift_m"] = *a.lift;
  return out;
}

FlatnessValue flatness_value(const json& value, const std::string& where) {
  const Fields f(value, where);
  return {f.get<double>("raw"), f.optional<double>("normalised")};
}

LoggedAction action_from_json(const json& value, const std::string& where) {
  const Fields f(value, where);
  LoggedAction logged;
  Action& a = logged.action;
  a.method = f.choice<PlannerMethod>("method");
  logged.mode = f.choice<PullMode>("mode");
  a.grasp_px = f.vector2("grasp_px");
  a.grasp_xy = f.vector2("grasp_xy");
  a.direction = f.vector2("direction");
  a.force = f.get<double>("force_n");
  a.distance = f.get<double>("distance_m");
  a.wrinkle_rank = f.get<int>("wrinkle_rank");
  a.lift = f.optional<double>("lift_m");
  return logged;
}

StateReport state_from_json(const json& value, const std::string& where) {
  const Fields f(value, where);
  StateReport r;
  r.nodes = f.get<int>("nodes");
  r.faces = f.get<int>("faces");
  r.intersecting_triangle_pairs = f.get<int>("intersecting_triangle_pairs");
  r.max_strain = f.get<double>("max_strain");
  r.max_strain_signed = f.get<double>("max_strain_signed");
  // Logs written before 2026-12-18 have none of these four; their records read 0 for them.
  r.max_stretch = f.optional<double>("max_stretch").value_or(0.0);
  r.max_compression = f.optional<double>("max_compression").value_or(0.0);
  r.stretched_links = f.optional<int>("stretched_links").value_or(0);
  r.compressed_links = f.optional<int>("compressed_links").value_or(0);
  r.max_speed = f.get<double>("max_speed_m_s");
  r.mean_speed = f.get<double>("mean_speed_m_s");
  return r;
}

json outcome_json(const PullOutcome& o) {
  json out = {{"change", o.change ? flatness_json(*o.change) : json()}, {"grasp_travel_m", pair(o.grasp_travel)}};
  if (o.grasp_error_m) out["grasp_error_m"] = *o.grasp_error_m;
  return out;
}

PullOutcome outcome_from_json(const json& value, const std::string& where) {
  const Fields f(value, where);
  PullOutcome o;
  if (f.has("change")) o.change = flatness_from_json(f.at("change"), where + ": change");
  o.grasp_travel = f.vector2("grasp_travel_m");
  o.grasp_error_m = f.optional<double>("grasp_error_m");
  return o;
}

json lookahead_json(const LookaheadDecision& d, PullMode mode) {
  json candidates = json::array();
  for (const LookaheadCandidate& c : d.candidates) {
    json out = {{"action", action_json(LoggedAction{c.action, mode})},
                {"distance_factor", c.distance_factor},
                {"predicted", c.predicted ? flatness_json(*c.predicted) : json()},
                {"coverage_mesh", c.coverage_mesh}};
    if (c.error) out["error"] = *c.error;
    candidates.push_back(out);
  }
  return {{"chosen", d.chosen}, {"threads", d.threads}, {"cpu_s", d.cpu_s}, {"candidates", candidates}};
}

LookaheadDecision lookahead_from_json(const json& value, const std::string& where) {
  const Fields f(value, where);
  LookaheadDecision d;
  d.chosen = f.get<int>("chosen");
  d.threads = f.get<int>("threads");
  d.cpu_s = f.get<double>("cpu_s");
  const json& candidates = f.at("candidates");
  if (!candidates.is_array()) throw InputError(where + ": candidates: must be an array");
  for (size_t k = 0; k < candidates.size(); ++k) {
    const std::string at = where + ": candidates[" + std::to_string(k) + "]";
    const Fields c(candidates[k], at);
    LookaheadCandidate candidate;
    candidate.action = action_from_json(c.at("action"), at + ": action").action;
    candidate.distance_factor = c.get<double>("distance_factor");
    if (c.has("predicted")) candidate.predicted = flatness_from_json(c.at("predicted"), at + ": predicted");
    candidate.coverage_mesh = c.get<double>("coverage_mesh");
    candidate.error = c.optional<std::string>("error");
    d.candidates.push_back(candidate);
  }
  if (d.chosen < -1 || d.chosen >= int(d.candidates.size()))
    throw InputError(where + ": chosen: must be -1 or the index of a candidate");
  return d;
}

StageTimes times_from_json(const json& value, const std::string& where) {
  const Fields f(value, where);
  return {f.get<double>("render"), f.get<double>("perceive"), f.get<double>("plan"), f.optional<double>("execute"),
          f.optional<double>("settle")};
}

}  // namespace

Flatness flatness_from_json(const json& value, const std::string& where) {
  const Fields f(value, where);
  Flatness flatness;
  flatness.global = flatness_value(f.at("global"), where + ".global");
  if (f.has("local")) flatness.local = flatness_value(f.at("local"), where + ".local");
  flatness.coverage = flatness_value(f.at("coverage"), where + ".coverage");
  return flatness;
}

json record_json(const EpisodeRecord& r) {
  json wall = {{"render", r.wall_s.render}, {"perceive", r.wall_s.perceive}, {"plan", r.wall_s.plan}};
  if (r.wall_s.execute) wall["execute"] = *r.wall_s.execute;
  if (r.wall_s.settle) wall["settle"] = *r.wall_s.settle;
  json out = {{"iteration", r.iteration},
              {"flatness", flatness_json(r.flatness)},
              {"coverage_mesh", r.coverage_mesh},
              {"state", state_report_json(r.state)},
              {"wrinkles", r.wrinkles},
              {"action", r.action ? action_json(*r.action) : json()},
              {"sim_time_s", r.sim_time_s},
              {"wall_s", wall}};
  if (r.drag_distance_m) out["drag_distance_m"] = *r.drag_distance_m;
  if (r.settled) out["settled"] = *r.settled;
  if (r.error) out["error"] = *r.error;
  if (r.outcome) out["outcome"] = outcome_json(*r.outcome);
  if (r.lookahead) out["lookahead"] = lookahead_json(*r.lookahead, r.action ? r.action->mode : PullMode::drag);
  return out;
}

EpisodeRecord record_from_json(const json& value, const std::string& where) {
  const Fields f(value, where);
  EpisodeRecord r;
  r.iteration = f.get<int>("iteration");
  r.flatness = flatness_from_json(f.at("flatness"), where + ": flatness");
  r.coverage_mesh = f.get<double>("coverage_mesh");
  r.state = state_from_json(f.at("state"), where + ": state");
  r.wrinkles = f.get<int>("wrinkles");
  if (f.has("action")) r.action = action_from_json(f.at("action"), where + ": action");
  r.drag_distance_m = f.optional<double>("drag_distance_m");
  r.settled = f.optional<bool>("settled");
  r.error = f.optional<std::string>("error");
  if (f.has("outcome")) r.outcome = outcome_from_json(f.at("outcome"), where + ": outcome");
  if (f.has("lookahead")) r.lookahead = lookahead_from_json(f.at("lookahead"), where + ": lookahead");
  r.sim_time_s = f.get<double>("sim_time_s");
  r.wall_s = times_from_json(f.at("wall_s"), where + ": wall_s");
  return r;
}

PullTally tally_pulls(const std::vector<EpisodeRecord>& log) {
  PullTally tally;
  for (const auto& record : log)
    if (record.outcome) tally.add(*record.outcome);
  return tally;
}

void write_episode_log(const std::filesystem::path& path, const std::vector<EpisodeRecord>& log) {
  std::string text;
  for (const auto& record : log) text += record_json(record).dump() + "\n";
  write_file_atomically(path, text);
}

std::vector<EpisodeRecord> read_episode_log(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string() + ": missing episode log");
  std::vector<EpisodeRecord> log;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    const std::string where = path.string() + ":" + std::to_string(++line_number);
    json value;
    try {
      value = json::parse(line);
    } catch (const json::parse_error& e) {
      throw InputError(where + ": not a JSON record (" + e.what() + ")");
    }
    log.push_back(record_from_json(value, where));
  }
  return log;
}

}  // namespace clothloop::app
