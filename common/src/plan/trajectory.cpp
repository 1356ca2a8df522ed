#include "crane/plan/trajectory.h"

#include <algorithm>
#include <cmath>

namespace crane::plan {

Trajectory::Trajectory(const Task& task, const RampShape& accel, const RampShape& decel)
    : task_(task), accel_(accel), decel_(decel) {
  tf1_ = accel.duration_s;
  const double speed = std::abs(accel_.end_speed_mps());
  const double cruise_m =
      task.distance_m() - std::abs(accel_.displacement_m()) - std::abs(decel_.displacement_m());
  const double cruise_s = speed > 0.0 ? std::max(0.0, cruise_m) / speed : 0.0;
  tf2_ = tf1_ + cruise_s;
  ttot_ = tf2_ + decel.duration_s;
}

Trajectory Trajectory::hoist_only(const Task& task, double duration_s, double gravity_mps2) {
  Trajectory out;
  out.task_ = task;
  RampShape hoist;
  hoist.duration_s = duration_s;
  hoist.k = 0.0;
  hoist.direction = 1.0;
  hoist.cable_from_m = task.cable_start_m;
  hoist.cable_to_m = task.cable_end_m;
  hoist.gravity_mps2 = gravity_mps2;
  out.accel_ = Ramp(hoist);
  RampShape rest = hoist;
  rest.duration_s = 0.0;
  rest.cable_from_m = rest.cable_to_m = task.cable_end_m;
  out.decel_ = Ramp(rest);
  out.tf1_ = out.tf2_ = out.ttot_ = duration_s;
  return out;
}

double Trajectory::peak_swing_rad() const {
  return std::max(accel_.shape().peak_swing_rad(), decel_.shape().peak_swing_rad());
}

TrajectorySample Trajectory::at(double t) const {
  t = std::clamp(t, 0.0, ttot_);
  TrajectorySample out;
  out.time_s = t;
  if (t <= tf1_) {
    const auto trolley = accel_.trolley(t);
    const auto swing = accel_.shape().swing(t);
    const auto cable = accel_.shape().cable(t);
    out.x_m = task_.start_m + trolley.displacement_m;
    out.xd_mps = trolley.speed_mps;
    out.xdd_mps2 = trolley.accel_mps2;
    out.theta_rad = swing.theta_rad;
    out.thetad_radps = swing.rate_radps;
    out.thetadd_radps2 = swing.accel_radps2;
    out.cable_m = cable.length_m;
    out.cabled_mps = cable.speed_mps;
    out.cabledd_mps2 = cable.accel_mps2;
    return out;
  }
  if (t < tf2_) {
    out.x_m = task_.start_m + accel_.displacement_m() + accel_.end_speed_mps() * (t - tf1_);
    out.xd_mps = accel_.end_speed_mps();
    out.cable_m = task_.cable_travel_m;
    return out;
  }
  // Stage 3: ramp B run backwards, s = ttot − t.
  const double s = ttot_ - t;
  const auto trolley = decel_.trolley(s);
  const auto swing = decel_.shape().swing(s);
  const auto cable = decel_.shape().cable(s);
  out.x_m = task_.target_m - trolley.displacement_m;
  out.xd_mps = trolley.speed_mps;
  out.xdd_mps2 = -trolley.accel_mps2;
  out.theta_rad = -swing.theta_rad;
  out.thetad_radps = swing.rate_radps;
  out.thetadd_radps2 = -swing.accel_radps2;
  out.cable_m = cable.length_m;
  out.cabled_mps = -cable.speed_mps;
  out.cabledd_mps2 = cable.accel_mps2;
  return out;
}

}  // namespace crane::plan
