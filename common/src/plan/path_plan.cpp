#include "crane/plan/path_plan.h"

#include <algorithm>
#include <cmath>
#include <utility>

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
  CraneLimits path = trolley;
  path.trolley_speed_max_mps =
      path_speed_limit_mps(c, s, trolley.trolley_speed_max_mps, runway.bridge_speed_max_mps);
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

double path_speed_limit_mps(double cos_psi, double sin_psi, double trolley_speed_max_mps,
                            double bridge_speed_max_mps) {
  const double vx = std::abs(cos_psi) > 0.0 ? trolley_speed_max_mps / std::abs(cos_psi) : CraneLimits::kNone;
  const double vy = std::abs(sin_psi) > 0.0 ? bridge_speed_max_mps / std::abs(sin_psi) : CraneLimits::kNone;
  return std::min(vx, vy);
}

namespace {

/// The range of s for which origin + s·component lies within [min_m, max_m] (widened by
/// kPathRoundingM); empty (first > second) when the path runs parallel to the axis outside it.
std::pair<double, double> range_along(double origin_m, double component, double min_m, double max_m) {
  const double lo = min_m - kPathRoundingM, hi = max_m + kPathRoundingM;
  if (component > 0.0) return {(lo - origin_m) / component, (hi - origin_m) / component};
  if (component < 0.0) return {(hi - origin_m) / component, (lo - origin_m) / component};
  if (origin_m >= lo && origin_m <= hi) return {-CraneLimits::kNone, CraneLimits::kNone};
  return {CraneLimits::kNone, -CraneLimits::kNone};
}

}  // namespace

CraneLimits PathFrame::limits_along(const CraneLimits& trolley, const RunwayLimits& runway) const {
  CraneLimits along = trolley;
  along.trolley_speed_max_mps =
      path_speed_limit_mps(cos_psi, sin_psi, trolley.trolley_speed_max_mps, runway.bridge_speed_max_mps);
  const auto [x_lo, x_hi] = range_along(x0_m, cos_psi, trolley.rail_min_m, trolley.rail_max_m);
  const auto [y_lo, y_hi] = range_along(y0_m, sin_psi, runway.runway_min_m, runway.runway_max_m);
  along.rail_min_m = std::max(x_lo, y_lo);
  along.rail_max_m = std::min(x_hi, y_hi);
  return along;
}

PathFrame PathFrame::between(double x0_m, double y0_m, double x1_m, double y1_m) {
  const double dx = x1_m - x0_m, dy = y1_m - y0_m, length = std::hypot(dx, dy);
  return length > 0.0 ? PathFrame{x0_m, y0_m, dx / length, dy / length} : PathFrame{x0_m, y0_m, 1.0, 0.0};
}

PlanarSample PathFrame::map(const TrajectorySample& p) const {
  PlanarSample out;
  out.time_s = p.time_s;
  out.x_m = x0_m + p.x_m * cos_psi;
  out.xd_mps = p.xd_mps * cos_psi;
  out.xdd_mps2 = p.xdd_mps2 * cos_psi;
  out.y_m = y0_m + p.x_m * sin_psi;
  out.yd_mps = p.xd_mps * sin_psi;
  out.ydd_mps2 = p.xdd_mps2 * sin_psi;
  out.swing_rad = p.theta_rad;
  out.swing_rate_radps = p.thetad_radps;
  const double tan_phi = std::tan(p.theta_rad), sin_phi = std::sin(p.theta_rad), cos_phi = std::cos(p.theta_rad);
  out.theta_x_rad = std::atan(cos_psi * tan_phi);
  out.theta_y_rad = std::asin(std::clamp(sin_psi * sin_phi, -1.0, 1.0));
  // d/dt atan(c·tan φ) = c·φ̇ / (cos²φ + c²·sin²φ); d/dt asin(s·sin φ) = s·cos φ·φ̇ / √(1 − s²·sin²φ).
  out.theta_xd_radps = cos_psi * p.thetad_radps / (cos_phi * cos_phi + cos_psi * cos_psi * sin_phi * sin_phi);
  out.theta_yd_radps =
      sin_psi * cos_phi * p.thetad_radps / std::sqrt(std::max(1e-300, 1.0 - sin_psi * sin_psi * sin_phi * sin_phi));
  out.cable_m = p.cable_m;
  out.cabled_mps = p.cabled_mps;
  out.cabledd_mps2 = p.cabledd_mps2;
  return out;
}

PlanarSample PathPlan::at(double time_s) const { return frame().map(trajectory_.at(time_s)); }

}  // namespace crane::plan
