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

/// The drive of one step: the axes' forces after the limit switches, and which axes are held
/// (braked, or at a switch with no force inward).
struct Drive {
  double fx = 0.0, fy = 0.0;
  bool held_x = false, held_y = false;
};

/// The force-level model solved for the accelerations of the axes not held (a held axis takes
/// none), then (E1)/(E2) for the swing's.
Accelerations accelerations(const CraneParams& p, const BridgeParams& b, const Drive& d, const Vector8& q,
                            const model::Cable& hoist_cable) {
  const model::Cable cable = pendulum(p, hoist_cable);
  const double L = cable.length_m, m = p.payload_mass_kg, g = p.gravity_mps2;
  const double sx = std::sin(q[4]), cx = std::cos(q[4]), sy = std::sin(q[6]), cy = std::cos(q[6]);
  const double wx = q[5], wy = q[7];
  // T = m (t0 − u·a), u the horizontal part of the cable direction, a = (ẍ, ÿ).
  const double t0 = g * cx * cy + L * (cy * cy * wx * wx + wy * wy) - cable.accel_mps2;
  const double ux = sx * cy, uy = sy;
  // (diag(M_x, M_y) + m u uᵀ) a = F' + m t0 u; a held axis's row gives way to its constraint.
  const double a11 = p.trolley_mass_kg + m * ux * ux, a12 = m * ux * uy, a22 = b.mass_kg + m * uy * uy;
  const double r1 = d.fx - rail_friction(p, q[1]) + m * t0 * ux;
  const double r2 = d.fy - runway_friction(b, q[3]) + m * t0 * uy;
  Accelerations a;
  if (!d.held_x && !d.held_y) {
    const double det = a11 * a22 - a12 * a12;
    a.xdd = (r1 * a22 - a12 * r2) / det;
    a.ydd = (a11 * r2 - a12 * r1) / det;
  } else if (!d.held_x) {
    a.xdd = r1 / a11;
  } else if (!d.held_y) {
    a.ydd = r2 / a22;
  }
  std::tie(a.theta_xdd, a.theta_ydd) = swing_accelerations(q[4], wx, q[6], wy, a.xdd, a.ydd, cable, g);
  return a;
}

Vector8 derivative(const CraneParams& p, const BridgeParams& b, const Drive& drive, const Vector8& q,
                   const model::Cable& cable) {
  const Accelerations a = accelerations(p, b, drive, q, cable);
  Vector8 d;
  d << (drive.held_x ? 0.0 : q[1]), a.xdd, (drive.held_y ? 0.0 : q[3]), a.ydd, q[5], a.theta_xdd, q[7],
      a.theta_ydd;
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

int CraneSimulator3D::EndStops::zone(double position_m) const {
  if (position_m >= max_m) return 1;
  if (position_m <= min_m) return -1;
  return 0;
}

void CraneSimulator3D::set_rail_end_stops(double min_m, double max_m) {
  rail_.min_m = min_m;
  rail_.max_m = max_m;
}

void CraneSimulator3D::set_runway_end_stops(double min_m, double max_m) {
  runway_.min_m = min_m;
  runway_.max_m = max_m;
}

void CraneSimulator3D::set_hoist_range(double min_m, double max_m) {
  hoist_min_m_ = min_m;
  hoist_max_m_ = max_m;
}

void CraneSimulator3D::apply_brake() {
  braked_ = true;
  state_.xd_mps = 0.0;
  state_.yd_mps = 0.0;
  state_.xdd_mps2 = 0.0;
  state_.ydd_mps2 = 0.0;
  state_.cabled_mps = 0.0;
}

void CraneSimulator3D::advance(double fx, double fy, const HoistSetpoint& setpoint, double duration_s,
                               double step_s) {
  if (!(duration_s > 0.0)) return;
  // Braked, the hoist holds the cable where it is.
  const HoistSetpoint hoist = braked_ ? HoistSetpoint{state_.cable_m, 0.0, 0.0} : setpoint;
  const auto cable_at = [&](double t) { return hoist_cable(hoist, t, hoist_min_m_, hoist_max_m_); };
  // The drive for one step, decided at its start (the switches act between steps, as in
  // CraneSimulator): an axis at a switch with no force inward has its drive cut and is held
  // (speed set to 0); the brake holds both.
  const auto drive = [&](Vector8& q) {
    Drive d{fx, fy, braked_, braked_};
    if (braked_) return d;
    const auto hold = [](const EndStops& stops, double position_m, double& force_n, double& speed_mps) {
      const int end = stops.zone(position_m);
      if (end == 0 || end * force_n < 0.0) return false;
      force_n = 0.0;
      speed_mps = 0.0;
      return true;
    };
    d.held_x = hold(rail_, q[0], d.fx, q[1]);
    d.held_y = hold(runway_, q[2], d.fy, q[3]);
    return d;
  };
  // A switch trips when its axis reaches it moving outward: the axis is stopped at once.
  const auto trip = [](EndStops& stops, int zone_before, double position_m, double& speed_mps) {
    const int zone_after = stops.zone(position_m);
    if (zone_after == 0 || !(zone_after * speed_mps > 0.0)) return;
    if (zone_before != zone_after) ++stops.trips;
    speed_mps = 0.0;
  };
  const int steps = std::max(1, static_cast<int>(std::ceil(duration_s / step_s - 1e-9)));
  const double h = duration_s / steps;
  Vector8 q;
  q << state_.x_m, state_.xd_mps, state_.y_m, state_.yd_mps, state_.theta_x_rad, state_.theta_xd_radps,
      state_.theta_y_rad, state_.theta_yd_radps;
  for (int i = 0; i < steps; ++i) {
    const double t = i * h;
    const int x_before = rail_.zone(q[0]), y_before = runway_.zone(q[2]);
    const Drive d = drive(q);
    const model::Cable c0 = cable_at(t), c1 = cable_at(t + 0.5 * h), c2 = cable_at(t + h);
    const Vector8 k1 = derivative(crane_, bridge_, d, q, c0);
    const Vector8 k2 = derivative(crane_, bridge_, d, q + 0.5 * h * k1, c1);
    const Vector8 k3 = derivative(crane_, bridge_, d, q + 0.5 * h * k2, c1);
    const Vector8 k4 = derivative(crane_, bridge_, d, q + h * k3, c2);
    q += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    trip(rail_, x_before, q[0], q[1]);
    trip(runway_, y_before, q[2], q[3]);
  }
  time_s_ += duration_s;
  const model::Cable end = cable_at(duration_s);
  const Drive d = drive(q);
  const Accelerations a = accelerations(crane_, bridge_, d, q, end);
  state_ = {q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], end.length_m, end.speed_mps, a.xdd, a.ydd};
}

}  // namespace crane::sim
