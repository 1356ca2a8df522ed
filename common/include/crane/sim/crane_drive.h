#pragma once
// How the crane obeys a drive command: the one model of it, used by the simulator service (the
// deployed crane, in real time) and by the offline closed loop (`cranectl simulate`, the tests),
// so that both run the same crane. Pure C++ on top of sim::CraneSimulator (the mechanics of a
// one-axis crane) or, for a crane with a bridge, sim::CraneSimulator3D (trolley along the bridge,
// bridge along the runway, the payload swinging in both planes).
//
// In:  advance(command, dt_s, since_s): the newest command the crane accepted (nullopt: none
//      yet), with when it arrived on the crane's clock and on the caller's; the interval to
//      advance [s] and the caller's clock at its start [s]. problem(command): whether a command
//      is within this crane's drive range at all (see below).
// Out: a DriveStep (the force applied, brake and limit switches as the telemetry reports them,
//      and what happened this interval for the log); state() (the trolley's view), state3d()
//      and time_s() after it.
// State: the mechanics (trolley, bridge if any, payload, cable, brake, clock [s]) and the limit
//      switches the trolley and the bridge were at after the last interval.
//
// The rules, in order, for each interval:
//   - A command is fresh while its age on the crane's clock, this interval included, is at most
//     command_timeout_s. No fresh command (commands stopped, or never came) or a command with
//     brake = true: the drive brake holds the trolley and the bridge (speed 0) and the
//     hoist at its current length; forces and set-point are ignored. The crane starts braked.
//   - A fresh command without brake releases the brake and drives: the trolley force (and the
//     bridge force, on a crane with a bridge) held for the interval, the hoist set-point
//     (L, L̇, L̈) extrapolated to second order from when the command arrived to the start of the
//     interval (and on within it, see CraneSimulator::advance).
//   - Limit switches (CraneDriveSettings): at a rail end stop the trolley is stopped, the drive
//     towards that end cut and the brake on until a force inward drives it back; the bridge at a
//     runway end stop likewise; the hoist stops at the ends of its range. At an end stop the
//     applied force towards it is reported as 0 and the crane as braked.
//   - A command outside this crane's drive range (problem(): |F| above 50 (M + m) g, a hoist
//     set-point more than kCableSlackM outside the cable range, a hoist speed above twice the
//     hoist speed limit, an acceleration above 10 g; on a crane with a bridge a bridge force above
//     50 (M_y + m) g, M_y what moves along the runway) is a broken controller's or a stranger's:
//     the caller ignores it (it does not refresh the command age, so the crane brakes after
//     command_timeout_s exactly as when commands are lost).

#include <limits>
#include <optional>
#include <string>
#include <variant>

#include "crane/plan/path_plan.h"
#include "crane/plan/task.h"
#include "crane/sim/crane_dynamics.h"
#include "crane/sim/crane_dynamics_3d.h"

namespace crane::sim {

/// A drive command as the crane receives it (crane_dds::ActuatorCommand).
struct DriveCommand {
  double force_n = 0.0;   ///< trolley force [N]
  HoistSetpoint hoist;    ///< hoist set-point at the command's arrival [m, m/s, m/s²]
  bool brake = false;     ///< holding brake on (force and set-point ignored)
  double bridge_force_n = 0.0;  ///< bridge force [N] (a crane with a bridge; ignored without)
};

/// The newest command a crane accepted, and when it arrived.
struct ReceivedCommand {
  DriveCommand command;
  double received_crane_s = 0.0;  ///< CraneDrive::time_s() when it arrived [s] (its age)
  double received_s = 0.0;        ///< the caller's clock when it arrived [s] (the hoist's extrapolation)
};

/// The drive of a crane's bridge (CraneDriveSettings::bridge; a one-axis crane's drive ignores it).
struct BridgeDriveSettings {
  /// Runway limit switches [m] (infinite: none).
  double end_stop_min_m = -std::numeric_limits<double>::infinity();
  double end_stop_max_m = std::numeric_limits<double>::infinity();
  /// |F_y| a command may ask for [N]: 50 (M_y + m) g, as the trolley's bound (kMaxForceWeights).
  double max_force_n = std::numeric_limits<double>::infinity();
};

struct CraneDriveSettings {
  double command_timeout_s = 0.1;  ///< a command older than this [s] brakes the crane
  double step_s = 2.5e-4;          ///< integrator step [s]
  /// Rail limit switches [m] (infinite: none).
  double end_stop_min_m = -std::numeric_limits<double>::infinity();
  double end_stop_max_m = std::numeric_limits<double>::infinity();
  /// The range a command must lie in; its cable range is also the hoist's range.
  DriveLimits limits{std::numeric_limits<double>::infinity(), kMinCableM, std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  /// The bridge's switches and force range (a crane with a bridge only).
  BridgeDriveSettings bridge;
};

/// The drive of a crane with these parameters and limits: rail end stops `end_stop_overtravel_m`
/// beyond the rail ends (only when both ends are finite), drive range sim::drive_limits().
CraneDriveSettings drive_settings(const CraneParams& params, const plan::CraneLimits& limits,
                                  double end_stop_overtravel_m, double command_timeout_s, double step_s);
/// The drive of a crane with a bridge: the same, and the runway end stops
/// `runway_end_stop_overtravel_m` beyond the runway ends (only when both are finite), the bridge
/// force bound 50 (M_y + m) g (M_y = bridge.mass_kg, m the payload of `params`).
CraneDriveSettings drive_settings(const CraneParams& params, const BridgeParams& bridge,
                                  const plan::CraneLimits& limits, const plan::RunwayLimits& runway,
                                  double end_stop_overtravel_m, double runway_end_stop_overtravel_m,
                                  double command_timeout_s, double step_s);

/// What one interval did.
struct DriveStep {
  double applied_force_n = 0.0;  ///< trolley force applied [N]: 0 braked, or towards an end stop
  /// The brake holds the crane (as the telemetry reports it): brake on, or the trolley at a rail
  /// limit switch, or the bridge at a runway limit switch.
  bool braked = false;
  int end_stop = 0;              ///< +1 / −1: at the rail limit switch of that end
  bool timed_out = false;        ///< the brake came on in this interval because commands stopped
  bool reached_end_stop = false; ///< the trolley arrived at an end stop in this interval
  // A crane with a bridge (zero without one):
  double applied_bridge_force_n = 0.0;  ///< bridge force applied [N]: 0 braked, or towards an end stop
  int end_stop_y = 0;                   ///< +1 / −1: at the runway limit switch of that end
  bool reached_end_stop_y = false;      ///< the bridge arrived at a runway end stop in this interval
};

class CraneDrive {
 public:
  /// A one-axis crane (CraneSimulator): `settings.bridge` and DriveCommand::bridge_force_n are
  /// ignored.
  CraneDrive(const CraneParams& params, const CraneState& initial, const CraneDriveSettings& settings);
  /// A crane with a bridge (CraneSimulator3D), starting at `initial`.
  CraneDrive(const CraneParams& params, const BridgeParams& bridge, const CraneState3D& initial,
             const CraneDriveSettings& settings);

  /// Why `command` is outside this crane's drive range (ignore it then), or nullopt. A brake
  /// command ignores force and set-point, so it is always within range.
  std::optional<std::string> problem(const DriveCommand& command) const;

  /// Advances by `dt_s` under `command`; `since_s` is the caller's clock (that of
  /// ReceivedCommand::received_s) at the start of the interval.
  DriveStep advance(const std::optional<ReceivedCommand>& command, double dt_s, double since_s);

  bool has_bridge() const { return std::holds_alternative<CraneSimulator3D>(sim_); }
  /// The trolley's view: x, ẋ, the swing θ (θx with a bridge), the cable, ẍ.
  const CraneState& state() const;
  /// The whole state; a one-axis crane's has y = 0 and θy = 0.
  CraneState3D state3d() const;
  double time_s() const;
  const CraneDriveSettings& settings() const { return settings_; }
  /// What hangs on the hook from now on (a load attached or released): its mass and the
  /// pendulum's offset from the cable; the drive's force bound stays as set up.
  void set_payload(double mass_kg, double pendulum_offset_m) {
    std::visit([&](auto& sim) { sim.set_payload(mass_kg, pendulum_offset_m); }, sim_);
  }

 private:
  bool braked() const;
  void apply_brake();
  void release_brake();
  /// Advances the mechanics by `dt_s` under these forces and hoist set-point.
  void run(double force_n, double bridge_force_n, const HoistSetpoint& hoist, double dt_s);

  CraneDriveSettings settings_;
  std::variant<CraneSimulator, CraneSimulator3D> sim_;
  CraneState trolley_view_;  // state() of a crane with a bridge
  int end_stop_ = 0;         // the rail switch after the last interval
  int end_stop_y_ = 0;       // the runway switch after the last interval
};

}  // namespace crane::sim
