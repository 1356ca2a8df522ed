#pragma once
// Crane dynamics for the simulator: a trolley of mass M pulled by force F along its rail, a
// payload of mass m on a cable whose length the hoist sets, Coulomb-like friction on the rail:
//
//   (M + m) ẍ + m L cos θ · θ̈ = F − f_r(ẋ) − m L̈ sin θ − 2 m L̇ θ̇ cos θ + m L θ̇² sin θ
//   cos θ · ẍ + L θ̈ = −2 L̇ θ̇ − g sin θ
//   f_r(ẋ) = f_r0 · tanh(ẋ / ε) − k_r |ẋ| ẋ
//
// The hoist is a stiff position servo: the cable follows its set-point (L, L̇, L̈) exactly,
// extrapolated to second order between set-points. Integration is fixed-step classical RK4.

#include "crane/model/kinematics.h"

namespace crane::sim {

struct CraneParams {
  double trolley_mass_kg = 7.0;
  double payload_mass_kg = 1.025;
  double friction_static_n = 4.4;      ///< f_r0
  double friction_epsilon_mps = 0.01;  ///< ε
  double friction_kr_ns2pm2 = -0.5;    ///< k_r
  double gravity_mps2 = 9.81;
};

/// f_r(ẋ) [N], opposing motion.
double rail_friction(const CraneParams& params, double trolley_speed_mps);

/// The mechanical state the simulator integrates. Cable values are set by the hoist.
struct CraneState {
  double x_m = 0.0;
  double xd_mps = 0.0;
  double theta_rad = 0.0;
  double thetad_radps = 0.0;
  double cable_m = 1.0;
  double cabled_mps = 0.0;
  double xdd_mps2 = 0.0;     ///< trolley acceleration at the state (output, for telemetry)
};

/// Hoist set-point: the cable follows L(t) = L + L̇·(t − t_cmd) + ½·L̈·(t − t_cmd)².
struct HoistSetpoint {
  double cable_m = 1.0;
  double cabled_mps = 0.0;
  double cabledd_mps2 = 0.0;
};

class CraneSimulator {
 public:
  CraneSimulator(const CraneParams& params, const CraneState& initial);

  /// Advances by `duration_s` in fixed steps of at most `step_s`, the trolley force held
  /// constant and the hoist following `hoist` from the start of the interval.
  void advance(double force_n, const HoistSetpoint& hoist, double duration_s, double step_s);

  /// Brake: stops the trolley and holds the hoist (used on loss of command); the payload keeps
  /// swinging under the stopped trolley. Stays on until release_brake().
  void apply_brake();
  void release_brake();
  bool braked() const { return braked_; }

  const CraneState& state() const { return state_; }
  double time_s() const { return time_s_; }
  const CraneParams& params() const { return params_; }

 private:
  CraneParams params_;
  CraneState state_;
  double time_s_ = 0.0;
  bool braked_ = false;
};

}  // namespace crane::sim
