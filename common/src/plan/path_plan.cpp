#include "crane/plan/path_plan.h"

#include <algorithm>
#include <cmath>

#include "crane/util/text.h"

namespace crane::plan {

Expected<PathPlan> plan_path(const PlanarTask& task, const CraneLimits& trolley, const RunwayLimits& runway,
                             const PlannerSettings& settings) {
  for (double v : {task.start_x_m, task.start_y_m, task.target_x_m, task.target_y_m}) {
    if (!std::isfinite(v)) return Error{"not_finite", "positions must be finite numbers, got " + text::number(v)};
  }
  for (double y : {task.start_y_m, task.target_y_m}) {
    if (y < runway.runway_min_m || y > runway.runway_max_m) {
      return Error{"beyond_runway", "bridge position " + text::number(y) + " m is outside the runway [" +
                                        text::number(runway.runway_min_m) + ", " +
                                        text::number(runway.runway_max_m) + "] m"};
    }
  }
  if (!(runway.bridge_speed_max_mps > 0.0) || !std::isfinite(runway.bridge_speed_max_mps)) {
    return Error{"bad_speed_limit", "the bridge's speed limit must be a finite number > 0 m/s, got " +
                                        text::number(runway.bridge_speed_max_mps)};
  }
  const double dx = task.target_x_m - task.start_x_m, dy = task.target_y_m - task.start_y_m;
  const double length = std::hypot(dx, dy);
  // A move without travel (hoist only) keeps the heading of the rail.
  const double c = length > 0.0 ? dx / length : 1.0, s = length > 0.0 ? dy / length : 0.0;
  const double vx = std::abs(c) > 0.0 ? trolley.trolley_speed_max_mps / std::abs(c) : CraneLimits::kNone;
  const double vy = std::abs(s) > 0.0 ? runway.bridge_speed_max_mps / std::abs(s) : CraneLimits::kNone;
  CraneLimits path = trolley;
  path.trolley_speed_max_mps = std::min(vx, vy);
  // The path's own coordinate s runs from 0 to D; the rail check is the trolley's, on x.
  for (double x : {task.start_x_m, task.target_x_m}) {
    if (x < trolley.rail_min_m || x > trolley.rail_max_m) {
      return Error{"beyond_rail", "trolley position " + text::number(x) + " m is outside the rail [" +
                                      text::number(trolley.rail_min_m) + ", " + text::number(trolley.rail_max_m) +
                                      "] m"};
    }
  }
  path.rail_min_m = -CraneLimits::kNone;
  path.rail_max_m = CraneLimits::kNone;
  Task along;
  along.start_m = 0.0;
  along.target_m = length;
  along.cable_start_m = task.cable_start_m;
  along.cable_travel_m = task.cable_travel_m;
  along.cable_end_m = task.cable_end_m;
  along.pendulum_offset_m = task.pendulum_offset_m;
  auto planned = plan_move(along, path, settings);
  if (!planned) return planned.error();
  Trajectory trajectory = make_trajectory(along, planned.value());
  return PathPlan(task, std::move(planned).value(), std::move(trajectory), c, s, length, path.trolley_speed_max_mps);
}

PlanarSample PathPlan::at(double time_s) const {
  const TrajectorySample p = trajectory_.at(time_s);
  PlanarSample out;
  out.time_s = p.time_s;
  out.x_m = task_.start_x_m + p.x_m * cos_;
  out.xd_mps = p.xd_mps * cos_;
  out.xdd_mps2 = p.xdd_mps2 * cos_;
  out.y_m = task_.start_y_m + p.x_m * sin_;
  out.yd_mps = p.xd_mps * sin_;
  out.ydd_mps2 = p.xdd_mps2 * sin_;
  out.swing_rad = p.theta_rad;
  out.theta_x_rad = std::atan(cos_ * std::tan(p.theta_rad));
  out.theta_y_rad = std::asin(std::clamp(sin_ * std::sin(p.theta_rad), -1.0, 1.0));
  out.cable_m = p.cable_m;
  out.cabled_mps = p.cabled_mps;
  out.cabledd_mps2 = p.cabledd_mps2;
  return out;
}

}  // namespace crane::plan
