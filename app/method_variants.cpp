#include "app/method_variants.h"

#include <algorithm>
#include <cctype>
#include <string_view>

#include "clothloop/core/errors.h"

namespace clothloop::app {
namespace {

bool allowed(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || std::string_view("_-+.=:").find(c) != std::string_view::npos;
}

std::vector<std::string> split_colons(const std::string& text) {
  std::vector<std::string> parts{""};
  for (char c : text) {
    if (c == ':') parts.emplace_back();
    else parts.back() += c;
  }
  return parts;
}

}  // namespace

MethodVariant parse_method_variant(const std::string& entry, const std::string& where) {
  if (entry.empty() || !std::all_of(entry.begin(), entry.end(), allowed) || entry.find("..") != std::string::npos)
    throw InputError(where + ": '" + entry + "' is not METHOD[:KEY=VALUE]... (letters, digits and _-+.=: only)");
  const std::vector<std::string> parts = split_colons(entry);
  const auto method = choice_named<PlannerMethod>(parts[0]);
  if (!method) throw InputError(where + ": '" + parts[0] + "' must be " + choice_names<PlannerMethod>());
  MethodVariant variant{entry, *method, {}};
  for (size_t k = 1; k < parts.size(); ++k) {
    const auto equals = parts[k].find('=');
    if (equals == std::string::npos || equals == 0 || parts[k].find('.') < equals)
      throw InputError(where + ": '" + entry + "': '" + parts[k] + "' is not KEY=VALUE with a planner key");
    variant.planner_sets.push_back("planner." + parts[k]);
  }
  return variant;
}

}  // namespace clothloop::app
