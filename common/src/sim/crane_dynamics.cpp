#include "crane/sim/crane_dynamics.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace crane::sim {
namespace {

using Vector4 = Eigen::Vector4d;  // [x, ẋ, θ, θ̇]

struct Hoist {
  HoistSetpoint setpoint;
  double since_s = 0.0;  // time of the set-point
  model::Cable at(double t) const {
    const double dt = t - since_s;
    return {setpoint.cable_m + setpoint.cabled_mps * dt + 0.5 * setpoint.cabledd_mps2 * dt * dt,
            setpoint.cabled_mps + setpoint.cabledd_mps2 * dt, setpoint.cabledd_mps2};
  }
};

// Solves the two equations of motion for (ẍ, θ̈).
std::pair<double, double> accelerations(const CraneParams& p, double force, const Vector4& y,
                                        const model::Cable& cable, bool braked) {
  const double s = std::sin(y[2]), c = std::cos(y[2]);
  const double m = p.payload_mass_kg, g = p.gravity_mps2;
  double xdd = 0.0;
  if (!braked) {
    xdd = (force - rail_friction(p, y[1]) - m * cable.accel_mps2 * s +
           m * cable.length_m * y[3] * y[3] * s + m * g * s * c) /
          (p.trolley_mass_kg + m * s * s);
  }
  const double thetadd = (-2.0 * cable.speed_mps * y[3] - g * s - c * xdd) / cable.length_m;
  return {xdd, thetadd};
}

}  // namespace

double rail_friction(const CraneParams& p, double v) {
  return p.friction_static_n * std::tanh(v / p.friction_epsilon_mps) - p.friction_kr_ns2pm2 * std::abs(v) * v;
}

CraneSimulator::CraneSimulator(const CraneParams& params, const CraneState& initial)
    : params_(params), state_(initial) {}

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
  Hoist hoist{setpoint, time_s_};
  if (braked_) hoist.setpoint = HoistSetpoint{state_.cable_m, 0.0, 0.0};
  const auto derivative = [&](double t, const Vector4& y) {
    const model::Cable cable = hoist.at(t);
    const auto [xdd, thetadd] = accelerations(params_, force_n, y, cable, braked_);
    return Vector4(braked_ ? 0.0 : y[1], xdd, y[3], thetadd);
  };
  Vector4 y(state_.x_m, state_.xd_mps, state_.theta_rad, state_.thetad_radps);
  const int steps = std::max(1, static_cast<int>(std::ceil(duration_s / step_s - 1e-9)));
  const double h = duration_s / steps;
  double t = time_s_;
  for (int i = 0; i < steps; ++i) {
    const Vector4 k1 = derivative(t, y);
    const Vector4 k2 = derivative(t + 0.5 * h, y + 0.5 * h * k1);
    const Vector4 k3 = derivative(t + 0.5 * h, y + 0.5 * h * k2);
    const Vector4 k4 = derivative(t + h, y + h * k3);
    y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    t = time_s_ + (i + 1) * h;
  }
  time_s_ += duration_s;
  const model::Cable cable = hoist.at(time_s_);
  state_.x_m = y[0];
  state_.xd_mps = y[1];
  state_.theta_rad = y[2];
  state_.thetad_radps = y[3];
  state_.cable_m = cable.length_m;
  state_.cabled_mps = cable.speed_mps;
  state_.xdd_mps2 = accelerations(params_, force_n, y, cable, braked_).first;
}

}  // namespace crane::sim
