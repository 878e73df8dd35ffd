#include "app/physical_checks_json.h"

#include "app/json_fields.h"

namespace clothloop::app {

using nlohmann::json;

json checks_json(const PhysicalChecks& c) {
  return {{"backend", std::string(name_of(c.backend))},
          {"rest", {{"settled", c.rest.settled}, {"settle_time_s", c.rest.settle_time_s},
                    {"lowest_mm", c.rest.lowest_mm}, {"highest_mm", c.rest.highest_mm}, {"strain", c.rest.strain}}},
          {"friction", {{"expected_acceleration", c.friction.expected_acceleration},
                        {"measured_acceleration", c.friction.measured_acceleration},
                        {"relative_error", c.friction.relative_error},
                        {"stick_travel_mm", c.friction.stick_travel_mm}}},
          {"fold", {{"intersecting_triangle_pairs", c.fold.intersecting_triangle_pairs},
                    {"compared_nodes", c.fold.compared_nodes}, {"upper_layer_above", c.fold.upper_layer_above}}},
          {"drag", {{"target_error_mm", c.drag.target_error_mm}, {"peak_strain", c.drag.peak_strain},
                    {"final_strain", c.drag.final_strain}}},
          {"ms_per_step", c.ms_per_step},
          {"wall_s", c.wall_s}};
}

PhysicalChecks checks_from_json(const json& value, const std::string& where) {
  const Fields f(value, where);
  PhysicalChecks c;
  c.backend = f.choice<SimBackend>("backend");
  const Fields rest(f.at("rest"), where + ": rest");
  c.rest = {rest.get<bool>("settled"), rest.get<double>("settle_time_s"), rest.get<double>("lowest_mm"),
            rest.get<double>("highest_mm"), rest.get<double>("strain")};
  const Fields friction(f.at("friction"), where + ": friction");
  c.friction = {friction.get<double>("expected_acceleration"), friction.get<double>("measured_acceleration"),
                friction.get<double>("relative_error"), friction.get<double>("stick_travel_mm")};
  const Fields fold(f.at("fold"), where + ": fold");
  c.fold = {fold.get<int>("intersecting_triangle_pairs"), fold.get<int>("compared_nodes"),
            fold.get<double>("upper_layer_above")};
  const Fields drag(f.at("drag"), where + ": drag");
  c.drag = {drag.get<double>("target_error_mm"), drag.get<double>("peak_strain"), drag.get<double>("final_strain")};
  c.ms_per_step = f.get<double>("ms_per_step");
  c.wall_s = f.get<double>("wall_s");
  return c;
}

}  // namespace clothloop::app
