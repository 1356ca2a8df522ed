#include "crane/sim/crane_dynamics.h"

#include "crane/util/text.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace crane::sim {
namespace {

using Vector4 = Eigen::Vector4d;  // [x, ẋ, θ, θ̇]

struct Hoist {
  HoistSetpoint setpoint;
  double since_s = 0.0;                                     // time of the set-point
  double min_m = -std::numeric_limits<double>::infinity();  // the hoist's range: it stops at either end
  double max_m = std::numeric_limits<double>::infinity();
  model::Cable at(double t) const { return hoist_cable(setpoint, t - since_s, min_m, max_m); }
};

std::string fmt(double v) { return text::number(v); }

// Solves the two equations of motion for (ẍ, θ̈).
std::pair<double, double> accelerations(const CraneParams& p, double force, const Vector4& y,
                                        const model::Cable& hoist_cable, bool braked) {
  const model::Cable cable = pendulum(p, hoist_cable);
  const double s = std::sin(y[2]), c = std::cos(y[2]);
  const double m = p.payload_mass_kg, g = p.gravity_mps2;
  double xdd = 0.0;
  if (!braked) {
    xdd = (force - rail_friction(p, y[1]) - m * cable.accel_mps2 * s + m * cable.length_m * y[3] * y[3] * s +
           m * g * s * c) /
          (p.trolley_mass_kg + m * s * s);
  }
  const double thetadd = (-2.0 * cable.speed_mps * y[3] - g * s - c * xdd) / cable.length_m;
  return {xdd, thetadd};
}

}  // namespace

double travel_friction(double static_n, double epsilon_mps, double kr_ns2pm2, double v) {
  return static_n * std::tanh(v / epsilon_mps) - kr_ns2pm2 * std::abs(v) * v;
}

model::Cable hoist_cable(const HoistSetpoint& setpoint, double dt_s, double min_m, double max_m) {
  const model::Cable cable = setpoint.at(dt_s);
  if (cable.length_m < min_m) return {min_m, 0.0, 0.0};
  if (cable.length_m > max_m) return {max_m, 0.0, 0.0};
  return cable;
}

double rail_friction(const CraneParams& p, double v) {
  return travel_friction(p.friction_static_n, p.friction_epsilon_mps, p.friction_kr_ns2pm2, v);
}

DriveLimits drive_limits(const CraneParams& params, double cable_min_m, double cable_max_m,
                         double hoist_speed_max_mps) {
  DriveLimits l;
  l.max_force_n = kMaxForceWeights * (params.trolley_mass_kg + params.payload_mass_kg) * params.gravity_mps2;
  l.cable_min_m = std::max(cable_min_m - kCableSlackM, std::min(cable_min_m, kMinCableM));
  if (!(l.cable_min_m > 0.0)) l.cable_min_m = kMinCableM;
  l.cable_max_m = cable_max_m + kCableSlackM;
  l.max_hoist_speed_mps = 2.0 * hoist_speed_max_mps;
  l.max_hoist_accel_mps2 = 10.0 * params.gravity_mps2;
  return l;
}

std::optional<std::string> drive_command_problem(double force_n, const HoistSetpoint& hoist,
                                                 const DriveLimits& limits) {
  if (!(std::abs(force_n) <= limits.max_force_n)) {
    return "trolley force " + fmt(force_n) + " N beyond +-" + fmt(limits.max_force_n) + " N";
  }
  if (!(hoist.cable_m >= limits.cable_min_m && hoist.cable_m <= limits.cable_max_m)) {
    return "hoist set-point " + fmt(hoist.cable_m) + " m outside [" + fmt(limits.cable_min_m) + ", " +
           fmt(limits.cable_max_m) + "] m";
  }
  if (!(std::abs(hoist.cabled_mps) <= limits.max_hoist_speed_mps)) {
    return "hoist speed " + fmt(hoist.cabled_mps) + " m/s beyond +-" + fmt(limits.max_hoist_speed_mps) +
           " m/s";
  }
  if (!(std::abs(hoist.cabledd_mps2) <= limits.max_hoist_accel_mps2)) {
    return "hoist acceleration " + fmt(hoist.cabledd_mps2) + " m/s^2 beyond +-" +
           fmt(limits.max_hoist_accel_mps2) + " m/s^2";
  }
  return std::nullopt;
}

CraneSimulator::CraneSimulator(const CraneParams& params, const CraneState& initial)
    : params_(params), state_(initial) {}

void CraneSimulator::set_end_stops(double min_m, double max_m) {
  stop_min_m_ = min_m;
  stop_max_m_ = max_m;
}

int CraneSimulator::end_stop() const { return zone(state_.x_m); }

int CraneSimulator::zone(double x_m) const {
  if (x_m >= stop_max_m_) return 1;
  if (x_m <= stop_min_m_) return -1;
  return 0;
}

void CraneSimulator::set_hoist_range(double min_m, double max_m) {
  hoist_min_m_ = min_m;
  hoist_max_m_ = max_m;
}

void CraneSimulator::apply_brake() {
  braked_ = true;
  state_.xd_mps = 0.0;
  state_.xdd_mps2 = 0.0;
  state_.cabled_mps = 0.0;
}

void CraneSimulator::release_brake() { braked_ = false; }

void CraneSimulator::advance(double force_n, const HoistSetpoint& setpoint, double duration_s,
                             double step_s) {
  if (!(duration_s > 0.0)) return;
  Hoist hoist{setpoint, time_s_, hoist_min_m_, hoist_max_m_};
  if (braked_) hoist.setpoint = HoistSetpoint{state_.cable_m, 0.0, 0.0};
  // The drive for one step: the force after the limit switches and whether the brake holds the
  // trolley. Decided at the start of each step (the switches act between steps, as a real
  // switch acts between drive cycles). A trolley held at a switch is stopped (y[1] = 0).
  struct Drive {
    double force_n;
    bool held;
  };
  const auto drive = [&](Vector4& y) {
    Drive d{force_n, braked_};
    const int end = zone(y[0]);
    if (end == 0 || braked_) return d;
    if (end * d.force_n >= 0.0) {  // no drive inward: drive cut, the brake holds the trolley
      d.force_n = 0.0;
      d.held = true;
      y[1] = 0.0;
    }
    return d;
  };
  Vector4 y(state_.x_m, state_.xd_mps, state_.theta_rad, state_.thetad_radps);
  const int steps = std::max(1, static_cast<int>(std::ceil(duration_s / step_s - 1e-9)));
  const double h = duration_s / steps;
  double t = time_s_;
  for (int i = 0; i < steps; ++i) {
    const int end_before = zone(y[0]);
    const Drive d = drive(y);
    const auto derivative = [&](double tt, const Vector4& yy) {
      const model::Cable cable = hoist.at(tt);
      const auto [xdd, thetadd] = accelerations(params_, d.force_n, yy, cable, d.held);
      return Vector4(d.held ? 0.0 : yy[1], xdd, yy[3], thetadd);
    };
    const Vector4 k1 = derivative(t, y);
    const Vector4 k2 = derivative(t + 0.5 * h, y + 0.5 * h * k1);
    const Vector4 k3 = derivative(t + 0.5 * h, y + 0.5 * h * k2);
    const Vector4 k4 = derivative(t + h, y + h * k3);
    y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    t = time_s_ + (i + 1) * h;
    // A switch trips when the trolley reaches it moving outward: stopped at once, brake on.
    const int end_after = zone(y[0]);
    if (end_after != 0 && end_after * y[1] > 0.0) {
      if (end_before != end_after) ++trips_;
      y[1] = 0.0;
    }
  }
  time_s_ += duration_s;
  const model::Cable cable = hoist.at(time_s_);
  const Drive d = drive(y);
  state_.x_m = y[0];
  state_.xd_mps = y[1];
  state_.theta_rad = y[2];
  state_.thetad_radps = y[3];
  state_.cable_m = cable.length_m;
  state_.cabled_mps = cable.speed_mps;
  state_.xdd_mps2 = accelerations(params_, d.force_n, y, cable, d.held).first;
}

}  // namespace crane::sim
