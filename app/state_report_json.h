// The JSON form of a StateReport, as `clothloop inspect --json` writes it and every episode
// log record carries it ("state").
#pragma once

#include <nlohmann/json.hpp>

#include "clothloop/sim/state_report.h"

namespace clothloop::app {

inline nlohmann::json state_report_json(const StateReport& r) {
  return {{"nodes", r.nodes},
          {"faces", r.faces},
          {"intersecting_triangle_pairs", r.intersecting_triangle_pairs},
          {"max_strain", r.max_strain},
          {"max_strain_signed", r.max_strain_signed},
          {"max_stretch", r.max_stretch},
          {"max_compression", r.max_compression},
          {"stretched_links", r.stretched_links},
          {"compressed_links", r.compressed_links},
          {"max_speed_m_s", r.max_speed},
          {"mean_speed_m_s", r.mean_speed}};
}

}  // namespace clothloop::app
