#include "crane/sim/crane_dynamics_3d.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace crane::sim {
namespace {

/// [x, ẋ, y, ẏ, θx, θ̇x, θy, θ̇y]
using Vector8 = Eigen::Matrix<double, 8, 1>;

struct Accelerations {
  double xdd = 0.0, ydd = 0.0, theta_xdd = 0.0, theta_ydd = 0.0;
};

/// The force-level model solved for the axes' accelerations, then (E1)/(E2) for the swing's.
Accelerations accelerations(const CraneParams& p, const BridgeParams& b, double fx, double fy, const Vector8& q,
                            const model::Cable& hoist_cable) {
  const model::Cable cable = pendulum(p, hoist_cable);
  const double L = cable.length_m, m = p.payload_mass_kg, g = p.gravity_mps2;
  const double sx = std::sin(q[4]), cx = std::cos(q[4]), sy = std::sin(q[6]), cy = std::cos(q[6]);
  const double wx = q[5], wy = q[7];
  // T = m (t0 − u·a), u the horizontal part of the cable direction, a = (ẍ, ÿ).
  const double t0 = g * cx * cy + L * (cy * cy * wx * wx + wy * wy) - cable.accel_mps2;
  const double ux = sx * cy, uy = sy;
  // (diag(M_x, M_y) + m u uᵀ) a = F' + m t0 u
  const double a11 = p.trolley_mass_kg + m * ux * ux, a12 = m * ux * uy, a22 = b.mass_kg + m * uy * uy;
  const double r1 = fx - rail_friction(p, q[1]) + m * t0 * ux;
  const double r2 = fy - runway_friction(b, q[3]) + m * t0 * uy;
  const double det = a11 * a22 - a12 * a12;
  Accelerations a;
  a.xdd = (r1 * a22 - a12 * r2) / det;
  a.ydd = (a11 * r2 - a12 * r1) / det;
  std::tie(a.theta_xdd, a.theta_ydd) = swing_accelerations(q[4], wx, q[6], wy, a.xdd, a.ydd, cable, g);
  return a;
}

Vector8 derivative(const CraneParams& p, const BridgeParams& b, double fx, double fy, const Vector8& q,
                   const model::Cable& cable) {
  const Accelerations a = accelerations(p, b, fx, fy, q, cable);
  Vector8 d;
  d << q[1], a.xdd, q[3], a.ydd, q[5], a.theta_xdd, q[7], a.theta_ydd;
  return d;
}

}  // namespace

double runway_friction(const BridgeParams& b, double v) {
  return travel_friction(b.friction_static_n, b.friction_epsilon_mps, b.friction_kr_ns2pm2, v);
}

double total_swing(double theta_x_rad, double theta_y_rad) {
  // acos(cos θx·cos θy), computed from the payload's horizontal and vertical offsets so that a
  // swing of microradians keeps its digits (acos near 1 would lose half of them).
  const double sx = std::sin(theta_x_rad) * std::cos(theta_y_rad), sy = std::sin(theta_y_rad);
  return std::atan2(std::hypot(sx, sy), std::cos(theta_x_rad) * std::cos(theta_y_rad));
}

std::pair<double, double> swing_accelerations(double theta_x, double theta_xd, double theta_y, double theta_yd,
                                              double xdd, double ydd, const model::Cable& pendulum,
                                              double g) {
  const double L = pendulum.length_m, Ld = pendulum.speed_mps;
  const double sx = std::sin(theta_x), cx = std::cos(theta_x), sy = std::sin(theta_y), cy = std::cos(theta_y);
  const double theta_xdd =
      -(2.0 * Ld * cy * theta_xd - 2.0 * L * sy * theta_xd * theta_yd + cx * xdd + g * sx) / (L * cy);
  const double theta_ydd =
      -(2.0 * Ld * theta_yd + L * sy * cy * theta_xd * theta_xd - sx * sy * xdd + cy * ydd + g * cx * sy) / L;
  return {theta_xdd, theta_ydd};
}

double mechanical_energy(const CraneParams& p, const BridgeParams& b, const CraneState3D& s) {
  const model::Cable c = pendulum(p, {s.cable_m, s.cabled_mps, 0.0});
  const double sx = std::sin(s.theta_x_rad), cx = std::cos(s.theta_x_rad);
  const double sy = std::sin(s.theta_y_rad), cy = std::cos(s.theta_y_rad);
  const double L = c.length_m, Ld = c.speed_mps, wx = s.theta_xd_radps, wy = s.theta_yd_radps;
  // ṗ = ṙ + L̇·n + L·ṅ
  const double px = s.xd_mps + Ld * sx * cy + L * (cx * cy * wx - sx * sy * wy);
  const double py = s.yd_mps + Ld * sy + L * cy * wy;
  const double pz = -Ld * cx * cy + L * (sx * cy * wx + cx * sy * wy);
  const double height = -L * cx * cy;
  const double m = p.payload_mass_kg;
  return 0.5 * p.trolley_mass_kg * s.xd_mps * s.xd_mps + 0.5 * b.mass_kg * s.yd_mps * s.yd_mps +
         0.5 * m * (px * px + py * py + pz * pz) + m * p.gravity_mps2 * height;
}

CraneSimulator3D::CraneSimulator3D(const CraneParams& crane, const BridgeParams& bridge, const CraneState3D& initial)
    : crane_(crane), bridge_(bridge), state_(initial) {}

void CraneSimulator3D::advance(double fx, double fy, const HoistSetpoint& hoist, double duration_s, double step_s) {
  const int steps = std::max(1, static_cast<int>(std::ceil(duration_s / step_s - 1e-9)));
  const double h = duration_s / steps;
  Vector8 q;
  q << state_.x_m, state_.xd_mps, state_.y_m, state_.yd_mps, state_.theta_x_rad, state_.theta_xd_radps,
      state_.theta_y_rad, state_.theta_yd_radps;
  for (int i = 0; i < steps; ++i) {
    const double t = i * h;
    const model::Cable c0 = hoist.at(t), c1 = hoist.at(t + 0.5 * h), c2 = hoist.at(t + h);
    const Vector8 k1 = derivative(crane_, bridge_, fx, fy, q, c0);
    const Vector8 k2 = derivative(crane_, bridge_, fx, fy, q + 0.5 * h * k1, c1);
    const Vector8 k3 = derivative(crane_, bridge_, fx, fy, q + 0.5 * h * k2, c1);
    const Vector8 k4 = derivative(crane_, bridge_, fx, fy, q + h * k3, c2);
    q += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  time_s_ += duration_s;
  const model::Cable end = hoist.at(duration_s);
  const Accelerations a = accelerations(crane_, bridge_, fx, fy, q, end);
  state_ = {q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], end.length_m, end.speed_mps, a.xdd, a.ydd};
}

}  // namespace crane::sim
