// Method variants of a benchmark (`bench --methods geometry,geometry:pull_sizing=slack`): a
// planner method with some of its planner settings changed, run on the same states as the
// others, so the paired statistics compare the settings (an ablation).
#pragma once

#include <string>
#include <vector>

#include "clothloop/core/scene.h"

namespace clothloop::app {

/// A `--methods` entry "METHOD[:KEY=VALUE]...": KEYs are planner keys (planner.KEY in the
/// scene). The whole entry is the variant's name in tables, plots and episode folders.
struct MethodVariant {
  std::string name;                        ///< the entry as written, e.g. "geometry:pull_sizing=slack"
  PlannerMethod method = PlannerMethod::geometry;
  std::vector<std::string> planner_sets;   ///< "planner.KEY=VALUE", for `flatten --set`
};

/// Parses one entry; InputError naming `where` for an unknown method, a malformed setting, or
/// characters that cannot be part of a folder name or a table cell (allowed: letters, digits,
/// '_', '-', '+', '.', '=', ':').
MethodVariant parse_method_variant(const std::string& entry, const std::string& where);

}  // namespace clothloop::app
