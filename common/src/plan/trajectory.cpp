#include "crane/plan/trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <utility>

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
  hoist.cable_from_m = task.pendulum(task.cable_start_m);
  hoist.cable_to_m = task.pendulum(task.cable_end_m);
  hoist.gravity_mps2 = gravity_mps2;
  out.accel_ = Ramp(hoist);
  RampShape rest = hoist;
  rest.duration_s = 0.0;
  rest.cable_from_m = rest.cable_to_m = task.pendulum(task.cable_end_m);
  out.decel_ = Ramp(rest);
  out.tf1_ = out.tf2_ = out.ttot_ = duration_s;
  return out;
}

Trajectory Trajectory::tabulated(const Task& task, std::vector<TrajectorySample> samples, double tf1_s,
                                 double tf2_s) {
  Trajectory out;
  out.task_ = task;
  if (samples.empty()) {
    TrajectorySample rest;
    rest.x_m = task.start_m;
    rest.cable_m = task.cable_start_m;
    samples.push_back(rest);
  }
  out.tf1_ = tf1_s;
  out.tf2_ = tf2_s;
  const double last_s = samples.back().time_s;
  out.ttot_ = std::isfinite(last_s) && last_s > 0.0 ? last_s : 0.0;
  out.table_dt_s_ = samples.size() > 1 ? out.ttot_ / static_cast<double>(samples.size() - 1) : 0.0;
  double peak_speed = 0.0;
  for (const auto& s : samples) {
    out.table_peak_swing_rad_ = std::max(out.table_peak_swing_rad_, std::abs(s.theta_rad));
    peak_speed = std::max(peak_speed, std::abs(s.xd_mps));
  }
  out.table_cruise_mps_ = task.direction() * peak_speed;
  out.table_ = std::make_shared<const std::vector<TrajectorySample>>(std::move(samples));
  return out;
}

double Trajectory::peak_swing_rad() const {
  if (table_) return table_peak_swing_rad_;
  return std::max(accel_.shape().peak_swing_rad(), decel_.shape().peak_swing_rad());
}

TrajectorySample Trajectory::at(double t) const {
  t = std::clamp(t, 0.0, ttot_);
  if (table_) return table_at(t);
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
    out.cable_m = cable.length_m - task_.pendulum_offset_m;  // the ramp works in pendulum lengths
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
  out.cable_m = cable.length_m - task_.pendulum_offset_m;
  out.cabled_mps = -cable.speed_mps;
  out.cabledd_mps2 = cable.accel_mps2;
  return out;
}

// Linear interpolation in the table; `t` is already clamped to [0, ttot].
TrajectorySample Trajectory::table_at(double t) const {
  const auto& table = *table_;
  if (std::isnan(t)) t = 0.0;
  if (table.size() == 1 || !(table_dt_s_ > 0.0) || t >= ttot_) {
    TrajectorySample out = t >= ttot_ ? table.back() : table.front();
    out.time_s = t;
    return out;
  }
  const std::size_t last = table.size() - 1;
  const std::size_t i = std::min(last - 1, static_cast<std::size_t>(t / table_dt_s_));
  const double w = std::clamp(t / table_dt_s_ - static_cast<double>(i), 0.0, 1.0);
  const TrajectorySample& a = table[i];
  const TrajectorySample& b = table[i + 1];
  const auto lerp = [w](double from, double to) { return from + w * (to - from); };
  TrajectorySample out;
  out.time_s = t;
  out.x_m = lerp(a.x_m, b.x_m);
  out.xd_mps = lerp(a.xd_mps, b.xd_mps);
  out.xdd_mps2 = lerp(a.xdd_mps2, b.xdd_mps2);
  out.theta_rad = lerp(a.theta_rad, b.theta_rad);
  out.thetad_radps = lerp(a.thetad_radps, b.thetad_radps);
  out.thetadd_radps2 = lerp(a.thetadd_radps2, b.thetadd_radps2);
  out.cable_m = lerp(a.cable_m, b.cable_m);
  out.cabled_mps = lerp(a.cabled_mps, b.cabled_mps);
  out.cabledd_mps2 = lerp(a.cabledd_mps2, b.cabledd_mps2);
  return out;
}

}  // namespace crane::plan
