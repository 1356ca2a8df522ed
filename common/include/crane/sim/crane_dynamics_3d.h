#pragma once
// Crane dynamics with a bridge (what sim::CraneDrive runs for a crane with a bridge, in the
// simulator service and cranectl simulate): a bridge travelling along the runway (y) carries the
// trolley (x) and the hoist; the payload hangs on the cable as a spherical pendulum, its direction
// (Lee 1998 angles, z up)
//
//   n = (sin θx·cos θy,  sin θy,  −cos θx·cos θy),   total swing φ = acos(cos θx·cos θy).
//
// θx is the swing in the trolley's direction, θy out of that plane. With the axis accelerations
// ẍ, ÿ and the pendulum length L(t) (cable plus rigging, as in crane_dynamics.h):
//
//   (E1) L·cθy·θ̈x + 2L̇·cθy·θ̇x − 2L·sθy·θ̇x·θ̇y + cθx·ẍ + g·sθx = 0
//   (E2) L·θ̈y + 2L̇·θ̇y + L·sθy·cθy·θ̇x² − sθx·sθy·ẍ + cθy·ÿ + g·cθx·sθy = 0
//
// and at force level, with the cable tension T = m·(g·cθx·cθy + L·(c²θy·θ̇x² + θ̇y²)
// − sθx·cθy·ẍ − sθy·ÿ − L̈):
//
//   M_x·ẍ = F_x − f_x(ẋ) + T·sθx·cθy        (trolley, mass M_x)
//   M_y·ÿ = F_y − f_y(ẏ) + T·sθy            (bridge plus trolley, mass M_y)
//
// each axis with its own friction law f(v) = f0·tanh(v/ε) − k_r·|v|·v. With θy = 0 and no bridge
// force the bridge stays put and (E1) with the trolley's equation is crane_dynamics.h's one-axis
// model exactly. common/METHOD.md derives the model; swing_accelerations() is (E1)/(E2) alone,
// for prescribed axis accelerations (checking a plan against the exact model).
//
// Integration: fixed-step classical RK4, the forces held over a step, the hoist a stiff servo
// following its set-point to second order (as in the one-axis simulator).
//
// Optional, off unless set, as in the one-axis CraneSimulator: limit switches on each travel
// axis (set_rail_end_stops for the trolley along x, set_runway_end_stops for the bridge along y)
// and the hoist's range (set_hoist_range). An axis that reaches one of its switches moving
// outward trips it: that axis is stopped at once and, while it stays at or beyond the switch, any
// force pushing it further outward is cut and it is held (speed 0; the payload swings on, the
// other axis moves freely); only a drive force inward releases it. A held axis takes no
// acceleration: the other axis and the swing then obey the model with that axis fixed. The
// holding brake (apply_brake) holds both axes and the hoist at its current length.

#include <limits>

#include "crane/model/kinematics.h"
#include "crane/sim/crane_dynamics.h"

namespace crane::sim {

/// What moves along the runway: the bridge and the trolley it carries.
struct BridgeParams {
  double mass_kg = 20.0;               ///< M_y, bridge plus trolley (the payload apart)
  double friction_static_n = 4.4;      ///< f0 of the runway
  double friction_epsilon_mps = 0.01;  ///< ε
  double friction_kr_ns2pm2 = -0.5;    ///< k_r
};

/// f_y(ẏ) [N], opposing the bridge's motion.
double runway_friction(const BridgeParams& bridge, double bridge_speed_mps);

/// The mechanical state of a crane with a bridge. Cable values are set by the hoist.
struct CraneState3D {
  double x_m = 0.0, xd_mps = 0.0;  ///< trolley along the bridge
  double y_m = 0.0, yd_mps = 0.0;  ///< bridge along the runway
  double theta_x_rad = 0.0, theta_xd_radps = 0.0;
  double theta_y_rad = 0.0, theta_yd_radps = 0.0;
  double cable_m = 1.0, cabled_mps = 0.0;
  double xdd_mps2 = 0.0, ydd_mps2 = 0.0;  ///< the axes' accelerations at the state (outputs)
};

/// The total swing from the vertical, φ = acos(cos θx·cos θy) [rad], computed as
/// atan2(hypot(sin θx·cos θy, sin θy), cos θx·cos θy) so that it is accurate for small swings too.
double total_swing(double theta_x_rad, double theta_y_rad);

/// (θ̈x, θ̈y) from (E1)/(E2) for prescribed axis accelerations and pendulum `pendulum`.
std::pair<double, double> swing_accelerations(double theta_x, double theta_xd, double theta_y, double theta_yd,
                                              double xdd, double ydd, const model::Cable& pendulum,
                                              double gravity_mps2);

/// The energy of the moving parts [J]: trolley, bridge, payload (kinetic) and the payload's
/// height (potential, zero at the trolley). Kept without drives, friction and hoisting.
double mechanical_energy(const CraneParams& crane, const BridgeParams& bridge, const CraneState3D& state);

class CraneSimulator3D {
 public:
  /// `crane`: the trolley and payload as in the one-axis model; `bridge`: the runway axis.
  CraneSimulator3D(const CraneParams& crane, const BridgeParams& bridge, const CraneState3D& initial);

  /// The trolley's rail limit switches at `min_m` and `max_m` along x (min_m < max_m; -inf / +inf
  /// for none). Off by default.
  void set_rail_end_stops(double min_m, double max_m);
  /// The bridge's runway limit switches along y, as set_rail_end_stops. Off by default.
  void set_runway_end_stops(double min_m, double max_m);
  /// +1 while the trolley is at or beyond the switch at the +x end, -1 at the -x end, else 0.
  int end_stop_x() const { return rail_.zone(state_.x_m); }
  /// The same for the bridge along y.
  int end_stop_y() const { return runway_.zone(state_.y_m); }
  /// Number of times a rail (x) or runway (y) switch tripped (its axis reached it moving outward).
  int end_stop_trips_x() const { return rail_.trips; }
  int end_stop_trips_y() const { return runway_.trips; }

  /// The cable stays within [min_m, max_m] (0 < min_m < max_m, max_m may be +inf) whatever the
  /// hoist set-point. Off by default.
  void set_hoist_range(double min_m, double max_m);

  /// Advances by `duration_s` in fixed steps of at most `step_s`, the trolley force `fx_n` and the
  /// bridge force `fy_n` held, the hoist following `hoist` from the start of the interval.
  void advance(double fx_n, double fy_n, const HoistSetpoint& hoist, double duration_s, double step_s);

  /// Brake: stops trolley and bridge and holds the hoist; the payload keeps swinging under them.
  /// Stays on until release_brake().
  void apply_brake();
  void release_brake() { braked_ = false; }
  bool braked() const { return braked_; }

  const CraneState3D& state() const { return state_; }
  double time_s() const { return time_s_; }
  const CraneParams& crane() const { return crane_; }
  const BridgeParams& bridge() const { return bridge_; }
  /// What hangs on the hook from now on, as CraneSimulator::set_payload.
  void set_payload(double mass_kg, double pendulum_offset_m) {
    crane_.payload_mass_kg = mass_kg;
    crane_.pendulum_offset_m = pendulum_offset_m;
  }

 private:
  /// The limit switches of one travel axis.
  struct EndStops {
    double min_m = -std::numeric_limits<double>::infinity();
    double max_m = std::numeric_limits<double>::infinity();
    int trips = 0;
    int zone(double position_m) const;  // +1 / -1 at or beyond the switch at that end, else 0
  };

  CraneParams crane_;
  BridgeParams bridge_;
  CraneState3D state_;
  double time_s_ = 0.0;
  bool braked_ = false;
  EndStops rail_, runway_;
  double hoist_min_m_ = -std::numeric_limits<double>::infinity();
  double hoist_max_m_ = std::numeric_limits<double>::infinity();
};

}  // namespace crane::sim
