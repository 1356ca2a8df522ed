#pragma once
// The three-stage reference trajectory of a plan.
//
//   stage 1 [0, tf1]      accelerate and hoist: ramp A run forwards (L0 → Lf)
//   stage 2 (tf1, tf2)    cruise at constant speed v, θ ≡ 0, L ≡ Lf
//   stage 3 [tf2, ttot]   decelerate and lower: ramp B run backwards in time. Ramp B is its own
//                         acceleration ramp from Le to Lf (duration T3, coefficient k3) that
//                         reaches the same speed v; with s = ttot − t,
//                         ẋ(t) = ẋB(s), x(t) = xtot − xB(s), θ(t) = −θB(s), L(t) = LB(s).
//
// When Le = Lf and ramp B = ramp A this is exactly the paper's mirror construction
// (s = tf1 + tf2 − t), and in every case stage 3 satisfies the exact model whenever ramp B does.
// Times are relative to the start of the move (t0 = 0).
//
// A trajectory can also be tabulated (Trajectory::tabulated): a table of samples uniformly
// spaced in time, interpolated linearly. The baseline references of plan/baselines.h are built
// that way.

#include <memory>
#include <vector>

#include "crane/plan/ramp.h"
#include "crane/plan/task.h"

namespace crane::plan {

/// One point of the reference: everything the controller and the simulator need.
struct TrajectorySample {
  double time_s = 0.0;
  double x_m = 0.0, xd_mps = 0.0, xdd_mps2 = 0.0;                      ///< trolley
  double theta_rad = 0.0, thetad_radps = 0.0, thetadd_radps2 = 0.0;    ///< swing
  double cable_m = 0.0, cabled_mps = 0.0, cabledd_mps2 = 0.0;          ///< cable
};

class Trajectory {
 public:
  /// Builds the trajectory for `task` from its two ramps. The ramps must reach the same speed
  /// and leave a non-negative cruise; the planner guarantees both (see planner.h).
  Trajectory(const Task& task, const RampShape& accel, const RampShape& decel);

  /// Hoist only (no travel): the cable goes from the task's start to its end length with the
  /// quintic profile in `duration_s`, the trolley stays put, the swing stays zero.
  static Trajectory hoist_only(const Task& task, double duration_s, double gravity_mps2);

  /// A tabulated trajectory: `samples` are uniformly spaced in time from 0 (sample i at i·dt,
  /// dt = last time / (size − 1); their time_s fields are otherwise not read). at() interpolates
  /// every field linearly between neighbouring samples; duration_s() is the last sample's time.
  /// `tf1_s` (end of the acceleration phase) and `tf2_s` (start of the deceleration phase) are
  /// kept as given. An empty table becomes one sample at rest at the task's start and pick-up
  /// cable. The table is shared between copies (immutable), so copies are cheap.
  /// accel_ramp() and decel_ramp() of a tabulated trajectory are default (empty) ramps, and
  /// cruise_speed_mps() is the table's peak speed with the sign of travel.
  static Trajectory tabulated(const Task& task, std::vector<TrajectorySample> samples, double tf1_s,
                              double tf2_s);

  TrajectorySample at(double time_s) const;  ///< clamped to [0, ttot]

  bool tabulated() const { return table_ != nullptr; }
  double tf1_s() const { return tf1_; }
  double tf2_s() const { return tf2_; }
  double duration_s() const { return ttot_; }
  /// Signed cruise speed [m/s] (tabulated: peak |ẋ| of the table, signed by the direction).
  double cruise_speed_mps() const { return table_ ? table_cruise_mps_ : accel_.end_speed_mps(); }
  double peak_swing_rad() const;  ///< |θ|max (tabulated: over the table's samples)
  const Ramp& accel_ramp() const { return accel_; }
  const Ramp& decel_ramp() const { return decel_; }
  const Task& task() const { return task_; }

 private:
  Trajectory() = default;
  TrajectorySample table_at(double time_s) const;

  Task task_;
  Ramp accel_;
  Ramp decel_;
  double tf1_ = 0.0, tf2_ = 0.0, ttot_ = 0.0;
  // Tabulated form only: the samples, their spacing, peak |θ| and signed peak speed.
  std::shared_ptr<const std::vector<TrajectorySample>> table_;
  double table_dt_s_ = 0.0;
  double table_peak_swing_rad_ = 0.0;
  double table_cruise_mps_ = 0.0;
};

}  // namespace crane::plan
