#pragma once
// Crane dynamics with a bridge (the first part of the bridge-axis work, not yet used by the
// services): a bridge travelling along the runway (y) carries the trolley (x) and the hoist; the
// payload hangs on the cable as a spherical pendulum, its direction (Lee 1998 angles, z up)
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
// following its set-point to second order (as in the one-axis simulator). Not yet modelled here:
// end stops, the brake and the hoist's range (the one-axis CraneSimulator has them).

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

/// The total swing from the vertical, φ = acos(cos θx·cos θy) [rad] (accurate for small swings too).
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

  /// Advances by `duration_s` in fixed steps of at most `step_s`, the trolley force `fx_n` and the
  /// bridge force `fy_n` held, the hoist following `hoist` from the start of the interval.
  void advance(double fx_n, double fy_n, const HoistSetpoint& hoist, double duration_s, double step_s);

  const CraneState3D& state() const { return state_; }
  double time_s() const { return time_s_; }

 private:
  CraneParams crane_;
  BridgeParams bridge_;
  CraneState3D state_;
  double time_s_ = 0.0;
};

}  // namespace crane::sim
