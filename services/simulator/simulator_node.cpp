#include "simulator_node.h"
#include "crane/dds/log_line.h"

#include <asio/post.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "crane/util/text.h"
#include "crane/dds/convert.h"

namespace crane::services {

Expected<std::unique_ptr<dds::Node>> SimulatorNode::create(asio::io_context& io,
                                                           const config::PlantConfig& config) {
  auto participant = dds::Participant::create(config, "crane-simulator", "simulator");
  if (!participant) return participant.error();
  dds::LogLine() << (config.hosted.size() == 1 ? "crane " : "cranes ") << config::quoted_ids(config.hosted) << ", "
                 << (*participant)->describe() << ", telemetry " << config.simulator.telemetry_rate_hz
                 << " Hz, monitor every " << config.simulator.monitor_every() << " samples";
  return std::unique_ptr<dds::Node>(new SimulatorNode(io, config, std::move(participant).value()));
}

SimulatorNode::SimulatorNode(asio::io_context& io, const config::PlantConfig& config,
                             std::unique_ptr<dds::Participant> participant)
    : participant_(std::move(participant)) {
  // Telemetry offers the deadline the controller requests, and liveliness for the dispatcher.
  const dds::EndpointTiming timing{config.controller.telemetry_timeout_s, dds::kComponentLivelinessS};
  telemetry_ = std::make_unique<SimulatedCrane::TelemetryWriter>(*participant_, dds::kTelemetryTopic, timing);
  monitor_ = std::make_unique<SimulatedCrane::TelemetryWriter>(*participant_, dds::kTelemetryMonitorTopic, timing);
  for (const auto& crane : config.hosted) {
    // Each crane's own plant view: the plant file with this crane selected.
    cranes_.push_back(
        std::make_unique<SimulatedCrane>(io, config::select_crane(config, crane.id).value(), *telemetry_, *monitor_));
    by_id_[crane.id] = cranes_.back().get();
  }
  // The reader requests the deadline the controller offers (a mismatch shows in DDS tools);
  // whether commands have stopped is judged in each crane's tick() on its own clock.
  commands_ = std::make_unique<dds::Reader<crane_dds::ActuatorCommandPubSubType>>(
      *participant_, dds::kActuatorCommandTopic,
      [this](const crane_dds::ActuatorCommand& c) {
        const auto it = by_id_.find(std::string_view(c.crane_id().c_str()));
        if (it != by_id_.end()) it->second->on_command(c);
      },
      dds::EndpointTiming{config.simulator.command_timeout_s, 0.0});
  loads_ = std::make_unique<dds::Reader<crane_dds::LoadHandlingPubSubType>>(
      *participant_, dds::kLoadHandlingTopic, [this](const crane_dds::LoadHandling& c) {
        const auto it = by_id_.find(std::string_view(c.crane_id().c_str()));
        if (it != by_id_.end()) it->second->on_load_handling(c);
      });
}

namespace {

/// The crane of the plant's selected crane at its park position: a trolley on its rail, or (a
/// crane with a bridge) the bridge on its runway carrying it, with the bridge's true mass and
/// friction (`bridge.simulator`).
sim::CraneDrive make_drive(const config::PlantConfig& config) {
  const config::CraneConfig& crane = config.crane;
  const sim::CraneParams& params = config.simulator.crane;
  if (!crane.bridge) {
    sim::CraneState s;
    s.x_m = crane.park_position_m;
    s.cable_m = crane.park_cable_m;
    return sim::CraneDrive(params, s,
                           sim::drive_settings(params, crane.limits, crane.end_stop_overtravel_m,
                                               config.simulator.command_timeout_s, config.simulator.step_s));
  }
  const config::BridgeConfig& bridge = *crane.bridge;
  sim::CraneState3D s;
  s.x_m = crane.park_position_m;
  s.y_m = bridge.park_position_m;
  s.cable_m = crane.park_cable_m;
  return sim::CraneDrive(params, bridge.simulator, s,
                         sim::drive_settings(params, bridge.simulator, crane.limits, bridge.runway,
                                             crane.end_stop_overtravel_m, bridge.end_stop_overtravel_m,
                                             config.simulator.command_timeout_s, config.simulator.step_s));
}

sim::DriveCommand drive_command_of(const crane_dds::ActuatorCommand& c) {
  return {c.trolley_force_n(), {c.hoist_cable_m(), c.hoist_cable_speed_mps(), c.hoist_cable_accel_mps2()}, c.brake(),
          c.bridge_force_n()};
}

/// An angle in [-pi, pi].
double wrapped(double angle_rad) { return std::remainder(angle_rad, 2.0 * std::numbers::pi); }

}  // namespace

SimulatedCrane::SimulatedCrane(asio::io_context& io, const config::PlantConfig& config,
                               TelemetryWriter& telemetry, TelemetryWriter& monitor)
    : config_(config),
      telemetry_(telemetry),
      monitor_(monitor),
      timer_(io),
      period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / config.simulator.telemetry_rate_hz))),
      drive_(make_drive(config)),
      io_(io),
      monitor_every_(config.simulator.monitor_every()),
      telemetry_samples_(dds::metrics().counter("crane_telemetry_samples_total",
                                                "Telemetry samples published.", {{"crane", config.crane.id}})) {
  if (!config.floor.locations.empty()) {
    // A hall with places to pick from: the crane starts with its hook empty; a transport order's
    // attach hangs the load on it.
    drive_.set_payload(config.crane.hook.mass_kg, config.crane.hook.pendulum_offset_m);
  }
  last_tick_s_ = dds::mono_s();
  next_tick_ = dds::grid_tick(std::chrono::steady_clock::now(), period_) - period_;  // schedule() adds one
  schedule();
}

void SimulatedCrane::on_command(const crane_dds::ActuatorCommand& command) {
  // dds::Reader has checked the sample (finite, plausible for any crane); this crane's own drive
  // range is checked here (sim::CraneDrive::problem).
  const sim::DriveCommand drive_command = drive_command_of(command);
  if (auto problem = drive_.problem(drive_command)) {
    // Ignored like a lost command: the previous one ages on, the brake comes on after
    // simulator.command_timeout_s. Rate-limited (dds::worth_logging).
    const std::uint64_t n = ignored_commands_.fetch_add(1) + 1;
    if (dds::worth_logging(n)) {
      dds::LogLine(dds::Level::kWarn).crane(config_.crane.id)
          << "ignored actuator command " << command.command_number() << " (" << n
          << " so far): " << text::printable(*problem);
    }
    return;
  }
  std::lock_guard lock(command_mutex_);
  command_ = sim::ReceivedCommand{drive_command, crane_time_s_, dds::mono_s()};
}

void SimulatedCrane::on_load_handling(const crane_dds::LoadHandling& c) {
  const bool attached = c.action() == crane_dds::LOAD_ATTACHED;
  const std::string job = text::printable(c.job_id().to_string(), 64), who = text::printable(c.who().to_string(), 64);
  // The drive belongs to the timer's thread: the change is made there, between two ticks.
  asio::post(io_, [this, attached, job, who] {
    const sim::CraneParams& truth = config_.simulator.crane;
    const config::HookConfig& hook = config_.crane.hook;
    drive_.set_payload(attached ? truth.payload_mass_kg : hook.mass_kg,
                       attached ? truth.pendulum_offset_m : hook.pendulum_offset_m);
    dds::LogLine().crane(config_.crane.id).job(job)
        << "load " << (attached ? "attached" : "released") << " (job '" << job << "', by "
        << (who.empty() ? std::string("nobody named") : who) << "): the hook carries "
        << (attached ? truth.payload_mass_kg : hook.mass_kg) << " kg";
  });
}

void SimulatedCrane::schedule() {
  next_tick_ = dds::next_tick(next_tick_, period_, std::chrono::steady_clock::now());
  timer_.expires_at(next_tick_);
  timer_.async_wait([this](const std::error_code& ec) {
    if (!ec) tick();
  });
}

void SimulatedCrane::tick() {
  const double now = dds::mono_s();
  // A late tick (the process was not scheduled) advances at most kMaxTickS: the simulated crane
  // then runs slower than the wall clock instead of integrating a long interval on a stale
  // force, which would look like a long feedback delay to the controller and destabilise it.
  const double dt = std::clamp(now - last_tick_s_, 0.0, kMaxTickS);
  last_tick_s_ = now;

  std::optional<sim::ReceivedCommand> command;
  {
    std::lock_guard lock(command_mutex_);
    command = command_;
  }
  // The crane's clock ages the newest command: a simulator that was itself not scheduled
  // advances at most kMaxTickS, so its own lateness never reads as a lost controller; a
  // controller that stopped sending ages its last command in real time.
  const sim::DriveStep step = drive_.advance(command, dt, now - dt);
  if (step.timed_out) {
    dds::LogLine(dds::Level::kWarn).crane(config_.crane.id)
        << "no actuator command for " << config_.simulator.command_timeout_s << " s: trolley brake on, hoist held";
  }
  if (step.reached_end_stop) {
    // At most 20 lines, then one per 1000: a controller pushing against a switch must not
    // flood the log.
    if (dds::worth_logging(++end_stop_hits_)) {
      dds::LogLine(dds::Level::kWarn).crane(config_.crane.id)
          << "trolley at the " << (step.end_stop > 0 ? "+x" : "-x") << " end stop (x = " << drive_.state().x_m
          << " m, " << end_stop_hits_ << " so far): drive towards it cut, brake on";
    }
  }
  if (step.reached_end_stop_y && dds::worth_logging(++end_stop_hits_)) {
    dds::LogLine(dds::Level::kWarn).crane(config_.crane.id)
        << "bridge at the " << (step.end_stop_y > 0 ? "+y" : "-y") << " end stop (y = " << drive_.state3d().y_m
        << " m, " << end_stop_hits_ << " so far): drive towards it cut, brake on";
  }

  const sim::CraneState& s = drive_.state();
  crane_dds::Telemetry t;
  t.crane_id(config_.crane.id);
  t.sample_number(++sample_number_);
  t.stamp_ns(dds::wall_ns());
  t.time_s(drive_.time_s());
  t.trolley_position_m(s.x_m);
  t.trolley_speed_mps(s.xd_mps);
  t.cable_length_m(s.cable_m);
  t.cable_speed_mps(s.cabled_mps);
  t.swing_rad(wrapped(s.theta_rad));
  t.swing_rate_radps(s.thetad_radps);
  t.applied_force_n(step.applied_force_n);
  t.braked(step.braked);
  t.end_stop(step.end_stop);
  if (drive_.has_bridge()) {
    const sim::CraneState3D s3 = drive_.state3d();
    t.bridge_position_m(s3.y_m);
    t.bridge_speed_mps(s3.yd_mps);
    t.swing_y_rad(wrapped(s3.theta_y_rad));
    t.swing_y_rate_radps(s3.theta_yd_radps);
    t.bridge_force_n(step.applied_bridge_force_n);
    t.bridge_end_stop(step.end_stop_y);
  }
  if (telemetry_.write(t)) telemetry_samples_.inc();
  if (sample_number_ % static_cast<std::uint64_t>(monitor_every_) == 0) monitor_.write(t);
  {
    std::lock_guard lock(command_mutex_);
    crane_time_s_ = drive_.time_s();
  }
  schedule();
}

}  // namespace crane::services
