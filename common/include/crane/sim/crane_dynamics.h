#pragma once
// Crane dynamics for the simulator: a trolley of mass M pulled by force F along its rail, a
// payload of mass m on a cable whose length the hoist sets, Coulomb-like friction on the rail:
//
//   (M + m) ẍ + m L cos θ · θ̈ = F − f_r(ẋ) − m L̈ sin θ − 2 m L̇ θ̇ cos θ + m L θ̇² sin θ
//   cos θ · ẍ + L θ̈ = −2 L̇ θ̇ − g sin θ
//   f_r(ẋ) = f_r0 · tanh(ẋ / ε) − k_r |ẋ| ẋ
//
// L is the pendulum length (see CraneParams::pendulum_offset_m): the cable plus the rigging.
// The hoist is a stiff position servo: the cable follows its set-point (L, L̇, L̈) exactly,
// extrapolated to second order between set-points. Integration is fixed-step classical RK4.
//
// Optional, off unless set: rail end stops (set_end_stops) and the hoist's range
// (set_hoist_range), modelled as a real crane's limit switches. When the trolley reaches an end
// stop moving outward, the switch trips: the trolley is stopped at once (brake on, speed 0) and,
// while it stays at or beyond the switch, any force pushing it further outward is cut and the
// brake holds it (the payload swings on under it but cannot drag it); only a drive force inward
// releases the brake, so a controller can drive it back onto the rail. end_stop() says which
// switch the trolley is at. The hoist stops at either end of its range (the cable length
// is held there, its speed and acceleration zero) whatever its set-point asks.

#include <limits>
#include <optional>
#include <string>

#include "crane/model/kinematics.h"

namespace crane::sim {

struct CraneParams {
  double trolley_mass_kg = 7.0;
  double payload_mass_kg = 1.025;
  double friction_static_n = 4.4;      ///< f_r0
  double friction_epsilon_mps = 0.01;  ///< ε
  double friction_kr_ns2pm2 = -0.5;    ///< k_r
  double gravity_mps2 = 9.81;
  /// The pendulum is longer than the cable by the rigging and the load's centre of mass:
  /// pendulum length = pendulum_scale · (cable + pendulum_offset_m). The scale is 1 for a real
  /// plant; `cranectl simulate --cable-scale` sets it to make the simulated pendulum longer or
  /// shorter than the controller's model over the whole hoist profile.
  double pendulum_offset_m = 0.0;
  double pendulum_scale = 1.0;
};

/// The pendulum (length and its derivatives) of a crane whose cable moves as `cable`.
inline model::Cable pendulum(const CraneParams& params, const model::Cable& cable) {
  return {params.pendulum_scale * (cable.length_m + params.pendulum_offset_m),
          params.pendulum_scale * cable.speed_mps, params.pendulum_scale * cable.accel_mps2};
}

/// The friction law of a travel axis (rail or runway): f(v) = f0·tanh(v/ε) − k_r·|v|·v [N],
/// opposing motion.
double travel_friction(double static_n, double epsilon_mps, double kr_ns2pm2, double speed_mps);
/// f_r(ẋ) [N] of the trolley's rail.
double rail_friction(const CraneParams& params, double trolley_speed_mps);

/// The mechanical state the simulator integrates. Cable values are set by the hoist.
struct CraneState {
  double x_m = 0.0;
  double xd_mps = 0.0;
  double theta_rad = 0.0;
  double thetad_radps = 0.0;
  double cable_m = 1.0;
  double cabled_mps = 0.0;
  double xdd_mps2 = 0.0;  ///< trolley acceleration at the state (output, for telemetry)
};

/// Hoist set-point: the cable follows L(t) = L + L̇·(t − t_cmd) + ½·L̈·(t − t_cmd)².
struct HoistSetpoint {
  double cable_m = 1.0;
  double cabled_mps = 0.0;
  double cabledd_mps2 = 0.0;
  /// The cable `dt_s` after the set-point was given (the hoist's range not applied).
  model::Cable at(double dt_s) const {
    return {cable_m + cabled_mps * dt_s + 0.5 * cabledd_mps2 * dt_s * dt_s, cabled_mps + cabledd_mps2 * dt_s,
            cabledd_mps2};
  }
};

/// The cable `dt_s` after `setpoint` was given, stopped at either end of the hoist's range
/// [min_m, max_m]: held at that end, its speed and acceleration zero.
model::Cable hoist_cable(const HoistSetpoint& setpoint, double dt_s, double min_m, double max_m);

/// The range a drive command must lie in to be applied to one crane (a command outside it is a
/// broken controller or a stranger's, not a command; see drive_command_problem()).
struct DriveLimits {
  double max_force_n = 0.0;           ///< |F|: 50 (M + m) g, i.e. 50 g of trolley acceleration
  double cable_min_m = 0.0;           ///< hoist set-point range [m], the crane's cable range
  double cable_max_m = 0.0;           ///< widened by kCableSlackM (and never down to 0)
  double max_hoist_speed_mps = 0.0;   ///< |L̇|: 2 × the crane's hoist speed limit
  double max_hoist_accel_mps2 = 0.0;  ///< |L̈|: 10 g
};

/// Weight forces (M + m) g a trolley force may reach: an acceleration of 50 g, which no crane drive
/// produces and no controller tracking a plan asks for.
inline constexpr double kMaxForceWeights = 50.0;
/// A hoist set-point may lie this far outside the crane's cable range [m] (rounding, a few cm).
inline constexpr double kCableSlackM = 0.05;
/// The shortest cable the simulator accepts when the crane has no positive minimum [m]: a
/// shorter pendulum swings faster than the integrator can follow.
inline constexpr double kMinCableM = 0.01;

/// The drive limits of a crane with these parameters, cable range [cable_min_m, cable_max_m]
/// (cable_max_m may be infinite) and hoist speed limit.
DriveLimits drive_limits(const CraneParams& params, double cable_min_m, double cable_max_m,
                         double hoist_speed_max_mps);
/// Why a drive command (trolley force, hoist set-point) is outside `limits`, or nullopt when it is
/// within them. The text names the quantity, its value and the limit.
std::optional<std::string> drive_command_problem(double force_n, const HoistSetpoint& hoist,
                                                 const DriveLimits& limits);

class CraneSimulator {
 public:
  CraneSimulator(const CraneParams& params, const CraneState& initial);

  /// Rail limit switches at `min_m` and `max_m` (min_m < max_m; -inf / +inf for none). Off by
  /// default.
  void set_end_stops(double min_m, double max_m);
  /// +1 while the trolley is at or beyond the switch at the +x end, -1 at the -x end, else 0
  /// (always 0 without end stops).
  int end_stop() const;
  /// Number of times a switch tripped (the trolley reached it moving outward).
  int end_stop_trips() const { return trips_; }

  /// The cable stays within [min_m, max_m] (0 < min_m < max_m, max_m may be +inf) whatever the
  /// hoist set-point. Off by default.
  void set_hoist_range(double min_m, double max_m);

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
  /// What hangs on the hook from now on (a load attached or released): its mass and the
  /// pendulum's offset from the cable. The swing angle and its rate are kept.
  void set_payload(double mass_kg, double pendulum_offset_m) {
    params_.payload_mass_kg = mass_kg;
    params_.pendulum_offset_m = pendulum_offset_m;
  }

 private:
  int zone(double x_m) const;  // end_stop() at position x_m

  CraneParams params_;
  CraneState state_;
  double time_s_ = 0.0;
  bool braked_ = false;
  double stop_min_m_ = -std::numeric_limits<double>::infinity();
  double stop_max_m_ = std::numeric_limits<double>::infinity();
  int trips_ = 0;
  double hoist_min_m_ = -std::numeric_limits<double>::infinity();
  double hoist_max_m_ = std::numeric_limits<double>::infinity();
};

}  // namespace crane::sim
