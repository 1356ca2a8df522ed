#include "crane/dispatch/resolve.h"

#include <cmath>
#include <utility>

#include "crane/plan/planner.h"
#include "crane/util/text.h"

namespace crane::dispatch {
namespace {

/// A measured position as a planning start: a hair beyond a limit starts from the limit.
double onto_range(double value, double lo, double hi, double slack_m) {
  if (value < lo && value > lo - slack_m) return lo;
  if (value > hi && value < hi + slack_m) return hi;
  return value;
}

}  // namespace

/// The places of an order and its two pendulums (resolve()'s table).
static Expected<ResolvedOrder> resolve_order(const JobRequest& r, const config::CraneConfig& crane,
                                             const config::PlantConfig& plant, double load_height_m) {
  if (r.from_location.empty() || r.to_location.empty()) {
    return Error{"bad_order", std::string("an order names both locations: ") +
                                  (r.from_location.empty() ? "from_location" : "to_location") + " is empty"};
  }
  if (r.job_id.size() > kOrderIdBytes) {
    return Error{"bad_job_id", "an order's job id is at most " + std::to_string(kOrderIdBytes) +
                                   " bytes (its moves are named '<id>/to_pick' and '<id>/carry'), got " +
                                   std::to_string(r.job_id.size())};
  }
  ResolvedOrder order;
  for (const auto& [name, place] : {std::pair{&r.from_location, &order.from}, std::pair{&r.to_location, &order.to}}) {
    const config::Location* location = plant.floor.find(*name);
    if (location == nullptr) {
      std::string known;
      for (const auto& l : plant.floor.locations) known += (known.empty() ? "'" : ", '") + l.name + "'";
      return Error{"unknown_location", "location '" + *name + "' is not a place of this plant (known: " +
                                           (known.empty() ? std::string("none") : known) + ")"};
    }
    if (auto why = config::unreachable(*location, crane)) {
      return Error{"unreachable_location", "crane '" + crane.id + "' cannot reach location '" + *name + "': " + *why};
    }
    *place = *location;
  }
  order.load_height_m = load_height_m;
  order.hook_height_m = crane.hook.height_m;
  order.hook_mass_kg = crane.hook.mass_kg;
  order.hook_pendulum_offset_m = crane.hook.pendulum_offset_m;
  return order;
}

Expected<ResolvedJob> resolve(const JobRequest& r, const config::CraneConfig& crane,
                              const config::PlantConfig& plant) {
  const std::pair<const char*, double> numbers[] = {{"target_position_m", r.target_position_m},
                                                    {"cable_travel_m", r.cable_travel_m},
                                                    {"cable_drop_m", r.cable_drop_m},
                                                    {"max_speed_mps", r.max_speed_mps},
                                                    {"alpha_s_per_rad", r.alpha_s_per_rad},
                                                    {"payload_mass_kg", r.payload_mass_kg},
                                                    {"target_bridge_position_m", r.target_bridge_position_m},
                                                    {"load_height_m", r.load_height_m}};
  for (const auto& [name, value] : numbers) {
    if (!std::isfinite(value)) {
      return Error{"not_finite", std::string(name) + " must be a finite number, got " + text::number(value)};
    }
  }
  ResolvedJob job;
  job.limits = crane.limits;
  plan::PlannerSettings settings = plant.planner;
  plan::JobOverrides overrides;
  if (r.max_speed_mps != 0.0) overrides.vmax_mps = r.max_speed_mps;
  if (r.alpha_s_per_rad != 0.0) overrides.alpha = r.alpha_s_per_rad;
  if (auto error = plan::apply_overrides(overrides, job.limits, settings, true)) {
    error->message += error->code == "bad_alpha" ? " (0 = the plant's planner.alpha)" : " (0 = the crane's limit)";
    return *error;
  }
  job.max_speed_mps = job.limits.trolley_speed_max_mps;
  job.alpha_s_per_rad = settings.alpha;
  if (r.payload_mass_kg < 0.0 || r.payload_mass_kg > crane.payload_max_kg) {
    return Error{"overload", "payload_mass_kg must be at most " + text::number(crane.payload_max_kg) +
                                 " kg (crane.payload_max_kg, the rated load; 0 = the plant model's payload), got " +
                                 text::number(r.payload_mass_kg)};
  }
  job.payload_mass_kg = r.payload_mass_kg > 0.0 ? r.payload_mass_kg : plant.model.payload_mass_kg;
  if (r.load_height_m < 0.0) {
    return Error{"bad_field", "load_height_m must be >= 0 (0 = the crane's crane.load_height_m), got " +
                                  text::number(r.load_height_m)};
  }
  job.load_height_m = r.load_height_m > 0.0 ? r.load_height_m : crane.load_height_m;
  if (r.is_order()) {
    auto order = resolve_order(r, crane, plant, job.load_height_m);
    if (!order) return order.error();
    job.order = order.value();
    if (crane.bridge) job.runway = crane.bridge->runway;
    return job;
  }
  if (!crane.bridge) {
    if (r.target_bridge_position_m != 0.0) {
      return Error{"no_bridge", "crane '" + crane.id + "' has no bridge: target_bridge_position_m must be 0, got " +
                                    text::number(r.target_bridge_position_m)};
    }
    return job;
  }
  job.runway = crane.bridge->runway;
  if (r.target_bridge_position_m < job.runway->runway_min_m || r.target_bridge_position_m > job.runway->runway_max_m) {
    return Error{"beyond_runway", "target_bridge_position_m " + text::number(r.target_bridge_position_m) +
                                      " m is outside the runway [" + text::number(job.runway->runway_min_m) + ", " +
                                      text::number(job.runway->runway_max_m) + "] m of crane '" + crane.id + "'"};
  }
  return job;
}

plan::Task task_from(const JobRequest& r, double trolley_m, double cable_m, const plan::CraneLimits& limits,
                     double slack_m) {
  plan::Task task;
  task.start_m = onto_range(trolley_m, limits.rail_min_m, limits.rail_max_m, slack_m);
  task.cable_start_m = onto_range(cable_m, limits.cable_min_m, limits.cable_max_m, slack_m);
  task.target_m = r.target_position_m;
  task.cable_travel_m = r.cable_travel_m;
  task.cable_end_m = r.cable_drop_m;
  return task;
}

double bridge_start_from(double bridge_m, const plan::RunwayLimits& runway, double slack_m) {
  return onto_range(bridge_m, runway.runway_min_m, runway.runway_max_m, slack_m);
}

}  // namespace crane::dispatch
