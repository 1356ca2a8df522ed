#include "controller_node.h"
#include "crane/dds/log_line.h"

#include <algorithm>
#include <asio/post.hpp>
#include <sstream>

#include "crane/plan/planner.h"
#include "crane/util/interface_bounds.h"
#include "crane/util/text.h"
#include "crane/dds/convert.h"

namespace crane::services {
namespace {

control::Measurement measurement_of(const crane_dds::Telemetry& t, double received_s) {
  control::Measurement m;
  m.crane_time_s = t.time_s();
  m.x_m = t.trolley_position_m();
  m.xd_mps = t.trolley_speed_mps();
  m.cable_m = t.cable_length_m();
  m.cabled_mps = t.cable_speed_mps();
  m.theta_rad = t.swing_rad();
  m.thetad_radps = t.swing_rate_radps();
  m.braked = t.braked();
  m.end_stop = t.end_stop();
  m.y_m = t.bridge_position_m();  // 0 on a crane without a bridge
  m.yd_mps = t.bridge_speed_mps();
  m.theta_y_rad = t.swing_y_rad();
  m.theta_yd_radps = t.swing_y_rate_radps();
  m.end_stop_y = t.bridge_end_stop();
  m.received_s = received_s;
  return m;
}

}  // namespace

Expected<std::unique_ptr<dds::Node>> ControllerNode::create(asio::io_context& io,
                                                            const config::PlantConfig& config) {
  auto participant = dds::Participant::create(config, "crane-controller", "controller");
  if (!participant) return participant.error();
  dds::LogLine() << (config.hosted.size() == 1 ? "crane " : "cranes ") << config::quoted_ids(config.hosted) << ", "
                 << (*participant)->describe() << ", " << config.controller.rate_hz << " Hz, kp "
                 << config.controller.gains.kp_npm << " kd " << config.controller.gains.kd_nspm << ", mode "
                 << control::to_string(config.controller.mode) << ", emergency deceleration "
                 << config.crane.emergency_decel_mps2 << " m/s²";
  return std::unique_ptr<dds::Node>(new ControllerNode(io, config, std::move(participant).value()));
}

ControllerNode::ControllerNode(asio::io_context& io, const config::PlantConfig& config,
                               std::unique_ptr<dds::Participant> participant)
    : participant_(std::move(participant)) {
  // The crane's drives expect a command at least every simulator.command_timeout_s.
  commands_ = std::make_unique<ControlledCrane::CommandWriter>(
      *participant_, dds::kActuatorCommandTopic, dds::EndpointTiming{config.simulator.command_timeout_s, 0.0});
  status_ = std::make_unique<ControlledCrane::StatusWriter>(
      *participant_, dds::kControllerStatusTopic, dds::EndpointTiming{0.0, dds::kComponentLivelinessS});
  for (const auto& c : config.hosted) {
    // Each crane's own plant view: the plant file with this crane selected.
    cranes_.push_back(std::make_unique<ControlledCrane>(io, config::select_crane(config, c.id).value(), *commands_,
                                                        *status_, supervision_));
    by_id_[c.id] = cranes_.back().get();
  }
  // Telemetry: the newest sample of each crane. Its age is judged by the core every tick (the
  // deadline is requested too, so that a writer that cannot keep it does not match).
  telemetry_ = std::make_unique<dds::Reader<crane_dds::TelemetryPubSubType>>(
      *participant_, dds::kTelemetryTopic,
      [this](const crane_dds::Telemetry& t) {
        if (auto* c = crane(t.crane_id().c_str())) c->on_telemetry(t);
      },
      dds::EndpointTiming{config.controller.telemetry_timeout_s, 0.0});
  execute_ = std::make_unique<dds::Reader<crane_dds::PlanPubSubType>>(
      *participant_, dds::kExecuteTopic,
      dds::Reader<crane_dds::PlanPubSubType>::SourcedCallback([this](const crane_dds::Plan& p, const Handle& w) {
        if (auto* c = crane(p.crane_id().c_str())) c->on_execute(p, w);
      }));
  dispatcher_ = std::make_unique<dds::Reader<crane_dds::DispatcherStatusPubSubType>>(
      *participant_, dds::kDispatcherStatusTopic,
      dds::Reader<crane_dds::DispatcherStatusPubSubType>::SourcedCallback(
          [this](const crane_dds::DispatcherStatus& d, const Handle& w) {
            std::vector<std::string> latched;
            for (const auto& c : d.emergency_stopped_cranes()) latched.push_back(c.to_string());
            supervision_.heard(eprosima::fastrtps::rtps::iHandle2GUID(w).guidPrefix, dds::mono_s(), std::move(latched));
          }),
      dds::EndpointTiming{config.controller.supervision_timeout_s, 0.0});
  stops_ = std::make_unique<dds::Reader<crane_dds::StopCommandPubSubType>>(
      *participant_, dds::kStopCommandTopic, [this](const crane_dds::StopCommand& s) {
        const std::string_view id = s.crane_id().c_str();
        if (id.empty()) {
          for (auto& c : cranes_) c->on_stop(s);  // every crane
        } else if (auto* c = crane(id)) {
          c->on_stop(s);
        }
      });
  resets_ = std::make_unique<dds::Reader<crane_dds::ResetCommandPubSubType>>(
      *participant_, dds::kResetCommandTopic, [this](const crane_dds::ResetCommand& r) {
        if (auto* c = crane(r.crane_id().c_str())) c->on_reset(r);  // a reset names its crane
      });
}

ControllerNode::~ControllerNode() {
  // Readers first: their callbacks use the cranes.
  resets_.reset();
  stops_.reset();
  dispatcher_.reset();
  execute_.reset();
  telemetry_.reset();
}

ControlledCrane* ControllerNode::crane(std::string_view id) const {
  const auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : it->second;
}

void ControllerNode::shutdown() {
  for (auto& c : cranes_) c->shutdown();
}

bool ControllerNode::shutdown_complete() const {
  return std::all_of(cranes_.begin(), cranes_.end(), [](const auto& c) { return c->quiescent(); });
}

ControlledCrane::ControlledCrane(asio::io_context& io, const config::PlantConfig& config, CommandWriter& commands,
                                 StatusWriter& status, const Supervision& supervision)
    : io_(io),
      config_(config),
      core_(config::controller_core_settings(config)),
      commands_(commands),
      status_(status),
      supervision_(supervision),
      timer_(io),
      period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / config.controller.rate_hz))),
      tick_lateness_(dds::metrics().histogram(
          "crane_control_tick_lateness_seconds", "How long after its scheduled time a control tick ran.",
          {1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2e-3, 2.5e-3, 4e-3, 5e-3, 1e-2, 2.5e-2, 5e-2, 0.1},
          {{"crane", config.crane.id}})),
      tracking_error_(dds::metrics().gauge("crane_tracking_error_meters",
                                           "Trolley reference minus measured position at the last tick.",
                                           {{"crane", config.crane.id}})),
      swing_(dds::metrics().gauge("crane_swing_radians", "Newest measured payload swing angle.",
                                  {{"crane", config.crane.id}})) {
  next_tick_ = dds::grid_tick(std::chrono::steady_clock::now(), period_) - period_;  // schedule() adds one
  schedule();
}

void ControlledCrane::on_telemetry(const crane_dds::Telemetry& t) {
  const control::Measurement m = measurement_of(t, dds::mono_s());
  std::lock_guard lock(mutex_);
  latest_ = m;
}

void ControlledCrane::on_execute(const crane_dds::Plan& p, const Handle& writer) {
  asio::post(io_, [this, p, writer] { execute(p, writer); });
}

void ControlledCrane::on_stop(const crane_dds::StopCommand& s) {
  asio::post(io_, [this, s] { stop(s); });
}

void ControlledCrane::on_reset(const crane_dds::ResetCommand& r) {
  asio::post(io_, [this, who = dds::who_asked(r)] {
    log(Severity::kWarn, "safety: reset of the emergency stop asked by " + who);
    core_.reset();
  });
}

void ControlledCrane::execute(const crane_dds::Plan& p, const Handle& writer) {
  if (!p.feasible()) return;
  // Executed only when it comes from the live supervising dispatcher. A plan can overtake that
  // dispatcher's first heartbeat (both are new at start-up): it waits a moment for it.
  waiting_plan_ = WaitingPlan{p, eprosima::fastrtps::rtps::iHandle2GUID(writer).guidPrefix,
                              dds::mono_s() + kSupervisorWaitS};
  check_waiting_plan();
}

void ControlledCrane::check_waiting_plan() {
  if (!waiting_plan_) return;
  const double now = dds::mono_s();
  const auto [heard_s, supervisor] = supervision_.latest();
  const bool from_supervisor = heard_s >= 0.0 && now - heard_s <= config_.controller.supervision_timeout_s &&
                               waiting_plan_->writer == supervisor;
  const crane_dds::Plan& p = waiting_plan_->plan;
  if (from_supervisor) {
    // The plan's ramps are in the pendulum lengths it names (the hook's alone on an order's empty
    // travel, the model's with a load): the core checks the cable profile in cable lengths.
    // A plan along a path (a crane with a bridge) names its path; the core refuses one that does
    // not fit the crane (a path for a one-axis crane, or none for a crane with a bridge). A route
    // is its legs, each rebuilt from its own ramps the same way.
    std::vector<control::MoveLeg> legs;
    if (p.legs().empty()) {
      plan::Task task = dds::task_of(p);
      task.pendulum_offset_m = p.pendulum_offset_m();
      legs.push_back(control::MoveLeg{plan::make_trajectory(task, dds::core_plan(p)), dds::path_of(p), 0.0});
    } else {
      for (const auto& leg : p.legs()) {
        plan::Task task = dds::task_of(leg, p.along_path());
        task.pendulum_offset_m = p.pendulum_offset_m();
        legs.push_back(control::MoveLeg{plan::make_trajectory(task, dds::core_plan(leg)),
                                        dds::path_of(leg, p.along_path()), leg.start_time_s()});
      }
    }
    control::MoveOrder order{p.job_id().to_string(), std::move(legs), p.payload_mass_kg()};
    order.pendulum_offset_m = p.pendulum_offset_m();
    order.load_height_m = p.load_height_m();
    core_.execute(std::move(order));
    waiting_plan_.reset();
  } else if (now > waiting_plan_->deadline_s) {
    // Not our live dispatcher's: a stranger on the bus, or a dispatcher we no longer hear.
    if (dds::worth_logging(++foreign_plans_)) {
      std::ostringstream who;
      who << waiting_plan_->writer;
      log(Severity::kWarn, "plan for job '" + text::printable(p.job_id().to_string(), 64) + "' from " +
                               who.str() + " ignored: not from the live supervising dispatcher (" +
                               std::to_string(foreign_plans_) + " so far)");
    }
    waiting_plan_.reset();
  }
}

void ControlledCrane::stop(const crane_dds::StopCommand& s) {
  const std::string crane = s.crane_id().to_string();
  const bool own = crane == config_.crane.id;
  switch (s.kind()) {
    case crane_dds::STOP_EMERGENCY:
      if (own || crane.empty()) core_.emergency_stop();
      break;
    case crane_dds::STOP_CANCEL_JOB:
      if ((own || crane.empty()) && !s.job_id().to_string().empty()) core_.cancel(s.job_id().to_string());
      break;
  }
}

void ControlledCrane::schedule() {
  const auto now = std::chrono::steady_clock::now();
  next_tick_ = dds::next_tick(next_tick_, period_, now);
  if (now - next_tick_ > period_) ++late_ticks_;
  timer_.expires_at(next_tick_);
  timer_.async_wait([this](const std::error_code& ec) {
    if (!ec) tick();
  });
}

void ControlledCrane::tick() {
  const std::chrono::duration<double> lateness = std::chrono::steady_clock::now() - next_tick_;
  tick_lateness_.observe(std::max(0.0, lateness.count()));
  const double now = dds::mono_s();
  std::optional<control::Measurement> latest;
  {
    std::lock_guard lock(mutex_);
    latest = latest_;
  }
  if (const auto [heard, listed] = supervision_.listing(config_.crane.id); heard >= 0.0) {
    core_.heard_supervisor(heard);
    // The live supervisor's latch list: a second path to the brake (a heartbeat gone stale
    // decides nothing; supervision loss is the core's business).
    if (now - heard <= config_.controller.supervision_timeout_s) core_.supervisor_lists(listed, heard);
  }
  check_waiting_plan();
  const control::StepOutput out = core_.step(now, latest);
  for (const auto& line : out.log) log(line.severity, line.text);
  tracking_error_.set(core_.status().tracking_error_m);
  if (latest) swing_.set(latest->theta_rad);
  if (out.command) {
    crane_dds::ActuatorCommand c;
    c.crane_id(config_.crane.id);
    c.command_number(++command_number_);
    c.stamp_ns(dds::wall_ns());
    c.trolley_force_n(out.command->force_n);
    c.hoist_cable_m(out.command->cable_m);
    c.hoist_cable_speed_mps(out.command->cabled_mps);
    c.hoist_cable_accel_mps2(out.command->cabledd_mps2);
    c.brake(out.command->brake);
    c.bridge_force_n(out.command->bridge_force_n);
    commands_.write(c);
  }
  for (const auto& status : out.reports) publish(status);
  const bool busy = core_.busy() || core_.mode() == control::Mode::kEmergencyStop;
  if (out.reports.empty() && now - last_status_s_ >= (busy ? 0.05 : 0.2)) publish(core_.status());
  schedule();
}

void ControlledCrane::publish(const control::Status& st) {
  last_status_s_ = dds::mono_s();
  crane_dds::ControllerStatus s;
  s.crane_id(config_.crane.id);
  s.job_id(st.job_id);
  s.state(dds::to_idl(st.state));
  s.stamp_ns(dds::wall_ns());
  s.move_time_s(std::max(0.0, st.move_time_s));
  s.move_duration_s(st.move_duration_s);
  s.settle_s(config_.controller.settle_s);
  s.tracking_error_m(st.tracking_error_m);
  s.max_tracking_error_m(st.max_tracking_error_m);
  s.rate_hz(config_.controller.rate_hz);
  s.late_ticks(late_ticks_);
  s.supervised(st.supervised);
  s.max_swing_rad(st.max_swing_rad);
  s.residual_swing_rad(st.residual_swing_rad);
  s.last_job_id(st.last_job_id);
  s.last_job_end(dds::to_idl(st.last_job_end));
  s.last_job_end_position_m(st.last_job_end_position_m);
  s.last_job_end_bridge_position_m(st.last_job_end_position_y_m);
  s.trolley_at_rest(st.trolley_at_rest);
  s.refusals(st.refusals);
  s.refused_job_id(st.refused_job_id);
  s.refusal_code(st.refusal_code);
  s.refusal_text(text::fit(st.refusal_text, bounds::kTextBytes));
  status_.write(s);
}

void ControlledCrane::log(Severity severity, const std::string& line) const {
  dds::LogLine(dds::level_of(severity)).crane(config_.crane.id) << text::printable(line, 512);
}

}  // namespace crane::services
