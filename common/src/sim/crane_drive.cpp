#include "crane/sim/crane_drive.h"

#include "crane/util/text.h"

#include <cmath>

namespace crane::sim {
namespace {

/// The one-axis crane's state as a crane with a bridge sees it: the bridge at 0, no swing across.
CraneState3D as_3d(const CraneState& s) {
  CraneState3D out;
  out.x_m = s.x_m;
  out.xd_mps = s.xd_mps;
  out.theta_x_rad = s.theta_rad;
  out.theta_xd_radps = s.thetad_radps;
  out.cable_m = s.cable_m;
  out.cabled_mps = s.cabled_mps;
  out.xdd_mps2 = s.xdd_mps2;
  return out;
}

/// The trolley's view of a crane with a bridge.
CraneState trolley_view(const CraneState3D& s) {
  CraneState out;
  out.x_m = s.x_m;
  out.xd_mps = s.xd_mps;
  out.theta_rad = s.theta_x_rad;
  out.thetad_radps = s.theta_xd_radps;
  out.cable_m = s.cable_m;
  out.cabled_mps = s.cabled_mps;
  out.xdd_mps2 = s.xdd_mps2;
  return out;
}

}  // namespace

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

CraneDriveSettings drive_settings(const CraneParams& params, const BridgeParams& bridge,
                                  const plan::CraneLimits& limits, const plan::RunwayLimits& runway,
                                  double end_stop_overtravel_m, double runway_end_stop_overtravel_m,
                                  double command_timeout_s, double step_s) {
  CraneDriveSettings s = drive_settings(params, limits, end_stop_overtravel_m, command_timeout_s, step_s);
  // The runway end stops just beyond the runway ends (a runway without ends has none).
  if (std::isfinite(runway.runway_min_m) && std::isfinite(runway.runway_max_m)) {
    s.bridge.end_stop_min_m = runway.runway_min_m - runway_end_stop_overtravel_m;
    s.bridge.end_stop_max_m = runway.runway_max_m + runway_end_stop_overtravel_m;
  }
  s.bridge.max_force_n = kMaxForceWeights * (bridge.mass_kg + params.payload_mass_kg) * params.gravity_mps2;
  return s;
}

CraneDrive::CraneDrive(const CraneParams& params, const CraneState& initial, const CraneDriveSettings& settings)
    : settings_(settings), sim_(std::in_place_type<CraneSimulator>, params, initial) {
  auto& sim = std::get<CraneSimulator>(sim_);
  sim.set_end_stops(settings.end_stop_min_m, settings.end_stop_max_m);
  sim.set_hoist_range(settings.limits.cable_min_m, settings.limits.cable_max_m);
  // Start braked: nothing drives the crane until a controller commands it.
  sim.apply_brake();
}

CraneDrive::CraneDrive(const CraneParams& params, const BridgeParams& bridge, const CraneState3D& initial,
                       const CraneDriveSettings& settings)
    : settings_(settings), sim_(std::in_place_type<CraneSimulator3D>, params, bridge, initial) {
  auto& sim = std::get<CraneSimulator3D>(sim_);
  sim.set_rail_end_stops(settings.end_stop_min_m, settings.end_stop_max_m);
  sim.set_runway_end_stops(settings.bridge.end_stop_min_m, settings.bridge.end_stop_max_m);
  sim.set_hoist_range(settings.limits.cable_min_m, settings.limits.cable_max_m);
  sim.apply_brake();
  trolley_view_ = trolley_view(sim.state());
}

std::optional<std::string> CraneDrive::problem(const DriveCommand& command) const {
  if (command.brake) return std::nullopt;
  if (auto trolley = drive_command_problem(command.force_n, command.hoist, settings_.limits)) return trolley;
  if (has_bridge() && !(std::abs(command.bridge_force_n) <= settings_.bridge.max_force_n)) {
    return "bridge force " + text::number(command.bridge_force_n) + " N beyond +-" +
           text::number(settings_.bridge.max_force_n) + " N";
  }
  return std::nullopt;
}

DriveStep CraneDrive::advance(const std::optional<ReceivedCommand>& command, double dt_s, double since_s) {
  DriveStep step;
  // The age of the newest command on the crane's clock, this interval included: a caller that
  // advances the crane late never ages a command by its own lateness.
  const bool fresh = command && time_s() + dt_s - command->received_crane_s <= settings_.command_timeout_s;
  if (!fresh || command->command.brake) {
    // No fresh command, or the controller asks for the brake: trolley and bridge held, hoist held.
    if (!braked()) {
      step.timed_out = !fresh && command;
      apply_brake();
    }
    run(0.0, 0.0, HoistSetpoint{state().cable_m, 0.0, 0.0}, dt_s);
  } else {
    if (braked()) release_brake();
    // The hoist set-point, carried forward from when the command arrived (the hoist's range
    // stops it at either end, see CraneSimulator::set_hoist_range).
    const DriveCommand& c = command->command;
    const double tau = since_s - command->received_s;
    const model::Cable carried = c.hoist.at(tau);
    const HoistSetpoint hoist{carried.length_m, carried.speed_mps, carried.accel_mps2};
    step.applied_force_n = c.force_n;
    if (has_bridge()) step.applied_bridge_force_n = c.bridge_force_n;
    run(step.applied_force_n, step.applied_bridge_force_n, hoist, dt_s);
  }
  // The limit switches: the drive towards an end is cut at its switch.
  if (const auto* one_axis = std::get_if<CraneSimulator>(&sim_)) {
    step.end_stop = one_axis->end_stop();
  } else {
    const auto& bridge = std::get<CraneSimulator3D>(sim_);
    step.end_stop = bridge.end_stop_x();
    step.end_stop_y = bridge.end_stop_y();
  }
  if (step.end_stop * step.applied_force_n > 0.0) step.applied_force_n = 0.0;
  if (step.end_stop_y * step.applied_bridge_force_n > 0.0) step.applied_bridge_force_n = 0.0;
  step.reached_end_stop = step.end_stop != end_stop_ && step.end_stop != 0;
  step.reached_end_stop_y = step.end_stop_y != end_stop_y_ && step.end_stop_y != 0;
  end_stop_ = step.end_stop;
  end_stop_y_ = step.end_stop_y;
  step.braked = braked() || step.end_stop != 0 || step.end_stop_y != 0;
  return step;
}

const CraneState& CraneDrive::state() const {
  if (const auto* one_axis = std::get_if<CraneSimulator>(&sim_)) return one_axis->state();
  return trolley_view_;
}

CraneState3D CraneDrive::state3d() const {
  if (const auto* one_axis = std::get_if<CraneSimulator>(&sim_)) return as_3d(one_axis->state());
  return std::get<CraneSimulator3D>(sim_).state();
}

double CraneDrive::time_s() const {
  return std::visit([](const auto& sim) { return sim.time_s(); }, sim_);
}

bool CraneDrive::braked() const {
  return std::visit([](const auto& sim) { return sim.braked(); }, sim_);
}

void CraneDrive::apply_brake() {
  std::visit([](auto& sim) { sim.apply_brake(); }, sim_);
  if (const auto* bridge = std::get_if<CraneSimulator3D>(&sim_)) trolley_view_ = trolley_view(bridge->state());
}

void CraneDrive::release_brake() {
  std::visit([](auto& sim) { sim.release_brake(); }, sim_);
}

void CraneDrive::run(double force_n, double bridge_force_n, const HoistSetpoint& hoist, double dt_s) {
  if (auto* one_axis = std::get_if<CraneSimulator>(&sim_)) {
    one_axis->advance(force_n, hoist, dt_s, settings_.step_s);
    return;
  }
  auto& bridge = std::get<CraneSimulator3D>(sim_);
  bridge.advance(force_n, bridge_force_n, hoist, dt_s, settings_.step_s);
  trolley_view_ = trolley_view(bridge.state());
}

}  // namespace crane::sim
