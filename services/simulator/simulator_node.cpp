#include "simulator_node.h"
#include "crane_dds/log_line.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "crane/util/text.h"
#include "crane_dds/convert.h"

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
}

namespace {
sim::CraneState initial_state(const config::PlantConfig& config) {
  sim::CraneState s;
  s.x_m = config.crane.park_position_m;
  s.cable_m = config.crane.park_cable_m;
  return s;
}
}  // namespace

SimulatedCrane::SimulatedCrane(asio::io_context& io, const config::PlantConfig& config,
                               TelemetryWriter& telemetry, TelemetryWriter& monitor)
    : config_(config),
      telemetry_(telemetry),
      monitor_(monitor),
      timer_(io),
      period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / config.simulator.telemetry_rate_hz))),
      sim_(config.simulator.crane, initial_state(config)),
      drive_limits_(sim::drive_limits(config.simulator.crane, config.crane.limits.cable_min_m,
                                      config.crane.limits.cable_max_m,
                                      config.crane.limits.hoist_speed_max_mps)),
      monitor_every_(config.simulator.monitor_every()),
      telemetry_samples_(dds::metrics().counter("crane_telemetry_samples_total",
                                                "Telemetry samples published.", {{"crane", config.crane.id}})) {
  // The crane's limit switches: the rail end stops just beyond the rail ends (a rail without
  // ends has none), and the hoist's own range.
  const auto& limits = config.crane.limits;
  if (std::isfinite(limits.rail_min_m) && std::isfinite(limits.rail_max_m)) {
    sim_.set_end_stops(limits.rail_min_m - config.crane.end_stop_overtravel_m,
                       limits.rail_max_m + config.crane.end_stop_overtravel_m);
  }
  sim_.set_hoist_range(drive_limits_.cable_min_m, drive_limits_.cable_max_m);
  // Start braked: nothing drives the crane until a controller commands it.
  sim_.apply_brake();
  last_tick_s_ = dds::mono_s();
  next_tick_ = dds::grid_tick(std::chrono::steady_clock::now(), period_) - period_;  // schedule() adds one
  schedule();
}

void SimulatedCrane::on_command(const crane_dds::ActuatorCommand& command) {
  // dds::Reader has checked the sample (finite, plausible for any crane); this crane's own drive
  // range is checked here. A brake command ignores force and set-point, so it always applies.
  if (!command.brake()) {
    const sim::HoistSetpoint hoist{command.hoist_cable_m(), command.hoist_cable_speed_mps(),
                                   command.hoist_cable_accel_mps2()};
    if (auto problem = sim::drive_command_problem(command.trolley_force_n(), hoist, drive_limits_)) {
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
  }
  std::lock_guard lock(command_mutex_);
  command_ = Command{command, dds::mono_s(), crane_time_s_};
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

  std::optional<Command> command;
  {
    std::lock_guard lock(command_mutex_);
    command = command_;
  }
  // The age of the newest command on the crane's clock, this step included. A simulator that
  // was itself not scheduled advances at most kMaxTickS, so its own lateness never reads as a
  // lost controller; a controller that stopped sending ages its last command in real time.
  const bool fresh =
      command && sim_.time_s() + dt - command->received_crane_s <= config_.simulator.command_timeout_s;
  const bool brake_command = fresh && command->sample.brake();
  if (!fresh || brake_command) {
    // No fresh command, or the controller asks for the brake: trolley held, hoist held.
    if (!sim_.braked()) {
      if (!fresh && command) {
        dds::LogLine(dds::Level::kWarn).crane(config_.crane.id)
            << "no actuator command for " << config_.simulator.command_timeout_s
            << " s: trolley brake on, hoist held";
      }
      sim_.apply_brake();
    }
    applied_force_n_ = 0.0;
    sim_.advance(0.0, sim::HoistSetpoint{sim_.state().cable_m, 0.0, 0.0}, dt, config_.simulator.step_s);
  } else {
    if (sim_.braked()) sim_.release_brake();
    // The hoist set-point, carried forward from when the command arrived (the hoist's range
    // stops it at either end, see sim::CraneSimulator::set_hoist_range).
    const auto& c = command->sample;
    const double tau = now - dt - command->received_s;
    sim::HoistSetpoint hoist;
    hoist.cable_m =
        c.hoist_cable_m() + c.hoist_cable_speed_mps() * tau + 0.5 * c.hoist_cable_accel_mps2() * tau * tau;
    hoist.cabled_mps = c.hoist_cable_speed_mps() + c.hoist_cable_accel_mps2() * tau;
    hoist.cabledd_mps2 = c.hoist_cable_accel_mps2();
    applied_force_n_ = c.trolley_force_n();
    sim_.advance(applied_force_n_, hoist, dt, config_.simulator.step_s);
  }
  // The limit switches: the drive towards an end is cut at its switch.
  const int end_stop = sim_.end_stop();
  if (end_stop * applied_force_n_ > 0.0) applied_force_n_ = 0.0;
  if (end_stop != end_stop_ && end_stop != 0) {
    // At most 20 lines, then one per 1000: a controller pushing against a switch must not
    // flood the log.
    if (dds::worth_logging(++end_stop_hits_)) {
      dds::LogLine(dds::Level::kWarn).crane(config_.crane.id)
          << "trolley at the " << (end_stop > 0 ? "+x" : "-x") << " end stop (x = " << sim_.state().x_m
          << " m, " << end_stop_hits_ << " so far): drive towards it cut, brake on";
    }
  }
  end_stop_ = end_stop;

  const sim::CraneState& s = sim_.state();
  crane_dds::Telemetry t;
  t.crane_id(config_.crane.id);
  t.sample_number(++sample_number_);
  t.stamp_ns(dds::wall_ns());
  t.time_s(sim_.time_s());
  t.trolley_position_m(s.x_m);
  t.trolley_speed_mps(s.xd_mps);
  t.cable_length_m(s.cable_m);
  t.cable_speed_mps(s.cabled_mps);
  t.swing_rad(std::remainder(s.theta_rad, 2.0 * std::numbers::pi));  // an angle: in [-pi, pi]
  t.swing_rate_radps(s.thetad_radps);
  t.applied_force_n(applied_force_n_);
  t.braked(sim_.braked() || end_stop != 0);
  t.end_stop(end_stop);
  if (telemetry_.write(t)) telemetry_samples_.inc();
  if (sample_number_ % static_cast<std::uint64_t>(monitor_every_) == 0) monitor_.write(t);
  {
    std::lock_guard lock(command_mutex_);
    crane_time_s_ = sim_.time_s();
  }
  schedule();
}

}  // namespace crane::services
