#include "crane/plan/task.h"

#include "crane/util/text.h"

#include <cmath>
#include <sstream>
#include <string>

namespace crane::plan {
namespace {


}  // namespace

double Task::distance_m() const { return std::abs(target_m - start_m); }
bool Task::travels() const { return distance_m() >= kMinTravelM; }
double Task::direction() const { return target_m < start_m ? -1.0 : 1.0; }

std::optional<Error> validate_task(const Task& task, const CraneLimits& limits) {
  const std::pair<const char*, double> fields[] = {
      {"start position", task.start_m},     {"target position", task.target_m},
      {"start cable", task.cable_start_m},  {"travel cable", task.cable_travel_m},
      {"end cable", task.cable_end_m},      {"speed limit", limits.trolley_speed_max_mps}};
  for (const auto& [name, value] : fields) {
    if (!std::isfinite(value)) {
      return Error{"not_finite", std::string(name) + " is not a finite number (" + text::number(value) + ")"};
    }
  }
  if (!(limits.trolley_speed_max_mps > 0.0)) {
    return Error{"bad_speed_limit",
                 "trolley speed limit must be > 0 m/s, got " + text::number(limits.trolley_speed_max_mps)};
  }
  if (!(limits.hoist_speed_max_mps > 0.0)) {
    return Error{"bad_speed_limit",
                 "hoist speed limit must be > 0 m/s, got " + text::number(limits.hoist_speed_max_mps)};
  }
  const std::pair<const char*, double> positions[] = {{"start position", task.start_m},
                                                      {"target position", task.target_m}};
  for (const auto& [name, value] : positions) {
    if (value < limits.rail_min_m || value > limits.rail_max_m) {
      return Error{"beyond_rail", std::string(name) + " " + text::number(value) + " m is outside the rail [" +
                                      text::number(limits.rail_min_m) + ", " +
                                      text::number(limits.rail_max_m) + "] m"};
    }
  }
  const std::pair<const char*, double> cables[] = {{"start cable", task.cable_start_m},
                                                   {"travel cable", task.cable_travel_m},
                                                   {"end cable", task.cable_end_m}};
  for (const auto& [name, value] : cables) {
    if (!(value > 0.0) || value < limits.cable_min_m || value > limits.cable_max_m) {
      std::string range = "(0";
      if (limits.cable_min_m > 0.0) range = "[" + text::number(limits.cable_min_m);
      return Error{"cable_out_of_range", std::string(name) + " " + text::number(value) +
                                             " m is outside the cable range " + range + ", " +
                                             text::number(limits.cable_max_m) + "] m"};
    }
  }
  return std::nullopt;
}

}  // namespace crane::plan
