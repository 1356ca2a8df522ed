#include "controller_node.h"

#include <algorithm>
#include <asio/post.hpp>
#include <cmath>
#include <iostream>
#include <numbers>

#include "crane/plan/planner.h"
#include "crane_dds/convert.h"

namespace crane::services {
namespace {

control::ControllerSettings controller_settings(const config::PlantConfig& config) {
  control::ControllerSettings s;
  s.gains = config.controller.gains;
  s.feedforward = config.controller.feedforward;
  s.model = config.simulator.crane;
  return s;
}

}  // namespace

Expected<std::unique_ptr<dds::Node>> ControllerNode::create(asio::io_context& io,
                                                            const config::PlantConfig& config) {
  auto participant = dds::Participant::create(config, "crane-controller");
  if (!participant) return participant.error();
  std::cerr << "crane-controller: crane '" << config.crane.id << "', " << (*participant)->describe() << ", "
            << config.controller.rate_hz << " Hz, kp " << config.controller.gains.kp_npm << " kd "
            << config.controller.gains.kd_nspm << (config.controller.feedforward ? " + feedforward" : "")
            << "\n";
  return std::unique_ptr<dds::Node>(new ControllerNode(io, config, std::move(participant).value()));
}

ControllerNode::ControllerNode(asio::io_context& io, const config::PlantConfig& config,
                               std::unique_ptr<dds::Participant> participant)
    : io_(io),
      config_(config),
      pd_(controller_settings(config)),
      participant_(std::move(participant)),
      timer_(io),
      period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / config.controller.rate_hz))) {
  // The crane's drives expect a command at least every simulator.command_timeout_s.
  commands_ = std::make_unique<dds::Writer<crane_dds::ActuatorCommandPubSubType>>(
      *participant_, dds::kActuatorCommandTopic, dds::EndpointTiming{config.simulator.command_timeout_s, 0.0});
  status_ = std::make_unique<dds::Writer<crane_dds::ControllerStatusPubSubType>>(
      *participant_, dds::kControllerStatusTopic, dds::EndpointTiming{0.0, dds::kComponentLivelinessS});
  telemetry_ = std::make_unique<dds::Reader<crane_dds::TelemetryPubSubType>>(
      *participant_, dds::kTelemetryTopic,
      [this](const crane_dds::Telemetry& t) {
        if (t.crane_id() != config_.crane.id) return;
        std::lock_guard lock(telemetry_mutex_);
        latest_ = t;
        latest_received_s_ = dds::mono_s();
      },
      dds::EndpointTiming{config.controller.telemetry_timeout_s, 0.0});
  telemetry_->on_deadline_missed([this](const eprosima::fastrtps::rtps::InstanceHandle_t& handle) {
    crane_dds::Telemetry key;
    key.crane_id(config_.crane.id);
    if (telemetry_->raw()->lookup_instance(&key) != handle) return;  // another crane's
    asio::post(io_, [this] { enter_fault(dds::mono_s()); });
  });
  execute_ = std::make_unique<dds::Reader<crane_dds::PlanPubSubType>>(
      *participant_, dds::kExecuteTopic,
      [this](const crane_dds::Plan& p) { asio::post(io_, [this, p] { on_execute(p); }); });
  // Supervision: the dispatcher's heartbeat (its age is judged in check_supervision()).
  dispatcher_ = std::make_unique<dds::Reader<crane_dds::DispatcherStatusPubSubType>>(
      *participant_, dds::kDispatcherStatusTopic,
      [this](const crane_dds::DispatcherStatus&) { last_dispatcher_s_.store(dds::mono_s()); },
      dds::EndpointTiming{config.controller.supervision_timeout_s, 0.0});
  stops_ = std::make_unique<dds::Reader<crane_dds::StopCommandPubSubType>>(
      *participant_, dds::kStopCommandTopic,
      [this](const crane_dds::StopCommand& s) { asio::post(io_, [this, s] { on_stop(s); }); });
  next_tick_ = std::chrono::steady_clock::now();
  schedule();
}

ControllerNode::~ControllerNode() {
  // Readers first: their callbacks use the node.
  stops_.reset();
  dispatcher_.reset();
  execute_.reset();
  telemetry_.reset();
}

void ControllerNode::shutdown() {
  shutting_down_ = true;
  if (state_ == crane_dds::CONTROLLER_TRACKING || state_ == crane_dds::CONTROLLER_SETTLING) {
    std::cerr << "crane-controller: job '" << job_id_ << "': stopping, bringing the trolley to rest\n";
    begin_stop(crane_clock(dds::mono_s()), false);
  }
}

bool ControllerNode::shutdown_complete() const {
  return state_ != crane_dds::CONTROLLER_TRACKING && state_ != crane_dds::CONTROLLER_SETTLING &&
         state_ != crane_dds::CONTROLLER_STOPPING;
}

void ControllerNode::enter_fault(double now) {
  if (state_ == crane_dds::CONTROLLER_FAULT || !holding_) return;  // no crane seen yet: nothing to fault
  if (now - last_tick_s_ > late_gap_s()) return;  // this loop was starved: the next on-time tick decides
  {
    std::lock_guard lock(telemetry_mutex_);
    if (latest_ && now - latest_received_s_ < config_.controller.telemetry_timeout_s) return;  // fresh again
  }
  std::cerr << "crane-controller: telemetry stale for " << config_.controller.telemetry_timeout_s
            << " s: fault, zero trolley force"
            << (move_ || stop_ ? ", job '" + job_id_ + "' abandoned" : std::string()) << "\n";
  fault_cable_m_ = hold_cable_m_;
  if (move_) {
    fault_cable_m_ = move_->trajectory.at(move_time_s_).cable_m;
    finished_jobs_.insert(move_->job_id);
  }
  if (move_ || stop_) {
    std::lock_guard lock(telemetry_mutex_);
    end_move(crane_dds::MOVE_END_ABANDONED, latest_ ? latest_->trolley_position_m() : hold_x_m_);
  }
  move_.reset();
  stop_.reset();
  set_state(crane_dds::CONTROLLER_FAULT, now);
}

void ControllerNode::on_execute(const crane_dds::Plan& p) {
  if (p.crane_id() != config_.crane.id || !p.feasible()) return;
  if (shutting_down_ || state_ == crane_dds::CONTROLLER_FAULT) {
    std::cerr << "crane-controller: " << (shutting_down_ ? "stopping" : "fault") << ", ignoring job '"
              << p.job_id() << "'\n";
    return;
  }
  if (finished_jobs_.count(p.job_id()) || (move_ && move_->job_id == p.job_id())) return;  // repeat
  if (state_ == crane_dds::CONTROLLER_TRACKING || state_ == crane_dds::CONTROLLER_SETTLING ||
      state_ == crane_dds::CONTROLLER_STOPPING) {
    std::cerr << "crane-controller: busy with job '" << job_id_ << "', ignoring job '" << p.job_id() << "'\n";
    return;
  }
  if (!holding_) {
    // No telemetry from the crane yet (a controller just (re)started, still discovering the
    // simulator): the crane clock stands still until the first sample and then jumps to the
    // crane's time, which would put a move started now at its end at once (DONE without moving,
    // then a jump to the target). The move starts on the first tick that has seen the crane.
    if (!deferred_ || deferred_->job_id() != p.job_id()) {
      std::cerr << "crane-controller: job '" << p.job_id() << "': no telemetry from the crane yet, starting it then\n";
    }
    deferred_ = p;
    return;
  }
  const double now = dds::mono_s();
  move_ = Move{p.job_id(), plan::make_trajectory(dds::task_of(p), dds::core_plan(p)), crane_clock(now)};
  stop_.reset();
  job_id_ = p.job_id();
  move_time_s_ = 0.0;
  tracking_error_m_ = 0.0;
  max_tracking_error_m_ = 0.0;
  max_swing_rad_ = 0.0;
  residual_swing_rad_ = 0.0;
  std::cerr << "crane-controller: job '" << job_id_ << "': tracking " << move_->trajectory.duration_s()
            << " s move " << p.start_position_m() << " -> " << p.target_position_m() << " m\n";
  set_state(crane_dds::CONTROLLER_TRACKING, now);
}

void ControllerNode::on_stop(const crane_dds::StopCommand& s) {
  const bool for_us = s.crane_id().empty() || s.crane_id() == config_.crane.id;
  if (for_us && deferred_ && (s.kind() == crane_dds::STOP_EMERGENCY || s.job_id() == deferred_->job_id())) {
    deferred_.reset();  // not started yet: nothing to stop
  }
  const bool busy = state_ == crane_dds::CONTROLLER_TRACKING || state_ == crane_dds::CONTROLLER_SETTLING;
  if (!for_us || !busy) return;
  if (s.kind() == crane_dds::STOP_CANCEL_JOB && s.job_id() != job_id_) return;
  std::cerr << "crane-controller: job '" << job_id_
            << "': " << (s.kind() == crane_dds::STOP_EMERGENCY ? "emergency stop" : "cancel") << "\n";
  begin_stop(crane_clock(dds::mono_s()), s.kind() == crane_dds::STOP_EMERGENCY);
}

double ControllerNode::crane_clock(double now) {
  // The crane's own time (telemetry time_s), carried forward by the age of the newest sample.
  // The reference follows the crane, not this process's clock: when the crane (or its
  // simulator) runs late, the plan waits for it instead of running away from it.
  std::lock_guard lock(telemetry_mutex_);
  if (!latest_) return crane_now_s_;  // no crane yet: its clock stands still
  const double sample_s = latest_->time_s();
  const double estimate = sample_s + (now - latest_received_s_);
  // A crane clock that went back (a restarted simulator) is taken as it is.
  if (sample_s < last_sample_time_s_) crane_now_s_ = estimate;
  last_sample_time_s_ = sample_s;
  crane_now_s_ = std::max(crane_now_s_, estimate);
  return crane_now_s_;
}

void ControllerNode::begin_stop(double now, bool emergency) {
  const plan::Trajectory& trajectory = move_->trajectory;
  const double t = now - move_->start_s;
  Stop stop;
  stop.start_s = now;
  if (!emergency && t < trajectory.tf2_s()) {
    stop.trajectory = trajectory;
    stop.move_start_s = move_->start_s;
    stop.cut_s = std::max(t, trajectory.tf1_s());
    stop.shift_m = trajectory.at(trajectory.tf2_s()).x_m - trajectory.at(stop.cut_s).x_m;
    stop.end_s = move_->start_s + stop.cut_s + (trajectory.duration_s() - trajectory.tf2_s());
  } else if (!emergency) {
    stop.trajectory = trajectory;  // already decelerating: the plan itself is the stop
    stop.move_start_s = move_->start_s;
    stop.cut_s = trajectory.tf2_s();
    stop.end_s = move_->start_s + trajectory.duration_s();
  } else {
    const plan::TrajectorySample ref = trajectory.at(t);
    stop.x0_m = ref.x_m;
    stop.v0_mps = ref.xd_mps;
    stop.ramp_s = std::max(0.05, std::numbers::pi * std::abs(ref.xd_mps) / (2.0 * kStopDecelMps2));
    stop.cable_m = ref.cable_m;
    stop.end_s = now + stop.ramp_s;
  }
  stop_ = stop;
  finished_jobs_.insert(job_id_);
  move_.reset();
  set_state(crane_dds::CONTROLLER_STOPPING, now);
}

plan::TrajectorySample ControllerNode::Stop::at(double now) const {
  if (trajectory) {
    const double t = now - move_start_s;
    if (t < cut_s) return trajectory->at(t);
    plan::TrajectorySample s = trajectory->at(trajectory->tf2_s() + (t - cut_s));
    s.time_s = t;
    s.x_m -= shift_m;
    return s;
  }
  plan::TrajectorySample s;
  const double t = now - start_s;
  const double tc = std::clamp(t, 0.0, ramp_s);
  const double w = std::numbers::pi / ramp_s;
  s.time_s = t;
  s.x_m = x0_m + v0_mps * (tc / 2.0 + std::sin(w * tc) / (2.0 * w));
  s.xd_mps = v0_mps * (1.0 + std::cos(w * tc)) / 2.0;
  s.xdd_mps2 = t < ramp_s ? -v0_mps * w * std::sin(w * tc) / 2.0 : 0.0;
  s.cable_m = cable_m;
  return s;
}

void ControllerNode::schedule() {
  next_tick_ += period_;
  const auto now = std::chrono::steady_clock::now();
  if (now - next_tick_ > period_) ++late_ticks_;
  if (next_tick_ < now - 10 * period_) next_tick_ = now;
  timer_.expires_at(next_tick_);
  timer_.async_wait([this](const std::error_code& ec) {
    if (!ec) tick();
  });
}

void ControllerNode::tick() {
  const double now = dds::mono_s();
  std::optional<crane_dds::Telemetry> t;
  double received = 0.0;
  {
    std::lock_guard lock(telemetry_mutex_);
    t = latest_;
    received = latest_received_s_;
  }
  const bool fresh = t && now - received <= config_.controller.telemetry_timeout_s;
  const bool on_time = now - last_tick_s_ <= late_gap_s();
  last_tick_s_ = now;
  if (!fresh && on_time && holding_ && state_ != crane_dds::CONTROLLER_FAULT) enter_fault(now);
  if (fresh && state_ == crane_dds::CONTROLLER_FAULT) {
    std::cerr << "crane-controller: telemetry back, holding the trolley where it is\n";
    holding_ = false;  // hold where the crane is now
    set_state(crane_dds::CONTROLLER_IDLE, now);
    publish_status(now);
  }
  if (t && !holding_) {
    holding_ = true;
    hold_x_m_ = t->trolley_position_m();
    hold_cable_m_ = t->cable_length_m();
    reset_hold_reference();
  }
  if (deferred_ && holding_) {
    const crane_dds::Plan p = std::move(*deferred_);
    deferred_.reset();
    on_execute(p);
  }

  if (fresh && (state_ == crane_dds::CONTROLLER_TRACKING || state_ == crane_dds::CONTROLLER_SETTLING ||
                state_ == crane_dds::CONTROLLER_STOPPING)) {
    max_swing_rad_ = std::max(max_swing_rad_, std::abs(t->swing_rad()));
    if (state_ == crane_dds::CONTROLLER_SETTLING) {
      residual_swing_rad_ = std::max(residual_swing_rad_, std::abs(t->swing_rad()));
    }
  }
  check_supervision(now, on_time);

  plan::TrajectorySample ref;
  ref.x_m = hold_x_m_;
  ref.cable_m = hold_cable_m_;
  const double clock = crane_clock(now);
  switch (state_) {
    case crane_dds::CONTROLLER_TRACKING:
    case crane_dds::CONTROLLER_SETTLING: {
      const plan::Trajectory& trajectory = move_->trajectory;
      move_time_s_ = clock - move_->start_s;
      ref = trajectory.at(move_time_s_);
      if (state_ == crane_dds::CONTROLLER_TRACKING && move_time_s_ >= trajectory.duration_s()) {
        set_state(crane_dds::CONTROLLER_SETTLING, now);
      } else if (state_ == crane_dds::CONTROLLER_SETTLING &&
                 move_time_s_ >= trajectory.duration_s() + config_.controller.settle_s) {
        hold_x_m_ = ref.x_m;
        hold_cable_m_ = ref.cable_m;
        finished_jobs_.insert(move_->job_id);
        move_.reset();
        end_move(crane_dds::MOVE_END_COMPLETED, t ? t->trolley_position_m() : ref.x_m);
        set_state(crane_dds::CONTROLLER_DONE, now);
        set_state(crane_dds::CONTROLLER_IDLE, now);
      }
      break;
    }
    case crane_dds::CONTROLLER_STOPPING: {
      ref = stop_->at(clock);
      move_time_s_ = clock - stop_->start_s;
      const bool still = t && std::abs(t->trolley_speed_mps()) < 0.005;
      const double hold_s = shutting_down_ ? 0.0 : kStopHoldS;
      if (clock >= stop_->end_s + hold_s && still) {
        hold_x_m_ = ref.x_m;
        hold_cable_m_ = ref.cable_m;
        stop_.reset();
        end_move(crane_dds::MOVE_END_STOPPED, t ? t->trolley_position_m() : ref.x_m);
        set_state(crane_dds::CONTROLLER_STOPPED, now);
        set_state(crane_dds::CONTROLLER_IDLE, now);
      }
      break;
    }
    case crane_dds::CONTROLLER_IDLE:
      if (fresh && holding_) ref = hold_reference(*t, clock);
      break;
    default:
      break;
  }

  if (state_ == crane_dds::CONTROLLER_FAULT) {
    // No (fresh) telemetry: no feedback to act on. Zero trolley force, hoist held.
    crane_dds::ActuatorCommand c;
    c.crane_id(config_.crane.id);
    c.command_number(++command_number_);
    c.stamp_ns(dds::wall_ns());
    c.trolley_force_n(0.0);
    c.hoist_cable_m(fault_cable_m_);
    commands_->write(c);
  } else if (fresh && holding_) {
    const double x = t->trolley_position_m(), xd = t->trolley_speed_mps();
    tracking_error_m_ = ref.x_m - x;
    if (state_ != crane_dds::CONTROLLER_IDLE) {
      max_tracking_error_m_ = std::max(max_tracking_error_m_, std::abs(tracking_error_m_));
    }
    crane_dds::ActuatorCommand c;
    c.crane_id(config_.crane.id);
    c.command_number(++command_number_);
    c.stamp_ns(dds::wall_ns());
    c.trolley_force_n(pd_.update(ref, x, xd));
    c.hoist_cable_m(ref.cable_m);
    c.hoist_cable_speed_mps(ref.cabled_mps);
    c.hoist_cable_accel_mps2(ref.cabledd_mps2);
    commands_->write(c);
  }

  const double status_period =
      state_ == crane_dds::CONTROLLER_IDLE || state_ == crane_dds::CONTROLLER_FAULT ? 0.2 : 0.05;
  if (now - last_status_s_ >= status_period) publish_status(now);
  schedule();
}

void ControllerNode::end_move(crane_dds::MoveEnd end, double x_m) {
  const char* how = end == crane_dds::MOVE_END_COMPLETED ? "completed"
                    : end == crane_dds::MOVE_END_STOPPED ? "stopped"
                                                         : "abandoned";
  std::cerr << "crane-controller: job '" << job_id_ << "': move " << how << " at " << x_m << " m (max swing "
            << max_swing_rad_ << " rad, residual " << residual_swing_rad_ << " rad)\n";
  last_job_id_ = job_id_;
  last_job_end_ = end;
  last_job_end_position_m_ = x_m;
}

void ControllerNode::check_supervision(double now, bool on_time) {
  const double heard_s = last_dispatcher_s_.load();
  const bool supervised = heard_s > 0.0 && now - heard_s <= config_.controller.supervision_timeout_s;
  if (supervised == supervised_ || (!supervised && !on_time)) return;  // a late tick of ours decides nothing
  supervised_ = supervised;
  if (supervised) {
    std::cerr << "crane-controller: supervised (dispatcher alive)\n";
  } else {
    const bool moving = state_ == crane_dds::CONTROLLER_TRACKING || state_ == crane_dds::CONTROLLER_SETTLING;
    const bool finish = config_.controller.on_supervision_loss == config::SupervisionLossPolicy::kFinishMove;
    std::cerr << "crane-controller: supervision lost (no dispatcher for "
              << config_.controller.supervision_timeout_s << " s)";
    if (moving) {
      std::cerr << ": job '" << job_id_ << "': " << (finish ? "finishing the move" : "swing-free stop")
                << " (controller.on_supervision_loss: " << (finish ? "finish" : "stop") << ")";
    }
    std::cerr << "\n";
    if (moving && !finish && state_ == crane_dds::CONTROLLER_TRACKING) begin_stop(crane_clock(now), false);
  }
  publish_status(now);
}

void ControllerNode::reset_hold_reference() {
  hold_ref_x_m_ = hold_x_m_;
  hold_ref_v_mps_ = 0.0;
  hold_ref_clock_s_ = -1.0;
}

plan::TrajectorySample ControllerNode::hold_reference(const crane_dds::Telemetry& t, double clock) {
  const double dt = hold_ref_clock_s_ < 0.0 ? 0.0 : std::clamp(clock - hold_ref_clock_s_, 0.0, 0.01);
  hold_ref_clock_s_ = clock;
  const double cable_m = std::max(t.cable_length_m(), 0.05);
  const double c = 2.0 * kHoldDampingRatio * std::sqrt(config_.simulator.crane.gravity_mps2 * cable_m);
  const double w = kHoldReturnRadps;
  const double a = std::clamp(c * t.swing_rate_radps() - w * w * (hold_ref_x_m_ - hold_x_m_) - 2.0 * w * hold_ref_v_mps_,
                              -kHoldAccelMaxMps2, kHoldAccelMaxMps2);
  hold_ref_v_mps_ += a * dt;
  hold_ref_x_m_ += hold_ref_v_mps_ * dt;
  const plan::CraneLimits& limits = config_.crane.limits;
  if (hold_ref_x_m_ < limits.rail_min_m || hold_ref_x_m_ > limits.rail_max_m) {
    hold_ref_x_m_ = std::clamp(hold_ref_x_m_, limits.rail_min_m, limits.rail_max_m);
    hold_ref_v_mps_ = 0.0;  // at the end of the rail: damp from the other side only
  }
  plan::TrajectorySample ref;
  ref.x_m = hold_ref_x_m_;
  ref.xd_mps = hold_ref_v_mps_;
  ref.xdd_mps2 = a;
  ref.cable_m = hold_cable_m_;
  return ref;
}

void ControllerNode::set_state(crane_dds::ControllerState state, double now) {
  state_ = state;
  if (state == crane_dds::CONTROLLER_IDLE) {
    reset_hold_reference();
    last_status_s_ = now;  // the DONE/STOPPED sample just sent stands for this tick
    return;
  }
  publish_status(now);
}

void ControllerNode::publish_status(double now) {
  last_status_s_ = now;
  crane_dds::ControllerStatus s;
  s.crane_id(config_.crane.id);
  s.job_id(state_ == crane_dds::CONTROLLER_IDLE ? std::string() : job_id_);
  s.state(state_);
  s.stamp_ns(dds::wall_ns());
  s.move_time_s(move_time_s_);
  s.move_duration_s(move_ ? move_->trajectory.duration_s() : 0.0);
  s.settle_s(config_.controller.settle_s);
  s.tracking_error_m(tracking_error_m_);
  s.max_tracking_error_m(max_tracking_error_m_);
  s.rate_hz(config_.controller.rate_hz);
  s.late_ticks(late_ticks_);
  s.supervised(supervised_);
  s.max_swing_rad(max_swing_rad_);
  s.residual_swing_rad(residual_swing_rad_);
  s.last_job_id(last_job_id_);
  s.last_job_end(last_job_end_);
  s.last_job_end_position_m(last_job_end_position_m_);
  status_->write(s);
}

}  // namespace crane::services
