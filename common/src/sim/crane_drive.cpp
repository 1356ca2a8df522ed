#include "crane/sim/crane_drive.h"

#include <cmath>

namespace crane::sim {

CraneDriveSettings drive_settings(const CraneParams& params, const plan::CraneLimits& limits,
                                  double end_stop_overtravel_m, double command_timeout_s, double step_s) {
  CraneDriveSettings s;
  s.command_timeout_s = command_timeout_s;
  s.step_s = step_s;
  // The rail end stops just beyond the rail ends (a rail without ends has none).
  if (std::isfinite(limits.rail_min_m) && std::isfinite(limits.rail_max_m)) {
    s.end_stop_min_m = limits.rail_min_m - end_stop_overtravel_m;
    s.end_stop_max_m = limits.rail_max_m + end_stop_overtravel_m;
  }
  s.limits = drive_limits(params, limits.cable_min_m, limits.cable_max_m, limits.hoist_speed_max_mps);
  return s;
}

CraneDrive::CraneDrive(const CraneParams& params, const CraneState& initial, const CraneDriveSettings& settings)
    : settings_(settings), sim_(params, initial) {
  sim_.set_end_stops(settings.end_stop_min_m, settings.end_stop_max_m);
  sim_.set_hoist_range(settings.limits.cable_min_m, settings.limits.cable_max_m);
  // Start braked: nothing drives the crane until a controller commands it.
  sim_.apply_brake();
}

std::optional<std::string> CraneDrive::problem(const DriveCommand& command) const {
  if (command.brake) return std::nullopt;
  return drive_command_problem(command.force_n, command.hoist, settings_.limits);
}

DriveStep CraneDrive::advance(const std::optional<ReceivedCommand>& command, double dt_s, double since_s) {
  DriveStep step;
  // The age of the newest command on the crane's clock, this interval included: a caller that
  // advances the crane late never ages a command by its own lateness.
  const bool fresh = command && sim_.time_s() + dt_s - command->received_crane_s <= settings_.command_timeout_s;
  if (!fresh || command->command.brake) {
    // No fresh command, or the controller asks for the brake: trolley held, hoist held.
    if (!sim_.braked()) {
      step.timed_out = !fresh && command;
      sim_.apply_brake();
    }
    sim_.advance(0.0, HoistSetpoint{sim_.state().cable_m, 0.0, 0.0}, dt_s, settings_.step_s);
  } else {
    if (sim_.braked()) sim_.release_brake();
    // The hoist set-point, carried forward from when the command arrived (the hoist's range
    // stops it at either end, see CraneSimulator::set_hoist_range).
    const DriveCommand& c = command->command;
    const double tau = since_s - command->received_s;
    const model::Cable carried = c.hoist.at(tau);
    const HoistSetpoint hoist{carried.length_m, carried.speed_mps, carried.accel_mps2};
    step.applied_force_n = c.force_n;
    sim_.advance(step.applied_force_n, hoist, dt_s, settings_.step_s);
  }
  // The limit switches: the drive towards an end is cut at its switch.
  step.end_stop = sim_.end_stop();
  if (step.end_stop * step.applied_force_n > 0.0) step.applied_force_n = 0.0;
  step.reached_end_stop = step.end_stop != end_stop_ && step.end_stop != 0;
  end_stop_ = step.end_stop;
  step.braked = sim_.braked() || step.end_stop != 0;
  return step;
}

}  // namespace crane::sim
