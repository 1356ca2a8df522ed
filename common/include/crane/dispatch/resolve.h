#pragma once
// A job request resolved against its crane and the plant: the one place that says what a
// request's 0 means (the plant's value), which numbers a request may ask for, and from where a
// plan starts. Every path that builds a job (a new request, a job restored from the store) or a
// plan request uses it.
//
//   request field     0 means                      otherwise
//   max_speed_mps     the crane's speed limit      (0, crane limit]       "bad_speed_limit"
//   alpha_s_per_rad   planner.alpha                (0, planner.alpha_max] "bad_alpha"
//   payload_mass_kg   the plant model's payload    (0, crane.payload_max_kg] "overload"
//   target_bridge_position_m  (no bridge) nothing  0                      "no_bridge"
//                     (a bridge) runway position 0 on the runway          "beyond_runway"
//   load_height_m     crane.load_height_m          [0, hoist height)      "bad_field"
//   from_location,    (both "") a move of          both names of the      "bad_order" (one of them),
//   to_location       coordinates                  plant's locations,     "unknown_location",
//                                                  reachable by the crane "unreachable_location",
//                                                  (job id <= 55 bytes)   "bad_job_id"
//   every number      -                            finite                 "not_finite"
// The speed-limit and α rules are the planner's own (plan::apply_overrides), so the dispatcher
// refuses exactly what a planner would.

#include "crane/config/plant_config.h"
#include "crane/dispatch/types.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/task.h"
#include "crane/util/expected.h"

namespace crane::dispatch {

/// A transport order resolved against the plant: its places and the two pendulums it moves.
struct ResolvedOrder {
  config::Location from, to;
  double load_height_m = 0.0;           ///< the load's (the job's, or crane.load_height_m)
  double hook_height_m = 0.0;           ///< the empty hook's (crane.hook.height_m)
  double hook_mass_kg = 0.1;            ///< the empty hook's (crane.hook.mass_kg)
  double hook_pendulum_offset_m = 0.0;  ///< the empty hook's pendulum: cable + this
};

struct ResolvedJob {
  double max_speed_mps = 0.0;    ///< the job's speed limit, or the crane's
  double alpha_s_per_rad = 0.0;  ///< the job's α, or planner.alpha
  double payload_mass_kg = 0.0;  ///< the job's payload, or the plant model's
  plan::CraneLimits limits;      ///< the crane's limits, with the job's speed limit
  /// A crane with a bridge: its runway and the bridge's speed limit (none: a one-axis crane).
  std::optional<plan::RunwayLimits> runway;
  /// From the hook to the load's lowest point: the job's load_height_m, or crane.load_height_m.
  double load_height_m = 0.0;
  /// A transport order (none: a move of coordinates).
  std::optional<ResolvedOrder> order;
};

/// An order's moves are named "<job id>/to_pick" and "<job id>/carry" at the planner and the
/// controller: its job id is at most this long [bytes].
inline constexpr std::size_t kOrderIdBytes = 55;

/// Resolves `request` for `crane` of `plant`; an Error (code and message) names what it asks
/// beyond the crane or the plant.
Expected<ResolvedJob> resolve(const JobRequest& request, const config::CraneConfig& crane,
                              const config::PlantConfig& plant);

/// The task of `request` from where the crane is (trolley at `trolley_m`, cable `cable_m`): a
/// crane measured a hair beyond a rail end or cable limit (within dispatcher.limit_slack_m)
/// starts from the limit itself.
plan::Task task_from(const JobRequest& request, double trolley_m, double cable_m, const plan::CraneLimits& limits,
                     double slack_m);
/// The bridge's start on the runway from where it is measured (`bridge_m`), as task_from does.
double bridge_start_from(double bridge_m, const plan::RunwayLimits& runway, double slack_m);

}  // namespace crane::dispatch
