#include "dispatcher_node.h"

#include <algorithm>
#include <asio/post.hpp>
#include <cmath>
#include <iostream>
#include <sstream>

#include "crane/plan/task.h"
#include "crane_dds/convert.h"

namespace crane::services {
namespace {

using crane_dds::JobState;

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

/// The measured trolley position / cable length as a planning start: a crane that stopped a
/// hair beyond a rail end or cable limit (the controller settles to µm, not exactly) starts from
/// the limit itself. Further out than kLimitSlackM the value is kept and validation rejects it.
double onto_range(double value, double lo, double hi) {
  if (value < lo && value > lo - DispatcherNode::kLimitSlackM) return lo;
  if (value > hi && value < hi + DispatcherNode::kLimitSlackM) return hi;
  return value;
}

/// At rest: trolley and hoist still, and the swing amplitude (from angle and rate, with the
/// pendulum frequency sqrt(g / L)) small, so that a payload swinging through zero is not.
bool at_rest(const crane_dds::Telemetry& t, double gravity_mps2) {
  const double omega = std::sqrt(gravity_mps2 / std::max(t.cable_length_m(), 1e-3));
  const double amplitude = std::hypot(t.swing_rad(), t.swing_rate_radps() / omega);
  return std::abs(t.trolley_speed_mps()) < DispatcherNode::kRestSpeedMps &&
         std::abs(t.cable_speed_mps()) < DispatcherNode::kRestSpeedMps &&
         amplitude < DispatcherNode::kRestSwingRad;
}

}  // namespace

Expected<std::unique_ptr<dds::Node>> DispatcherNode::create(asio::io_context& io,
                                                            const config::PlantConfig& config) {
  auto participant = dds::Participant::create(config, "crane-dispatcher");
  if (!participant) return participant.error();
  std::cerr << "crane-dispatcher: crane '" << config.crane.id << "', " << (*participant)->describe() << "\n";
  return std::unique_ptr<dds::Node>(new DispatcherNode(io, config, std::move(participant).value()));
}

DispatcherNode::DispatcherNode(asio::io_context& io, const config::PlantConfig& config,
                               std::unique_ptr<dds::Participant> participant)
    : io_(io), config_(config), participant_(std::move(participant)), timer_(io) {
  lanes_[config_.crane.id].crane_id = config_.crane.id;
  status_ =
      std::make_unique<dds::Writer<crane_dds::JobStatusPubSubType>>(*participant_, dds::kJobStatusTopic);
  plan_requests_ =
      std::make_unique<dds::Writer<crane_dds::PlanRequestPubSubType>>(*participant_, dds::kPlanRequestTopic);
  execute_ = std::make_unique<dds::Writer<crane_dds::PlanPubSubType>>(*participant_, dds::kExecuteTopic);
  stop_writer_ =
      std::make_unique<dds::Writer<crane_dds::StopCommandPubSubType>>(*participant_, dds::kStopCommandTopic);
  requests_ = std::make_unique<dds::Reader<crane_dds::JobRequestPubSubType>>(
      *participant_, dds::kJobRequestTopic,
      [this](const crane_dds::JobRequest& r) { asio::post(io_, [this, r] { on_request(r); }); });
  stops_ = std::make_unique<dds::Reader<crane_dds::StopCommandPubSubType>>(
      *participant_, dds::kStopCommandTopic,
      [this](const crane_dds::StopCommand& s) { asio::post(io_, [this, s] { on_stop(s); }); });
  plans_ = std::make_unique<dds::Reader<crane_dds::PlanPubSubType>>(
      *participant_, dds::kPlanTopic,
      [this](const crane_dds::Plan& p) { asio::post(io_, [this, p] { on_plan(p); }); });
  controller_ = std::make_unique<dds::Reader<crane_dds::ControllerStatusPubSubType>>(
      *participant_, dds::kControllerStatusTopic, [this](const crane_dds::ControllerStatus& s) {
        asio::post(io_, [this, s] { on_controller_status(s); });
      });
  telemetry_ = std::make_unique<dds::Reader<crane_dds::TelemetryPubSubType>>(
      *participant_, dds::kTelemetryTopic,
      [this](const crane_dds::Telemetry& t) { asio::post(io_, [this, t] { on_telemetry(t); }); });
  schedule_tick();
}

DispatcherNode::~DispatcherNode() {
  telemetry_.reset();
  controller_.reset();
  plans_.reset();
  stops_.reset();
  requests_.reset();
}

DispatcherNode::Lane* DispatcherNode::lane_of(const std::string& crane_id) {
  auto it = lanes_.find(crane_id);
  return it == lanes_.end() ? nullptr : &it->second;
}

// ------------------------------------------------------------------------------------ intake

void DispatcherNode::on_request(const crane_dds::JobRequest& request) {
  if (auto it = jobs_.find(request.job_id()); it != jobs_.end()) {
    publish(it->second);  // idempotent: the same status back, never run twice
    return;
  }
  Job job;
  job.request = request;
  job.order = next_order_++;
  job.status.job_id(request.job_id());
  job.status.crane_id(request.crane_id());
  job.status.target_position_m(request.target_position_m());
  job.status.submitted_ns(dds::wall_ns());
  Job& stored = jobs_.emplace(request.job_id(), std::move(job)).first->second;

  if (auto error = validate(request, stored)) {
    std::cerr << "crane-dispatcher: job '" << request.job_id() << "' rejected: " << error->code << ": "
              << error->message << "\n";
    stored.status.state(crane_dds::JOB_REJECTED);
    stored.status.reason_code(error->code);
    stored.status.reason_text(error->message);
    stored.status.finished_ns(dds::wall_ns());
    publish(stored);
    retain_final(stored);
    return;
  }
  Lane& lane = *lane_of(request.crane_id());
  stored.status.state(crane_dds::JOB_QUEUED);
  lane.queue.push_back(request.job_id());
  sort_queue(lane);
  std::cerr << "crane-dispatcher: job '" << request.job_id() << "' queued (target "
            << request.target_position_m() << " m)\n";
  publish_queue_positions(lane);
  pump(lane);
}

std::optional<Error> DispatcherNode::validate(const crane_dds::JobRequest& r, Job& job) const {
  if (r.job_id().empty()) return Error{"bad_job_id", "job_id must not be empty"};
  auto lane = lanes_.find(r.crane_id());
  if (lane == lanes_.end()) {
    return Error{"unknown_crane", "crane '" + r.crane_id() + "' is not a crane of this plant (known: '" +
                                      config_.crane.id + "')"};
  }
  const std::pair<const char*, double> numbers[] = {{"target_position_m", r.target_position_m()},
                                                    {"cable_travel_m", r.cable_travel_m()},
                                                    {"cable_drop_m", r.cable_drop_m()},
                                                    {"max_speed_mps", r.max_speed_mps()},
                                                    {"alpha_s_per_rad", r.alpha_s_per_rad()}};
  for (const auto& [name, value] : numbers) {
    if (!std::isfinite(value))
      return Error{"not_finite", std::string(name) + " must be a finite number, got " + num(value)};
  }
  const plan::CraneLimits& limits = config_.crane.limits;
  if (r.max_speed_mps() < 0.0 || r.max_speed_mps() > limits.trolley_speed_max_mps) {
    return Error{"bad_speed_limit", "max_speed_mps must be in (0, " + num(limits.trolley_speed_max_mps) +
                                        "] (0 = plant limit), got " + num(r.max_speed_mps())};
  }
  if (r.alpha_s_per_rad() < 0.0) {
    return Error{"bad_alpha",
                 "alpha_s_per_rad must be > 0 (0 = plant default), got " + num(r.alpha_s_per_rad())};
  }
  job.max_speed_mps = r.max_speed_mps() > 0.0 ? r.max_speed_mps() : limits.trolley_speed_max_mps;
  job.alpha = r.alpha_s_per_rad() > 0.0 ? r.alpha_s_per_rad() : config_.planner.alpha;

  // Rail and cable checks of the core, from where the crane is now (or is parked).
  plan::Task task;
  const auto& latest = lane->second.latest;
  task.start_m = onto_range(latest ? latest->trolley_position_m() : config_.crane.park_position_m,
                            limits.rail_min_m, limits.rail_max_m);
  task.cable_start_m = onto_range(latest ? latest->cable_length_m() : config_.crane.park_cable_m,
                                  limits.cable_min_m, limits.cable_max_m);
  task.target_m = r.target_position_m();
  task.cable_travel_m = r.cable_travel_m();
  task.cable_end_m = r.cable_drop_m();
  plan::CraneLimits job_limits = limits;
  job_limits.trolley_speed_max_mps = job.max_speed_mps;
  if (auto error = plan::validate_task(task, job_limits)) return error;
  return std::nullopt;
}

void DispatcherNode::sort_queue(Lane& lane) {
  std::stable_sort(lane.queue.begin(), lane.queue.end(), [&](const std::string& a, const std::string& b) {
    const Job& ja = jobs_.at(a);
    const Job& jb = jobs_.at(b);
    if (ja.request.priority() != jb.request.priority()) return ja.request.priority() > jb.request.priority();
    return ja.order < jb.order;
  });
}

void DispatcherNode::publish_queue_positions(Lane& lane) {
  for (std::size_t i = 0; i < lane.queue.size(); ++i) {
    Job& job = jobs_.at(lane.queue[i]);
    const int position = static_cast<int>(i) + 1;
    if (job.status.queue_position() != position || job.status.state() != crane_dds::JOB_QUEUED) {
      job.status.queue_position(position);
      publish(job);
    }
  }
}

// ------------------------------------------------------------------------------ scheduling

void DispatcherNode::pump(Lane& lane) {
  if (!lane.active.empty() || lane.queue.empty()) return;
  lane.active = lane.queue.front();
  lane.queue.erase(lane.queue.begin());
  Job& job = jobs_.at(lane.active);
  job.status.state(crane_dds::JOB_PLANNING);
  job.status.queue_position(0);
  job.phase_start_s = dds::mono_s();
  publish(job);
  publish_queue_positions(lane);
  advance_planning(lane, job);
}

void DispatcherNode::advance_planning(Lane& lane, Job& job) {
  const double now = dds::mono_s();
  if (job.plan_sent) {
    if (now - job.phase_start_s < kPlanTimeoutS) return;
    if (job.plan_attempts >= kPlanAttempts) {
      finish(lane, job, crane_dds::JOB_FAILED, "planner_timeout",
             "no plan after " + std::to_string(kPlanAttempts) + " requests of " + num(kPlanTimeoutS) + " s");
      return;
    }
    job.plan_sent = false;  // ask again
  }
  const double waited = now - job.phase_start_s;
  if (!lane.latest || now - lane.latest_s > 1.0) {
    if (waited > kTelemetryWaitS) {
      finish(lane, job, crane_dds::JOB_REJECTED, "no_telemetry",
             "no telemetry from crane '" + lane.crane_id + "' for " + num(kTelemetryWaitS) + " s");
    }
    return;
  }
  const crane_dds::Telemetry& t = *lane.latest;
  if (!at_rest(t, config_.simulator.crane.gravity_mps2)) {
    if (waited > kRestWaitS) {
      finish(lane, job, crane_dds::JOB_REJECTED, "crane_not_at_rest",
             "crane not at rest within " + num(kRestWaitS) + " s (speed " + num(t.trolley_speed_mps()) +
                 " m/s, swing " + num(t.swing_rad()) + " rad, swing rate " + num(t.swing_rate_radps()) +
                 " rad/s)");
    }
    return;
  }
  if (plan_requests_->matched() == 0) {
    if (waited > kPeerWaitS) {
      finish(lane, job, crane_dds::JOB_FAILED, "planner_unavailable", "no planner on the bus");
    }
    return;
  }
  crane_dds::PlanRequest request;
  request.job_id(job.request.job_id());
  request.crane_id(lane.crane_id);
  const plan::CraneLimits& crane = config_.crane.limits;
  request.start_position_m(onto_range(t.trolley_position_m(), crane.rail_min_m, crane.rail_max_m));
  request.target_position_m(job.request.target_position_m());
  request.cable_start_m(onto_range(t.cable_length_m(), crane.cable_min_m, crane.cable_max_m));
  request.cable_travel_m(job.request.cable_travel_m());
  request.cable_end_m(job.request.cable_drop_m());
  request.max_speed_mps(job.max_speed_mps);
  request.alpha_s_per_rad(job.alpha);
  request.attempt(++job.plan_attempts);
  // The crane may have moved since the job was accepted: check the task as it is now.
  plan::CraneLimits limits = config_.crane.limits;
  limits.trolley_speed_max_mps = job.max_speed_mps;
  if (auto error = plan::validate_task(dds::task_of(request), limits)) {
    finish(lane, job, crane_dds::JOB_REJECTED, error->code, error->message);
    return;
  }
  job.status.start_position_m(request.start_position_m());
  job.plan_sent = true;
  job.phase_start_s = now;
  plan_requests_->write(request);
}

void DispatcherNode::on_plan(const crane_dds::Plan& plan) {
  Lane* lane = lane_of(plan.crane_id());
  if (lane == nullptr || lane->active != plan.job_id()) return;
  Job& job = jobs_.at(plan.job_id());
  if (job.status.state() != crane_dds::JOB_PLANNING || !job.plan_sent) return;
  if (!plan.feasible()) {
    finish(*lane, job, crane_dds::JOB_REJECTED,
           plan.reason_code().empty() ? "infeasible" : plan.reason_code(), plan.reason_text());
    return;
  }
  job.plan = plan;
  auto& summary = job.status.plan();
  summary.valid(true);
  summary.duration_s(plan.duration_s());
  summary.peak_swing_rad(plan.peak_swing_rad());
  summary.cruise_speed_mps(plan.cruise_speed_mps());
  summary.objective(plan.objective());
  summary.tf1_s(plan.tf1_s());
  summary.tf2_s(plan.tf2_s());
  job.phase_start_s = dds::mono_s();
  start_execution(*lane, job);
}

void DispatcherNode::start_execution(Lane& lane, Job& job) {
  if (execute_->matched() == 0) {
    if (dds::mono_s() - job.phase_start_s > kPeerWaitS) {
      finish(lane, job, crane_dds::JOB_FAILED, "controller_unavailable", "no controller on the bus");
    }
    return;  // retried from tick()
  }
  lane.metrics = Metrics{};
  job.execute_sent = true;
  job.phase_start_s = dds::mono_s();
  job.status.state(crane_dds::JOB_EXECUTING);
  job.status.started_ns(dds::wall_ns());
  job.status.progress(0.0);
  execute_->write(*job.plan);
  std::cerr << "crane-dispatcher: job '" << job.request.job_id() << "' executing (" << job.plan->duration_s()
            << " s, theta_max " << job.plan->peak_swing_rad() << " rad)\n";
  publish(job);
}

// ------------------------------------------------------------------------------- execution

void DispatcherNode::on_controller_status(const crane_dds::ControllerStatus& s) {
  Lane* lane = lane_of(s.crane_id());
  if (lane == nullptr || lane->active.empty() || lane->active != s.job_id()) return;
  Job& job = jobs_.at(lane->active);
  if (job.status.state() != crane_dds::JOB_EXECUTING) return;
  const double now = dds::mono_s();
  job.controller_seen = true;
  job.last_controller_s = now;
  switch (s.state()) {
    case crane_dds::CONTROLLER_TRACKING:
    case crane_dds::CONTROLLER_SETTLING:
      if (s.move_duration_s() > 0.0)
        job.status.progress(std::min(1.0, s.move_time_s() / s.move_duration_s()));
      if (s.state() == crane_dds::CONTROLLER_SETTLING) lane->metrics.settling = true;
      if (job.cancel_requested && now - job.stop_resent_s > 0.5) {
        // The controller started (or went on) after the cancel: tell it again.
        crane_dds::StopCommand stop;
        stop.crane_id(lane->crane_id);
        stop.kind(crane_dds::STOP_CANCEL_JOB);
        stop.job_id(job.request.job_id());
        stop.submitter("crane-dispatcher");
        stop.issued_ns(dds::wall_ns());
        job.stop_resent_s = now;
        stop_writer_->write(stop);
      }
      break;
    case crane_dds::CONTROLLER_DONE: {
      fill_outcome(*lane, job);
      const auto& o = job.status.outcome();
      if (job.cancel_requested) {
        finish(*lane, job, crane_dds::JOB_CANCELLED, job.cancel_code,
               job.cancel_text + " (the move had ended)");
      } else if (o.telemetry_samples() == 0) {
        finish(*lane, job, crane_dds::JOB_FAILED, "no_telemetry", "no telemetry received during the move");
      } else if (o.final_position_error_m() > kPositionToleranceM) {
        finish(*lane, job, crane_dds::JOB_FAILED, "tolerance",
               "final position error " + num(o.final_position_error_m()) + " m exceeds " +
                   num(kPositionToleranceM) + " m");
      } else {
        finish(*lane, job, crane_dds::JOB_SUCCEEDED, "", "");
      }
      break;
    }
    case crane_dds::CONTROLLER_STOPPED:
      fill_outcome(*lane, job);
      finish(*lane, job, crane_dds::JOB_CANCELLED, job.cancel_requested ? job.cancel_code : "stopped",
             job.cancel_requested ? job.cancel_text : "the controller stopped the move");
      break;
    default:
      break;
  }
}

void DispatcherNode::on_telemetry(const crane_dds::Telemetry& t) {
  Lane* lane = lane_of(t.crane_id());
  if (lane == nullptr) return;
  const double now = dds::mono_s();
  lane->latest = t;
  lane->latest_s = now;
  if (lane->active.empty()) return;
  Job& job = jobs_.at(lane->active);
  if (job.status.state() != crane_dds::JOB_EXECUTING) return;
  Metrics& m = lane->metrics;
  if (m.samples > 0) m.max_gap_s = std::max(m.max_gap_s, now - m.last_sample_s);
  m.last_sample_s = now;
  ++m.samples;
  m.max_swing = std::max(m.max_swing, std::abs(t.swing_rad()));
  m.max_speed = std::max(m.max_speed, std::abs(t.trolley_speed_mps()));
  if (m.settling) m.residual_swing = std::max(m.residual_swing, std::abs(t.swing_rad()));
}

void DispatcherNode::fill_outcome(Lane& lane, Job& job) {
  auto& o = job.status.outcome();
  const Metrics& m = lane.metrics;
  o.valid(true);
  const double x = lane.latest ? lane.latest->trolley_position_m() : std::nan("");
  o.final_position_m(x);
  o.final_position_error_m(std::abs(x - job.request.target_position_m()));
  o.max_swing_rad(m.max_swing);
  o.residual_swing_rad(m.residual_swing);
  o.max_speed_mps(m.max_speed);
  o.telemetry_samples(m.samples);
  o.telemetry_gap_max_s(m.max_gap_s);
}

void DispatcherNode::advance_executing(Lane& lane, Job& job) {
  const double now = dds::mono_s();
  if (!job.execute_sent) {
    start_execution(lane, job);
    return;
  }
  const double since = job.controller_seen ? now - job.last_controller_s : now - job.phase_start_s;
  if (since > kControllerSilenceS) {
    fill_outcome(lane, job);
    finish(lane, job, crane_dds::JOB_FAILED, "controller_timeout",
           "no progress from the controller for " + num(kControllerSilenceS) + " s");
    return;
  }
  if (job.cancel_requested && now - job.cancel_s > kStopConfirmS) {
    fill_outcome(lane, job);
    finish(lane, job, crane_dds::JOB_CANCELLED, job.cancel_code,
           job.cancel_text + " (stop not confirmed by the controller)");
    return;
  }
  if (now - job.last_progress_s >= 0.2) {  // progress, 5 Hz
    job.last_progress_s = now;
    publish(job);
  }
}

void DispatcherNode::finish(Lane& lane, Job& job, JobState state, const std::string& code,
                            const std::string& text) {
  job.status.state(state);
  job.status.reason_code(code);
  job.status.reason_text(text);
  job.status.finished_ns(dds::wall_ns());
  if (state == crane_dds::JOB_SUCCEEDED) job.status.progress(1.0);
  const auto& o = job.status.outcome();
  std::cerr << "crane-dispatcher: job '" << job.request.job_id() << "' " << dds::to_string(state)
            << (code.empty() ? "" : ": " + code + ": " + text);
  if (o.valid()) {
    std::cerr << " (final error " << o.final_position_error_m() * 1e3 << " mm, max swing "
              << o.max_swing_rad() << " rad, residual " << o.residual_swing_rad() << " rad, "
              << o.telemetry_samples() << " samples)";
  }
  std::cerr << "\n";
  publish(job);
  retain_final(job);
  if (lane.active == job.request.job_id()) {
    lane.active.clear();
    pump(lane);
  }
}

// ------------------------------------------------------------------------------- stopping

void DispatcherNode::on_stop(const crane_dds::StopCommand& s) {
  const double now = dds::mono_s();
  const bool emergency = s.kind() == crane_dds::STOP_EMERGENCY;
  const std::string code = emergency ? "emergency_stop" : "cancelled";
  const std::string text = (emergency ? "emergency stop" : "cancelled") +
                           (s.submitter().empty() ? std::string() : " by " + s.submitter());
  auto cancel = [&](Lane& lane, Job& job) {
    if (dds::is_final(job.status.state())) {
      publish(job);
      return;
    }
    if (job.status.state() == crane_dds::JOB_QUEUED) {
      lane.queue.erase(std::remove(lane.queue.begin(), lane.queue.end(), job.request.job_id()),
                       lane.queue.end());
      finish(lane, job, crane_dds::JOB_CANCELLED, code, text);
      publish_queue_positions(lane);
    } else if (job.status.state() == crane_dds::JOB_PLANNING || !job.execute_sent) {
      finish(lane, job, crane_dds::JOB_CANCELLED, code, text);
    } else if (!job.cancel_requested) {
      job.cancel_requested = true;  // the controller got the same command; wait for STOPPED
      job.cancel_s = now;
      job.cancel_code = code;
      job.cancel_text = text;
    }
  };
  if (!emergency) {
    if (s.job_id() == "") return;
    auto it = jobs_.find(s.job_id());
    if (it == jobs_.end() || it->second.request.job_id().empty()) return;
    Lane* lane = lane_of(it->second.request.crane_id());
    if (lane == nullptr) {
      publish(it->second);
      return;
    }
    cancel(*lane, it->second);
    return;
  }
  for (auto& [id, lane] : lanes_) {
    if (!s.crane_id().empty() && s.crane_id() != id) continue;
    const std::vector<std::string> queued = lane.queue;
    for (const auto& job_id : queued) cancel(lane, jobs_.at(job_id));
    if (!lane.active.empty()) cancel(lane, jobs_.at(lane.active));
  }
}

// ---------------------------------------------------------------------------------- ticks

void DispatcherNode::schedule_tick() {
  timer_.expires_after(std::chrono::milliseconds(20));
  timer_.async_wait([this](const std::error_code& ec) {
    if (!ec) tick();
  });
}

void DispatcherNode::tick() {
  for (auto& [id, lane] : lanes_) {
    if (lane.active.empty()) {
      pump(lane);
      continue;
    }
    Job& job = jobs_.at(lane.active);
    if (job.status.state() == crane_dds::JOB_PLANNING && !job.plan) {
      advance_planning(lane, job);
    } else if (job.status.state() == crane_dds::JOB_PLANNING ||
               job.status.state() == crane_dds::JOB_EXECUTING) {
      advance_executing(lane, job);
    }
  }
  schedule_tick();
}

void DispatcherNode::retain_final(Job& job) {
  final_order_.push_back(job.request.job_id());
  if (final_order_.size() > kRetainedFinalStatuses) {
    Job& oldest = jobs_.at(final_order_.front());
    status_->raw()->unregister_instance(&oldest.status, eprosima::fastdds::dds::HANDLE_NIL);
    final_order_.pop_front();
  }
}

void DispatcherNode::publish(Job& job) { status_->write(job.status); }

}  // namespace crane::services
