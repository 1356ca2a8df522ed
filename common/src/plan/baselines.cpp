#include "crane/plan/baselines.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <string>
#include <utility>

#include "crane/model/kinematics.h"
#include "crane/util/text.h"

namespace crane::plan {
namespace {

/// Trolley state along the travel: displacement from the start [m], speed [m/s], accel [m/s²].
struct TrolleyState {
  double displacement_m = 0.0, speed_mps = 0.0, accel_mps2 = 0.0;
};

/// The unsigned rest-to-rest trapezoid (or triangle) over `distance_m`.
class Trapezoid {
 public:
  Trapezoid(double distance_m, double vmax_mps, double accel_mps2);
  TrolleyState at(double t) const;
  double accel_end_s() const { return accel_s_; }
  double decel_start_s() const { return accel_s_ + cruise_s_; }
  double duration_s() const { return 2.0 * accel_s_ + cruise_s_; }

 private:
  double distance_m_, accel_mps2_, peak_speed_mps_, accel_s_, cruise_s_;
};

/// The trapezoid convolved with the shaper's impulses, signed by the direction of travel.
class ShapedTravel {
 public:
  ShapedTravel(const Task& task, const Trapezoid& trapezoid, std::vector<ShaperImpulse> impulses);
  TrolleyState at(double t) const;  ///< absolute position in displacement_m
  double end_s() const;             ///< when the trolley comes to rest
  /// Times where ẍ jumps (ascending); ẍ is constant between them.
  std::vector<double> accel_jumps_s() const;

 private:
  double start_m_, target_m_, direction_;
  bool travels_;
  Trapezoid trapezoid_;
  std::vector<ShaperImpulse> impulses_;
};

/// The direct plan's hoist profile: lift on [0, lift_end], travel cable, lowering from
/// `lower_start_s` for the direct plan's stage-3 duration.
class Hoist {
 public:
  Hoist(const Task& task, const Trajectory& direct, double motion_end_s);
  model::Cable at(double t) const;
  double end_s() const { return lower_start_s_ + lower_s_; }

 private:
  const Trajectory& direct_;
  double travel_cable_m_, lift_end_s_, lower_s_, lower_start_s_;
};

/// The model pendulum's state.
struct SwingState {
  double theta_rad = 0.0, rate_radps = 0.0;
};
/// Advances `swing` from `from_s` to `to_s` with RK4 steps ≤ `step_s`, cut at the trolley's
/// acceleration jumps so that every step sees a constant ẍ and a smooth cable (4th order).
SwingState advance_swing(const ShapedTravel& travel, const Hoist& hoist, double g,
                         const std::vector<double>& jumps, double from_s, double to_s, double step_s,
                         SwingState swing);

std::optional<Error> check_spec(const BaselineSpec& spec);
/// θ̈ from the exact model for swing (θ, θ̇), trolley acceleration and cable.
double swing_accel(double theta, double rate, double trolley_accel, const model::Cable& cable, double g);

}  // namespace

const char* to_string(Baseline method) {
  switch (method) {
    case Baseline::kTrapezoid:
      return "trapezoid";
    case Baseline::kZv:
      return "zv";
    case Baseline::kZvd:
      return "zvd";
    case Baseline::kEi:
      return "ei";
  }
  return "unknown";
}

std::optional<Baseline> baseline_from_string(std::string_view name) {
  for (Baseline m : {Baseline::kTrapezoid, Baseline::kZv, Baseline::kZvd, Baseline::kEi}) {
    if (name == to_string(m)) return m;
  }
  return std::nullopt;
}

std::vector<ShaperImpulse> shaper_impulses(Baseline method, double period_s, double v) {
  switch (method) {
    case Baseline::kTrapezoid:
      return {{0.0, 1.0}};
    case Baseline::kZv:
      return {{0.0, 0.5}, {0.5 * period_s, 0.5}};
    case Baseline::kZvd:
      return {{0.0, 0.25}, {0.5 * period_s, 0.5}, {period_s, 0.25}};
    case Baseline::kEi:
      return {{0.0, 0.25 * (1.0 + v)}, {0.5 * period_s, 0.5 * (1.0 - v)}, {period_s, 0.25 * (1.0 + v)}};
  }
  return {{0.0, 1.0}};
}

Expected<Trajectory> baseline_trajectory(const Task& task, const Trajectory& direct,
                                         const BaselineSpec& spec) {
  if (auto bad = check_spec(spec)) return *bad;
  CraneLimits limits;
  limits.trolley_speed_max_mps = spec.vmax_mps;
  limits.gravity_mps2 = spec.gravity_mps2;
  if (auto bad = validate_task(task, limits)) return *bad;

  const double g = spec.gravity_mps2;
  const double period_s = 2.0 * std::numbers::pi * std::sqrt(spec.pendulum_length_m / g);
  const Trapezoid trapezoid(task.distance_m(), spec.vmax_mps, spec.accel_mps2);
  const auto impulses = shaper_impulses(spec.method, period_s, spec.vibration_tolerance);
  const ShapedTravel travel(task, trapezoid, impulses);
  const Hoist hoist(task, direct, travel.end_s());
  const double duration_s = std::max(travel.end_s(), hoist.end_s());

  const double intervals = std::ceil(duration_s / spec.sample_dt_s * (1.0 - 1e-12));
  if (!(intervals + 1.0 <= kMaxBaselineSamples)) {
    return Error{"move_too_long", std::string("baseline ") + to_string(spec.method) + " lasts " +
                                      text::number(duration_s) + " s: more than " +
                                      text::number(kMaxBaselineSamples) + " samples of " +
                                      text::number(spec.sample_dt_s) + " s"};
  }
  const auto n = duration_s > 0.0 ? static_cast<std::size_t>(std::max(intervals, 1.0)) : std::size_t{0};
  const double dt = duration_s > 0.0 ? duration_s / static_cast<double>(n) : 0.0;
  const double step_s = dt / 4.0;  // RK4 step ≤ sample_dt_s / 4

  std::vector<TrajectorySample> samples(n + 1);
  const std::vector<double> jumps = travel.accel_jumps_s();
  SwingState swing;  // the model pendulum, from rest
  for (std::size_t i = 0; i <= n; ++i) {
    const double t = i == n ? duration_s : static_cast<double>(i) * dt;
    if (i > 0) swing = advance_swing(travel, hoist, g, jumps, samples[i - 1].time_s, t, step_s, swing);
    const TrolleyState trolley = travel.at(t);
    const model::Cable cable = hoist.at(t);
    TrajectorySample& s = samples[i];
    s.time_s = t;
    s.x_m = trolley.displacement_m;
    s.xd_mps = trolley.speed_mps;
    s.xdd_mps2 = trolley.accel_mps2;
    s.theta_rad = swing.theta_rad;
    s.thetad_radps = swing.rate_radps;
    s.thetadd_radps2 = swing_accel(swing.theta_rad, swing.rate_radps, trolley.accel_mps2, cable, g);
    s.cable_m = cable.length_m;
    s.cabled_mps = cable.speed_mps;
    s.cabledd_mps2 = cable.accel_mps2;
  }

  double tf1_s = 0.0, tf2_s = 0.0;
  if (task.travels()) {
    tf1_s = trapezoid.accel_end_s() + impulses.back().time_s;
    tf2_s = trapezoid.decel_start_s();
  }
  return Trajectory::tabulated(task, std::move(samples), tf1_s, tf2_s);
}

double peak_trolley_accel_mps2(const Trajectory& trajectory, double sample_dt_s) {
  const double end_s = trajectory.duration_s();
  double peak = 0.0;
  for (double t : {0.0, trajectory.tf1_s(), trajectory.tf2_s(), end_s}) {
    peak = std::max(peak, std::abs(trajectory.at(t).xdd_mps2));
  }
  if (!(sample_dt_s > 0.0) || !(end_s / sample_dt_s < kMaxBaselineSamples)) return peak;
  const auto n = static_cast<long>(std::ceil(end_s / sample_dt_s));
  for (long i = 0; i <= n; ++i) {
    peak = std::max(peak, std::abs(trajectory.at(static_cast<double>(i) * sample_dt_s).xdd_mps2));
  }
  return peak;
}

double swing_amplitude_rad(const TrajectorySample& s, double gravity_mps2) {
  return std::sqrt(s.theta_rad * s.theta_rad + s.thetad_radps * s.thetad_radps * s.cable_m / gravity_mps2);
}

namespace {

std::optional<Error> check_spec(const BaselineSpec& spec) {
  const std::pair<const char*, double> positive[] = {{"vmax_mps", spec.vmax_mps},
                                                     {"accel_mps2", spec.accel_mps2},
                                                     {"pendulum_length_m", spec.pendulum_length_m},
                                                     {"gravity_mps2", spec.gravity_mps2},
                                                     {"sample_dt_s", spec.sample_dt_s}};
  for (const auto& [name, value] : positive) {
    if (!std::isfinite(value) || !(value > 0.0)) {
      return Error{"bad_baseline", std::string("baseline ") + name + " must be a finite number > 0, got " +
                                       text::number(value)};
    }
  }
  const double v = spec.vibration_tolerance;
  if (!(v >= 0.0 && v < 1.0)) {
    return Error{"bad_baseline", "baseline vibration_tolerance must be in [0, 1), got " + text::number(v)};
  }
  return std::nullopt;
}

double swing_accel(double theta, double rate, double trolley_accel, const model::Cable& cable, double g) {
  // Eq. (1) is linear in θ̈ with coefficient L: its residual at θ̈ = 0, over −L.
  return -model::kinematic_residual(trolley_accel, {theta, rate, 0.0}, cable, g) / cable.length_m;
}

SwingState advance_swing(const ShapedTravel& travel, const Hoist& hoist, double g,
                         const std::vector<double>& jumps, double from_s, double to_s, double step_s,
                         SwingState swing) {
  std::vector<double> cuts{from_s};
  for (auto it = std::upper_bound(jumps.begin(), jumps.end(), from_s); it != jumps.end() && *it < to_s;
       ++it) {
    cuts.push_back(*it);
  }
  cuts.push_back(to_s);
  for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
    const double a = cuts[c], b = cuts[c + 1];
    if (!(b > a)) continue;
    const double trolley_accel = travel.at(0.5 * (a + b)).accel_mps2;  // constant on (a, b)
    const auto derivative = [&](double t, const SwingState& y) {
      return SwingState{y.rate_radps, swing_accel(y.theta_rad, y.rate_radps, trolley_accel, hoist.at(t), g)};
    };
    const auto along = [](const SwingState& y, double h, const SwingState& k) {
      return SwingState{y.theta_rad + h * k.theta_rad, y.rate_radps + h * k.rate_radps};
    };
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a) / step_s * (1.0 - 1e-12))));
    const double h = (b - a) / steps;
    for (int k = 0; k < steps; ++k) {
      const double t = a + k * h;
      const SwingState k1 = derivative(t, swing);
      const SwingState k2 = derivative(t + 0.5 * h, along(swing, 0.5 * h, k1));
      const SwingState k3 = derivative(t + 0.5 * h, along(swing, 0.5 * h, k2));
      const SwingState k4 = derivative(t + h, along(swing, h, k3));
      swing.theta_rad += h / 6.0 * (k1.theta_rad + 2.0 * k2.theta_rad + 2.0 * k3.theta_rad + k4.theta_rad);
      swing.rate_radps +=
          h / 6.0 * (k1.rate_radps + 2.0 * k2.rate_radps + 2.0 * k3.rate_radps + k4.rate_radps);
    }
  }
  return swing;
}

Trapezoid::Trapezoid(double distance_m, double vmax_mps, double accel_mps2)
    : distance_m_(distance_m), accel_mps2_(accel_mps2) {
  // Triangle when vmax is out of reach: d = v²/a at the peak.
  peak_speed_mps_ = std::min(vmax_mps, std::sqrt(accel_mps2 * distance_m));
  accel_s_ = peak_speed_mps_ / accel_mps2;
  const double cruise_m = distance_m - peak_speed_mps_ * accel_s_;
  cruise_s_ = peak_speed_mps_ > 0.0 ? std::max(0.0, cruise_m) / peak_speed_mps_ : 0.0;
}

TrolleyState Trapezoid::at(double t) const {
  const double a = accel_mps2_, v = peak_speed_mps_;
  if (t <= 0.0) return {};
  if (t < accel_s_) return {0.5 * a * t * t, a * t, a};
  if (t < decel_start_s()) return {0.5 * v * accel_s_ + v * (t - accel_s_), v, 0.0};
  if (t < duration_s()) {
    const double s = duration_s() - t;
    return {distance_m_ - 0.5 * a * s * s, a * s, -a};
  }
  return {distance_m_, 0.0, 0.0};
}

ShapedTravel::ShapedTravel(const Task& task, const Trapezoid& trapezoid, std::vector<ShaperImpulse> impulses)
    : start_m_(task.start_m),
      target_m_(task.target_m),
      direction_(task.direction()),
      travels_(task.travels()),
      trapezoid_(trapezoid),
      impulses_(std::move(impulses)) {}

TrolleyState ShapedTravel::at(double t) const {
  if (!travels_) return {start_m_, 0.0, 0.0};
  if (t >= end_s()) return {target_m_, 0.0, 0.0};  // at rest, free of rounding in Σ amplitudes
  TrolleyState sum;
  for (const auto& impulse : impulses_) {
    const TrolleyState part = trapezoid_.at(t - impulse.time_s);
    sum.displacement_m += impulse.amplitude * part.displacement_m;
    sum.speed_mps += impulse.amplitude * part.speed_mps;
    sum.accel_mps2 += impulse.amplitude * part.accel_mps2;
  }
  return {start_m_ + direction_ * sum.displacement_m, direction_ * sum.speed_mps,
          direction_ * sum.accel_mps2};
}

double ShapedTravel::end_s() const {
  return travels_ ? trapezoid_.duration_s() + impulses_.back().time_s : 0.0;
}

std::vector<double> ShapedTravel::accel_jumps_s() const {
  std::vector<double> out;
  if (!travels_) return out;
  for (const auto& impulse : impulses_) {
    for (double corner :
         {0.0, trapezoid_.accel_end_s(), trapezoid_.decel_start_s(), trapezoid_.duration_s()}) {
      out.push_back(impulse.time_s + corner);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

Hoist::Hoist(const Task& task, const Trajectory& direct, double motion_end_s)
    : direct_(direct),
      travel_cable_m_(task.cable_travel_m),
      lift_end_s_(direct.tf1_s()),
      lower_s_(std::max(0.0, direct.duration_s() - direct.tf2_s())),
      lower_start_s_(std::max(motion_end_s - lower_s_, lift_end_s_)) {}

model::Cable Hoist::at(double t) const {
  const auto cable_of = [](const TrajectorySample& s) {
    return model::Cable{s.cable_m, s.cabled_mps, s.cabledd_mps2};
  };
  if (t <= lift_end_s_) return cable_of(direct_.at(t));
  if (t >= lower_start_s_) return cable_of(direct_.at(direct_.tf2_s() + (t - lower_start_s_)));
  return {travel_cable_m_, 0.0, 0.0};
}

}  // namespace
}  // namespace crane::plan
