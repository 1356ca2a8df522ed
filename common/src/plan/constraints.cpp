#include "crane/plan/constraints.h"

#include <algorithm>
#include <cmath>

#include "crane/model/kinematics.h"
#include "crane/util/text.h"

namespace crane::plan {
namespace {

/// A cable this close beyond a limit is on it (floating-point rounding) [m].
constexpr double kCableRoundingM = 1e-9;


class Report {
 public:
  explicit Report(std::vector<Violation>& out) : out_(out) {}

  // Records a violation when value > limit.
  void at_most(const std::string& name, double value, double limit, const std::string& what) {
    if (!(value <= limit))
      add(name, value, limit, what + " is " + text::number(value, 9) + ", limit " + text::number(limit, 9));
  }
  void at_least(const std::string& name, double value, double limit, const std::string& what) {
    if (!(value >= limit))
      add(name, value, limit,
          what + " is " + text::number(value, 9) + ", must be ≥ " + text::number(limit, 9));
  }

 private:
  void add(const std::string& name, double value, double limit, const std::string& message) {
    out_.push_back({name, value, limit, message});
  }
  std::vector<Violation>& out_;
};

/// What the crane's limits are checked against: the extremes of the sampled trajectory.
struct Envelope {
  explicit Envelope(const TrajectorySample& first)
      : min_x(first.x_m), max_x(first.x_m), min_cable(first.cable_m), max_cable(first.cable_m) {}
  void add(const TrajectorySample& s) {
    max_speed = std::max(max_speed, std::abs(s.xd_mps));
    min_x = std::min(min_x, s.x_m);
    max_x = std::max(max_x, s.x_m);
    min_cable = std::min(min_cable, s.cable_m);
    max_cable = std::max(max_cable, s.cable_m);
    max_hoist = std::max(max_hoist, std::abs(s.cabled_mps));
    max_swing = std::max(max_swing, std::abs(s.theta_rad));
  }
  /// The rail, the cable range and the hoist speed limit (speed and swing are reported by the
  /// caller: their bounds differ between the method's trajectories and tabulated ones).
  void report_crane_limits(Report& report, const CraneLimits& limits) const {
    report.at_least("beyond_rail_min", min_x, limits.rail_min_m, "min x [m]");
    report.at_most("beyond_rail_max", max_x, limits.rail_max_m, "max x [m]");
    // A cable that ends exactly at a limit may round a hair past it (the hoist profile is a
    // polynomial evaluated in floating point, the ramps work in pendulum lengths): a nanometre of
    // it counts as on the limit.
    report.at_least("cable_below_min", min_cable, std::max(limits.cable_min_m, 0.0) - kCableRoundingM, "min L [m]");
    report.at_most("cable_above_max", max_cable, limits.cable_max_m + kCableRoundingM, "max L [m]");
    report.at_most("hoist_speed_limit", max_hoist, limits.hoist_speed_max_mps, "max |L̇| [m/s]");
  }
  double max_speed = 0.0, min_x, max_x, min_cable, max_cable, max_hoist = 0.0, max_swing = 0.0;
};

}  // namespace

std::vector<Violation> check_trajectory(const Trajectory& trj, const CraneLimits& limits,
                                        const CheckSettings& settings) {
  std::vector<Violation> out;
  Report report(out);
  const Task& task = trj.task();
  const double d = task.direction();
  const double tol = settings.boundary_tolerance;
  const double length_scale = std::max(1.0, task.distance_m());

  // Boundary conditions (6).
  const auto first = trj.at(0.0);
  const auto last = trj.at(trj.duration_s());
  report.at_most("boundary_position_start", std::abs(first.x_m - task.start_m), tol * length_scale,
                 "|x(t0) − x0| [m]");
  report.at_most("boundary_position_end", std::abs(last.x_m - task.target_m), tol * length_scale,
                 "|x(ttot) − xtot| [m]");
  report.at_most("boundary_speed_start", std::abs(first.xd_mps), tol, "|ẋ(t0)| [m/s]");
  report.at_most("boundary_speed_end", std::abs(last.xd_mps), tol, "|ẋ(ttot)| [m/s]");

  if (trj.tabulated()) {
    // A reference of another method (a trapezoid, a shaped profile): the method's conditions do
    // not apply, the crane's limits do. Every sample is checked.
    Envelope envelope(first);
    const double dt = 1e-3;
    const long n = static_cast<long>(std::ceil(trj.duration_s() / dt));
    for (long i = 0; i <= n; ++i) envelope.add(trj.at(std::min(i * dt, trj.duration_s())));
    report.at_most("speed_limit", envelope.max_speed, limits.trolley_speed_max_mps * (1.0 + 1e-9), "max |ẋ| [m/s]");
    envelope.report_crane_limits(report, limits);
    report.at_most("swing_limit", envelope.max_swing, limits.swing_limit_rad, "max |θ| [rad]");
    return out;
  }

  // (8) and (10)–(12) at every stage joint, on both sides: the trajectory there, and each
  // ramp at its own two ends (the stage-1 side of tf1, the stage-3 side of tf2, ...).
  const auto check_joint = [&](const std::string& name, double xdd, const model::Swing& swing) {
    const std::string at = " at " + name;
    if (name != "t0") report.at_most("accel_nonzero_" + name, std::abs(xdd), 1e-9, "|ẍ|" + at + " [m/s²]");
    report.at_most("swing_nonzero_" + name, std::abs(swing.theta_rad), tol, "|θ|" + at + " [rad]");
    report.at_most("swing_rate_nonzero_" + name, std::abs(swing.rate_radps), tol, "|θ̇|" + at + " [rad/s]");
    report.at_most("swing_accel_nonzero_" + name, std::abs(swing.accel_radps2), tol, "|θ̈|" + at + " [rad/s²]");
  };
  const std::pair<const char*, double> joints[] = {
      {"t0", 0.0}, {"tf1", trj.tf1_s()}, {"tf2", trj.tf2_s()}, {"ttot", trj.duration_s()}};
  for (const auto& [name, t] : joints) {
    const auto s = trj.at(t);
    check_joint(name, s.xdd_mps2, {s.theta_rad, s.thetad_radps, s.thetadd_radps2});
  }
  const RampShape& a = trj.accel_ramp().shape();
  const RampShape& b = trj.decel_ramp().shape();
  check_joint("t0", a.trolley_accel(0.0), a.swing(0.0));
  check_joint("tf1", a.trolley_accel(a.duration_s), a.swing(a.duration_s));
  check_joint("tf2", b.trolley_accel(b.duration_s), b.swing(b.duration_s));
  check_joint("ttot", b.trolley_accel(0.0), b.swing(0.0));

  // Stage joins: both ramps reach the same cruise speed; the cruise has non-negative length.
  const double v_a = trj.accel_ramp().end_speed_mps();
  const double v_b = trj.decel_ramp().end_speed_mps();
  if (trj.decel_ramp().duration_s() > 0.0) {
    report.at_most("cruise_speed_mismatch", std::abs(v_a - v_b), 1e-9 * std::max(1.0, std::abs(v_a)),
                   "|v(stage 1) − v(stage 3)| [m/s]");
  }
  const double cruise_m = task.distance_m() - std::abs(trj.accel_ramp().displacement_m()) -
                          std::abs(trj.decel_ramp().displacement_m());
  report.at_least("cruise_length", cruise_m, -tol * length_scale, "cruise length [m]");

  // Sign condition (9), measured precisely on each ramp.
  if (trj.accel_ramp().shape().k > 0.0) {
    report.at_least("sign_condition_stage1", sign_margin(trj.accel_ramp().shape()), 0.0,
                    "stage-1 sign margin min d·ẍ/ẍ_ref");
  }
  if (trj.decel_ramp().shape().k > 0.0) {
    report.at_least("sign_condition_stage3", sign_margin(trj.decel_ramp().shape()), 0.0,
                    "stage-3 sign margin min d·ẍ/ẍ_ref");
  }

  // Dense sweep: speed limit (5), direction of motion, stage-wise sign of ẍ, crane limits.
  Envelope envelope(first);
  double worst_backward = 0.0, worst_sign1 = 0.0, worst_sign3 = 0.0;
  const auto sweep = [&](double t0, double t1, int stage) {
    if (t1 <= t0) return;
    const int n = settings.samples_per_stage;
    for (int i = 0; i <= n; ++i) {
      const double t = t0 + (t1 - t0) * i / n;
      const auto s = trj.at(t);
      envelope.add(s);
      worst_backward = std::min(worst_backward, d * s.xd_mps);
      if (i > 0 && i < n) {
        if (stage == 1) worst_sign1 = std::min(worst_sign1, d * s.xdd_mps2);
        if (stage == 3) worst_sign3 = std::min(worst_sign3, -d * s.xdd_mps2);
      }
    }
  };
  const bool moving = task.travels();
  sweep(0.0, trj.tf1_s(), moving ? 1 : 0);
  sweep(trj.tf1_s(), trj.tf2_s(), 2);
  sweep(trj.tf2_s(), trj.duration_s(), 3);

  report.at_most("speed_limit", envelope.max_speed, limits.trolley_speed_max_mps, "max |ẋ| [m/s]");
  report.at_least("moves_backwards", worst_backward, -tol, "min d·ẋ [m/s]");
  report.at_least("sign_condition_stage1_sampled", worst_sign1, 0.0, "min d·ẍ in stage 1 [m/s²]");
  report.at_least("sign_condition_stage3_sampled", worst_sign3, 0.0, "min −d·ẍ in stage 3 [m/s²]");
  envelope.report_crane_limits(report, limits);
  report.at_most("swing_limit", std::max(envelope.max_swing, trj.peak_swing_rad()), limits.swing_limit_rad,
                 "max |θ| [rad]");
  return out;
}

}  // namespace crane::plan
