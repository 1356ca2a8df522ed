#pragma once
// A move in the plane of a crane with a bridge, planned along a straight path (the planner service
// for a plan request that names the bridge's speed limit, and cranectl plan, simulate and compare
// on a plant with a bridge). The trolley travels from (x0, y0) to (x1, y1) as s(t) along the line
// at heading ψ: x = x0 + s·cos ψ, y = y0 + s·sin ψ. With the payload swinging by φ in the path's
// vertical plane, the exact 3-D model (sim/crane_dynamics_3d.h) reduces to the one-axis one along
// the path: cos φ·s̈ + L·φ̈ + 2L̇·φ̇ + g·sin φ = 0, the out-of-plane swing stays zero, hoisting
// included. So the path is planned with the one-axis
// method (plan_move) on a task of length D = |(x1 − x0, y1 − y0)|, under
//   - the path's speed limit V = min(Vx / |cos ψ|, Vy / |sin ψ|): each axis keeps its own;
//   - the swing limit on φ, which is the total swing acos(cos θx·cos θy);
//   - the cable limits and α as for one axis.
// The axes then follow as ẍ = s̈·cos ψ, ÿ = s̈·sin ψ, and the swing as tan θx = cos ψ·tan φ,
// sin θy = sin ψ·sin φ (common/METHOD.md). A move along the trolley's rail alone (ψ = 0 or π) is
// the one-axis plan exactly.

#include "crane/plan/planner.h"
#include "crane/plan/trajectory.h"

namespace crane::plan {

/// A lift-and-move job in the plane: trolley position x along the bridge, bridge position y along
/// the runway, and the three cable lengths of Task.
struct PlanarTask {
  double start_x_m = 0.0, start_y_m = 0.0;
  double target_x_m = 0.0, target_y_m = 0.0;
  double cable_start_m = 1.0, cable_travel_m = 1.0, cable_end_m = 1.0;
  double pendulum_offset_m = 0.0;
};

/// The runway's limits: the bridge's range and speed limit.
struct RunwayLimits {
  double runway_min_m = -CraneLimits::kNone;
  double runway_max_m = CraneLimits::kNone;
  double bridge_speed_max_mps = 0.2;
};

/// One point of a planned move in the plane.
struct PlanarSample {
  double time_s = 0.0;
  double x_m = 0.0, xd_mps = 0.0, xdd_mps2 = 0.0;  ///< trolley
  double y_m = 0.0, yd_mps = 0.0, ydd_mps2 = 0.0;  ///< bridge
  double theta_x_rad = 0.0, theta_y_rad = 0.0;     ///< the swing, Lee's angles
  double theta_xd_radps = 0.0, theta_yd_radps = 0.0;  ///< their rates
  double swing_rad = 0.0;                          ///< φ, the total swing, in the path's plane
  double swing_rate_radps = 0.0;                   ///< φ̇
  double cable_m = 0.0, cabled_mps = 0.0, cabledd_mps2 = 0.0;
};

/// The straight path of a move in the plane: s ↦ (x0 + s·cos ψ, y0 + s·sin ψ). A plan along it
/// is a one-axis Trajectory in s (from 0 to the path's length, towards +s).
struct PathFrame {
  double x0_m = 0.0, y0_m = 0.0;     ///< where s = 0
  double cos_psi = 1.0, sin_psi = 0.0;  ///< the heading ψ
  /// The path from (x0, y0) to (x1, y1); a path without length keeps the rail's heading (ψ = 0).
  static PathFrame between(double x0_m, double y0_m, double x1_m, double y1_m);
  /// The point of the plane (and the swing, tan θx = cos ψ·tan φ, sin θy = sin ψ·sin φ) of the
  /// sample `along` of the path's trajectory (its x is s, its θ is φ).
  PlanarSample map(const TrajectorySample& along) const;
  /// s of the point (x, y) projected on the path [m], and its distance across it (positive to
  /// the left of the heading) [m].
  double along_m(double x_m, double y_m) const { return (x_m - x0_m) * cos_psi + (y_m - y0_m) * sin_psi; }
  double across_m(double x_m, double y_m) const { return -(x_m - x0_m) * sin_psi + (y_m - y0_m) * cos_psi; }
  /// The crane's limits in the path's coordinate s, for checking a plan along it
  /// (check_trajectory) or stopping on it (StopRamp): the path's speed limit (path_speed_limit_mps)
  /// as trolley_speed_max_mps, the range of s whose points lie on both the rail and the runway as
  /// rail_min_m / rail_max_m (widened by kPathRoundingM), the cable, hoist, swing (on φ) and
  /// gravity as `trolley` has them. An origin off the rail or the runway with the path parallel
  /// to it leaves an empty range (rail_min_m > rail_max_m).
  CraneLimits limits_along(const CraneLimits& trolley, const RunwayLimits& runway) const;
};

/// A point of the path this close to the rail's or the runway's end [m] counts as on it: mapping
/// s back to (x, y) rounds, and a plan may end exactly at an end.
inline constexpr double kPathRoundingM = 1e-9;

/// The speed limit along a path of heading (cos ψ, sin ψ) [m/s]: V = min(Vx / |cos ψ|,
/// Vy / |sin ψ|), so each axis keeps its own (a component that is zero sets no bound).
double path_speed_limit_mps(double cos_psi, double sin_psi, double trolley_speed_max_mps,
                            double bridge_speed_max_mps);

class PathPlan {
 public:
  /// The plan along the path; `trajectory().at(t).x_m` is s(t) from 0 to D.
  const Plan& plan() const { return plan_; }
  const Trajectory& trajectory() const { return trajectory_; }
  double heading_rad() const { return std::atan2(sin_, cos_); }
  double length_m() const { return length_m_; }
  /// The path's speed limit V = min(Vx / |cos ψ|, Vy / |sin ψ|) [m/s].
  double speed_limit_mps() const { return speed_limit_mps_; }
  PlanarSample at(double time_s) const;  ///< clamped to the move
  PathFrame frame() const { return PathFrame{task_.start_x_m, task_.start_y_m, cos_, sin_}; }

 private:
  friend Expected<PathPlan> plan_path(const PlanarTask&, const CraneLimits&, const RunwayLimits&,
                                      const PlannerSettings&);
  PathPlan(PlanarTask task, Plan plan, Trajectory trajectory, double cos_psi, double sin_psi, double length_m,
           double speed_limit_mps)
      : task_(task),
        plan_(std::move(plan)),
        trajectory_(std::move(trajectory)),
        cos_(cos_psi),
        sin_(sin_psi),
        length_m_(length_m),
        speed_limit_mps_(speed_limit_mps) {}

  PlanarTask task_;
  Plan plan_;
  Trajectory trajectory_;
  double cos_ = 1.0, sin_ = 0.0;
  double length_m_ = 0.0, speed_limit_mps_ = 0.0;
};

/// Plans `task` along the straight path. Errors: those of plan_move on the path's task, and
/// "beyond_runway" for a start or target y outside the runway (the trolley's rail: "beyond_rail").
Expected<PathPlan> plan_path(const PlanarTask& task, const CraneLimits& trolley, const RunwayLimits& runway,
                             const PlannerSettings& settings);

}  // namespace crane::plan
