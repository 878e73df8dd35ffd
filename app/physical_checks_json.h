// The JSON form of the simulator's physical checks (`compare`'s checks_<backend>.json), and
// back: a finished check is read back as typed PhysicalChecks, a corrupt file is bad input.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "clothloop/sim/physical_checks.h"

namespace clothloop::app {

nlohmann::json checks_json(const PhysicalChecks& checks);

/// Throws InputError("<where>: <field>: ...") for a missing or mistyped field.
PhysicalChecks checks_from_json(const nlohmann::json& json, const std::string& where);

}  // namespace clothloop::app
