#include "crane/control/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <random>
#include <limits>
#include <numbers>

namespace crane::control {

ClosedLoopResult run_closed_loop(const plan::Trajectory& trajectory, const ControllerCoreSettings& controller,
                                 const sim::CraneParams& crane, const ClosedLoopSettings& settings,
                                 const std::function<void(const ClosedLoopRecord&)>& log) {
  const auto& task = trajectory.task();
  sim::CraneState initial;
  initial.x_m = task.start_m;
  initial.cable_m = task.cable_start_m;
  initial.theta_rad = settings.initial_swing_rad;
  sim::CraneDrive drive(crane, initial,
                        sim::drive_settings(crane, controller.limits, settings.end_stop_overtravel_m,
                                            settings.command_timeout_s, settings.sim_step_s));
  std::optional<sim::ReceivedCommand> accepted;  // the newest command within the drive's range
  sim::DriveStep drive_step;                     // what the crane's telemetry reports of its drive
  drive_step.braked = true;                      // the crane starts braked
  std::mt19937_64 noise_source(settings.noise_seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  // What the crane's telemetry said at each tick, for a delayed measurement (oldest first).
  std::deque<Measurement> sent;
  ControllerCoreSettings core_settings = controller;
  core_settings.rate_hz = settings.control_rate_hz;
  ControllerCore core(core_settings);
  core.execute(MoveOrder{"offline", trajectory});

  constexpr double kDeg = 180.0 / std::numbers::pi;
  const double period = 1.0 / settings.control_rate_hz;
  const double end = trajectory.duration_s();
  ClosedLoopResult result;
  result.duration_s = end;
  double sum_sq = 0.0;
  long tracked = 0;
  std::optional<double> stop_command_s, rest_s;
  double run_until = end + settings.settle_s;
  // Bounded: the planned move, a stop, and the settle window after whichever ends last.
  const long max_ticks = std::lround(std::ceil((end + 2.0 * settings.settle_s + 120.0) / period));
  for (long i = 0; i < max_ticks; ++i) {
    const double t = i * period;
    // A move's run lasts until the controller reports it done (the settle window, and with swing
    // feedback until its correction is back), a stop's until the settle window after its rest.
    if (t > run_until && (stop_command_s || core.mode() != Mode::kSettling)) break;
    if (!stop_command_s && settings.estop_at_s && t >= *settings.estop_at_s) {
      core.emergency_stop();
      stop_command_s = t;
    } else if (!stop_command_s && settings.cancel_at_s && t >= *settings.cancel_at_s) {
      core.cancel("");
      stop_command_s = t;
    }
    const sim::CraneState& state = drive.state();
    Measurement now;
    now.crane_time_s = drive.time_s();
    now.x_m = state.x_m;
    now.xd_mps = state.xd_mps;
    now.cable_m = state.cable_m;
    now.cabled_mps = state.cabled_mps;
    now.theta_rad = state.theta_rad;
    now.thetad_radps = state.thetad_radps;
    now.braked = drive_step.braked;
    now.end_stop = drive_step.end_stop;
    if (settings.sensor_noise_rad > 0.0) {
      const double length = sim::pendulum(crane, {state.cable_m, 0.0, 0.0}).length_m;
      now.theta_rad += settings.sensor_noise_rad * noise(noise_source);
      now.thetad_radps += settings.sensor_noise_rad * std::sqrt(crane.gravity_mps2 / length) * noise(noise_source);
    }
    sent.push_back(now);
    while (sent.size() > 1 && sent[1].crane_time_s <= now.crane_time_s - settings.telemetry_delay_s + 1e-12) {
      sent.pop_front();
    }
    Measurement m = sent.front();
    m.received_s = t;
    const StepOutput out = core.step(t, m);
    for (const Status& s : out.reports) {
      if (s.refusals > 0 && result.refusal.empty()) result.refusal = s.refusal_code + ": " + s.refusal_text;
      const bool at_rest = s.state == Reported::kStopped || (s.state == Reported::kEmergencyStop && s.trolley_at_rest);
      if (stop_command_s && !rest_s && at_rest) {
        rest_s = t;
        run_until = t + settings.settle_s;
      }
    }
    if (!result.refusal.empty()) break;
    const Command command = out.command.value_or(Command{0.0, state.cable_m, 0.0, 0.0, true});
    const auto ref = trajectory.at(t);
    if (t <= end && !stop_command_s) {
      const double e = ref.x_m - state.x_m;
      sum_sq += e * e;
      ++tracked;
    }
    if (log) log({t, ref, state, command.force_n, command.cable_m});
    result.max_force_n = std::max(result.max_force_n, std::abs(command.force_n));
    // The crane obeys the command as the deployed simulator does (sim::CraneDrive); it arrives at
    // once, on the crane's clock t.
    const sim::DriveCommand drive_command{command.force_n,
                                          {command.cable_m, command.cabled_mps, command.cabledd_mps2},
                                          command.brake};
    if (!drive.problem(drive_command)) accepted = sim::ReceivedCommand{drive_command, drive.time_s(), t};
    drive_step = drive.advance(accepted, period, t);
    const auto& next = drive.state();
    const double swing_deg = std::abs(next.theta_rad) * kDeg;
    result.max_swing_deg = std::max(result.max_swing_deg, swing_deg);
    result.max_speed_mps = std::max(result.max_speed_mps, std::abs(next.xd_mps));
    const bool after = stop_command_s ? rest_s.has_value() : t + period >= end;
    if (after) result.residual_swing_deg = std::max(result.residual_swing_deg, swing_deg);
  }
  result.final_position_m = drive.state().x_m;
  {
    const sim::CraneState& last = drive.state();
    const double length = sim::pendulum(crane, {last.cable_m, 0.0, 0.0}).length_m;
    result.end_swing_amplitude_deg =
        std::sqrt(last.theta_rad * last.theta_rad + last.thetad_radps * last.thetad_radps * length / crane.gravity_mps2) *
        kDeg;
  }
  result.final_position_error_mm = std::abs(drive.state().x_m - task.target_m) * 1e3;
  result.rms_tracking_error_mm = tracked > 0 ? std::sqrt(sum_sq / tracked) * 1e3 : 0.0;
  if (stop_command_s) {
    result.stop_time_s = rest_s ? *rest_s - *stop_command_s : std::numeric_limits<double>::quiet_NaN();
  }
  result.final_state = core.status().state;
  return result;
}

ClosedLoopResult run_closed_loop(const plan::Trajectory& trajectory, const PdController& controller,
                                 const sim::CraneParams& crane, const ClosedLoopSettings& settings,
                                 const std::function<void(const ClosedLoopRecord&)>& log) {
  ControllerCoreSettings core;
  core.pd = controller.settings();
  // No crane limits beyond what the trajectory itself needs (its own speed, swing and cable).
  core.limits = plan::CraneLimits{};
  core.limits.trolley_speed_max_mps = plan::CraneLimits::kNone;
  core.limits.hoist_speed_max_mps = plan::CraneLimits::kNone;
  core.limits.swing_limit_rad = std::numbers::pi / 2.0 - 1e-6;
  core.limits.gravity_mps2 = crane.gravity_mps2;
  core.settle_s = settings.settle_s;
  core.telemetry_timeout_s = std::numeric_limits<double>::infinity();
  return run_closed_loop(trajectory, core, crane, settings, log);
}

}  // namespace crane::control

namespace crane::control {

PlanarClosedLoopResult run_planar_closed_loop(const plan::Trajectory& along, const plan::PathFrame& path,
                                              const ControllerCoreSettings& controller,
                                              const sim::CraneParams& crane, const sim::BridgeParams& bridge,
                                              const ClosedLoopSettings& settings,
                                              const std::function<void(const PlanarClosedLoopRecord&)>& log) {
  const plan::PlanarSample start = path.map(along.at(0.0));
  const plan::PlanarSample target = path.map(along.at(along.duration_s()));
  sim::CraneState3D initial;
  initial.x_m = start.x_m;
  initial.y_m = start.y_m;
  initial.cable_m = start.cable_m;
  initial.theta_x_rad = settings.initial_swing_rad;
  // The crane obeys as the deployed simulator makes a crane with a bridge obey (sim::CraneDrive:
  // brake on both axes, command age, end stops on the rail and the runway, the hoist's range).
  const plan::RunwayLimits runway = controller.bridge ? controller.bridge->runway : plan::RunwayLimits{};
  sim::CraneDrive drive(crane, bridge, initial,
                        sim::drive_settings(crane, bridge, controller.limits, runway, settings.end_stop_overtravel_m,
                                            settings.end_stop_overtravel_m, settings.command_timeout_s,
                                            settings.sim_step_s));
  std::optional<sim::ReceivedCommand> accepted;
  sim::DriveStep drive_step;
  drive_step.braked = true;  // the crane starts braked
  ControllerCoreSettings core_settings = controller;
  core_settings.rate_hz = settings.control_rate_hz;
  ControllerCore core(core_settings);
  core.execute(MoveOrder{"offline", along, 0.0, path});

  constexpr double kDeg = 180.0 / std::numbers::pi;
  const double period = 1.0 / settings.control_rate_hz;
  const double end = along.duration_s();
  PlanarClosedLoopResult result;
  result.duration_s = end;
  std::optional<double> stop_command_s, rest_s;
  double run_until = end + settings.settle_s;
  const long max_ticks = std::lround(std::ceil((end + 2.0 * settings.settle_s + 120.0) / period));
  for (long i = 0; i < max_ticks; ++i) {
    const double t = i * period;
    if (t > run_until && (stop_command_s || core.mode() != Mode::kSettling)) break;
    if (!stop_command_s && settings.estop_at_s && t >= *settings.estop_at_s) {
      core.emergency_stop();
      stop_command_s = t;
    } else if (!stop_command_s && settings.cancel_at_s && t >= *settings.cancel_at_s) {
      core.cancel("");
      stop_command_s = t;
    }
    const sim::CraneState3D state = drive.state3d();
    Measurement m;
    m.crane_time_s = drive.time_s();
    m.x_m = state.x_m;
    m.xd_mps = state.xd_mps;
    m.y_m = state.y_m;
    m.yd_mps = state.yd_mps;
    m.cable_m = state.cable_m;
    m.cabled_mps = state.cabled_mps;
    m.theta_rad = state.theta_x_rad;
    m.thetad_radps = state.theta_xd_radps;
    m.theta_y_rad = state.theta_y_rad;
    m.theta_yd_radps = state.theta_yd_radps;
    m.braked = drive_step.braked;
    m.end_stop = drive_step.end_stop;
    m.end_stop_y = drive_step.end_stop_y;
    m.received_s = t;
    const StepOutput out = core.step(t, m);
    for (const Status& s : out.reports) {
      if (s.refusals > 0 && result.refusal.empty()) result.refusal = s.refusal_code + ": " + s.refusal_text;
      const bool at_rest =
          s.state == Reported::kStopped || (s.state == Reported::kEmergencyStop && s.trolley_at_rest);
      if (stop_command_s && !rest_s && at_rest) {
        rest_s = t;
        run_until = t + settings.settle_s;
      }
    }
    if (!result.refusal.empty()) break;
    const Command command = out.command.value_or(Command{0.0, state.cable_m, 0.0, 0.0, true});
    if (log) log({t, path.map(along.at(t)), state, command.force_n, command.bridge_force_n, command.cable_m});
    const sim::DriveCommand drive_command{command.force_n,
                                          {command.cable_m, command.cabled_mps, command.cabledd_mps2},
                                          command.brake,
                                          command.bridge_force_n};
    if (!drive.problem(drive_command)) accepted = sim::ReceivedCommand{drive_command, drive.time_s(), t};
    drive_step = drive.advance(accepted, period, t);
    result.max_trolley_force_n = std::max(result.max_trolley_force_n, std::abs(drive_step.applied_force_n));
    result.max_bridge_force_n = std::max(result.max_bridge_force_n, std::abs(drive_step.applied_bridge_force_n));
    const sim::CraneState3D next = drive.state3d();
    const double swing_deg = sim::total_swing(next.theta_x_rad, next.theta_y_rad) * kDeg;
    result.max_swing_deg = std::max(result.max_swing_deg, swing_deg);
    result.max_trolley_speed_mps = std::max(result.max_trolley_speed_mps, std::abs(next.xd_mps));
    result.max_bridge_speed_mps = std::max(result.max_bridge_speed_mps, std::abs(next.yd_mps));
    const bool after = stop_command_s ? rest_s.has_value() : t + period >= end;
    if (after) result.residual_swing_deg = std::max(result.residual_swing_deg, swing_deg);
  }
  result.final_crane = drive.state3d();
  result.final_position_error_mm =
      std::hypot(result.final_crane.x_m - target.x_m, result.final_crane.y_m - target.y_m) * 1e3;
  if (stop_command_s) {
    result.stop_time_s = rest_s ? *rest_s - *stop_command_s : std::numeric_limits<double>::quiet_NaN();
  }
  result.final_state = core.status().state;
  return result;
}

}  // namespace crane::control
