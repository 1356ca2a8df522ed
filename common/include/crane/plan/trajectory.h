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

  TrajectorySample at(double time_s) const;  ///< clamped to [0, ttot]

  double tf1_s() const { return tf1_; }
  double tf2_s() const { return tf2_; }
  double duration_s() const { return ttot_; }
  double cruise_speed_mps() const { return accel_.end_speed_mps(); }  ///< signed
  double peak_swing_rad() const;
  const Ramp& accel_ramp() const { return accel_; }
  const Ramp& decel_ramp() const { return decel_; }
  const Task& task() const { return task_; }

 private:
  Trajectory() = default;
  Task task_;
  Ramp accel_;
  Ramp decel_;
  double tf1_ = 0.0, tf2_ = 0.0, ttot_ = 0.0;
};

}  // namespace crane::plan
