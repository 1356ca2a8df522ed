#include "dispatcher_node.h"

#include <algorithm>
#include <asio/post.hpp>
#include <cmath>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <stdexcept>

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
double onto_range(double value, double lo, double hi, double slack_m) {
  if (value < lo && value > lo - slack_m) return lo;
  if (value > hi && value < hi + slack_m) return hi;
  return value;
}

/// At rest: trolley and hoist still, and the swing amplitude (from angle and rate, with the
/// pendulum frequency sqrt(g / L)) small, so that a payload swinging through zero is not.
bool at_rest(const crane_dds::Telemetry& t, double gravity_mps2, const config::DispatcherConfig& d) {
  const double omega = std::sqrt(gravity_mps2 / std::max(t.cable_length_m(), 1e-3));
  const double amplitude = std::hypot(t.swing_rad(), t.swing_rate_radps() / omega);
  return std::abs(t.trolley_speed_mps()) < d.rest_speed_mps && std::abs(t.cable_speed_mps()) < d.rest_speed_mps &&
         amplitude < d.rest_swing_rad;
}

bool controller_free(crane_dds::ControllerState s) {
  return s == crane_dds::CONTROLLER_IDLE || s == crane_dds::CONTROLLER_DONE || s == crane_dds::CONTROLLER_STOPPED;
}

// Journal records: one JSON object each, "e" the event.
nlohmann::json request_json(const crane_dds::JobRequest& r) {
  return {{"job_id", r.job_id()},           {"crane_id", r.crane_id()},
          {"target_m", r.target_position_m()}, {"cable_travel_m", r.cable_travel_m()},
          {"cable_drop_m", r.cable_drop_m()},  {"vmax_mps", r.max_speed_mps()},
          {"alpha", r.alpha_s_per_rad()},      {"priority", r.priority()},
          {"submitter", r.submitter()}};
}

crane_dds::JobRequest request_of(const nlohmann::json& j) {
  crane_dds::JobRequest r;
  r.job_id(j.at("job_id").get<std::string>());
  r.crane_id(j.at("crane_id").get<std::string>());
  r.target_position_m(j.at("target_m").get<double>());
  r.cable_travel_m(j.at("cable_travel_m").get<double>());
  r.cable_drop_m(j.at("cable_drop_m").get<double>());
  r.max_speed_mps(j.at("vmax_mps").get<double>());
  r.alpha_s_per_rad(j.at("alpha").get<double>());
  r.priority(j.at("priority").get<std::int32_t>());
  r.submitter(j.at("submitter").get<std::string>());
  return r;
}

}  // namespace

Expected<std::unique_ptr<dds::Node>> DispatcherNode::create(asio::io_context& io,
                                                            const config::PlantConfig& config) {
  auto participant = dds::Participant::create(config, "crane-dispatcher");
  if (!participant) return participant.error();
  std::string cranes;
  for (const auto& c : config.cranes) cranes += (cranes.empty() ? "'" : ", '") + c.id + "'";
  std::cerr << "crane-dispatcher: cranes " << cranes << ", " << (*participant)->describe() << "\n";
  return std::unique_ptr<dds::Node>(new DispatcherNode(io, config, std::move(participant).value()));
}

DispatcherNode::DispatcherNode(asio::io_context& io, const config::PlantConfig& config,
                               std::unique_ptr<dds::Participant> participant)
    : io_(io), config_(config), participant_(std::move(participant)), timer_(io) {
  for (const auto& crane : config_.cranes) {
    Lane& lane = lanes_[crane.id];
    lane.crane_id = crane.id;
    lane.crane = crane;
  }
  status_ =
      std::make_unique<dds::Writer<crane_dds::JobStatusPubSubType>>(*participant_, dds::kJobStatusTopic);
  plan_requests_ =
      std::make_unique<dds::Writer<crane_dds::PlanRequestPubSubType>>(*participant_, dds::kPlanRequestTopic);
  execute_ = std::make_unique<dds::Writer<crane_dds::PlanPubSubType>>(*participant_, dds::kExecuteTopic);
  // The controllers' supervision (controller.supervision_timeout_s, on_supervision_loss). Not
  // DDS liveliness: in Fast DDS 2.9 any live AUTOMATIC writer of any participant (the crane's own
  // simulator, say) keeps asserting a lost writer's liveliness at a reader (Fast DDS #4373).
  heartbeat_ = std::make_unique<dds::Writer<crane_dds::DispatcherStatusPubSubType>>(
      *participant_, dds::kDispatcherStatusTopic, dds::EndpointTiming{config_.controller.supervision_timeout_s, 0.0});
  beat_.dispatcher_id(dds::process_id());
  stop_writer_ =
      std::make_unique<dds::Writer<crane_dds::StopCommandPubSubType>>(*participant_, dds::kStopCommandTopic);
  requests_ = std::make_unique<dds::Reader<crane_dds::JobRequestPubSubType>>(
      *participant_, dds::kJobRequestTopic,
      [this](const crane_dds::JobRequest& r) { asio::post(io_, [this, r] { on_request(r); }); });
  stops_ = std::make_unique<dds::Reader<crane_dds::StopCommandPubSubType>>(
      *participant_, dds::kStopCommandTopic,
      [this](const crane_dds::StopCommand& s) { asio::post(io_, [this, s] { on_stop(s); }); });
  // The component topics: liveliness tells within dds::kComponentLivelinessS that a writer's
  // process is gone (the writers offer that lease).
  auto lost = [this](const WriterHandle& w) { asio::post(io_, [this, w] { on_writer_lost(w); }); };
  const dds::EndpointTiming live{0.0, std::max(config_.dispatcher.component_timeout_s, dds::kComponentLivelinessS)};
  plans_ = std::make_unique<dds::Reader<crane_dds::PlanPubSubType>>(
      *participant_, dds::kPlanTopic,
      [this](const crane_dds::Plan& p) { asio::post(io_, [this, p] { on_plan(p); }); }, live);
  plans_->on_liveliness_lost(lost);
  controller_ = std::make_unique<dds::Reader<crane_dds::ControllerStatusPubSubType>>(
      *participant_, dds::kControllerStatusTopic,
      dds::Reader<crane_dds::ControllerStatusPubSubType>::SourcedCallback(
          [this](const crane_dds::ControllerStatus& s, const WriterHandle& w) {
            // Stamped on arrival: a backlog on the event loop must not look like a silent peer.
            asio::post(io_, [this, s, w, at = dds::mono_s()] { on_controller_status(s, w, at); });
          }),
      live);
  controller_->on_liveliness_lost(lost);
  telemetry_ = std::make_unique<dds::Reader<crane_dds::TelemetryPubSubType>>(
      *participant_, dds::kTelemetryTopic,
      dds::Reader<crane_dds::TelemetryPubSubType>::SourcedCallback(
          [this](const crane_dds::Telemetry& t, const WriterHandle& w) {
            asio::post(io_, [this, t, w, at = dds::mono_s()] { on_telemetry(t, w, at); });
          }),
      live);
  telemetry_->on_liveliness_lost(lost);
  planner_status_ = std::make_unique<dds::Reader<crane_dds::PlannerStatusPubSubType>>(
      *participant_, dds::kPlannerStatusTopic,
      dds::Reader<crane_dds::PlannerStatusPubSubType>::SourcedCallback(
          [this](const crane_dds::PlannerStatus& p, const WriterHandle& w) {
            asio::post(io_, [this, p, w, at = dds::mono_s()] { on_planner_status(p, w, at); });
          }));
  if (!config_.dispatcher.journal_file.empty()) replay_journal();
  schedule_tick();
}

DispatcherNode::~DispatcherNode() {
  planner_status_.reset();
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
    record_final(stored, crane_dds::JOB_REJECTED, error->code, error->message);
    return;
  }
  Lane& lane = *lane_of(request.crane_id());
  if (static_cast<int>(lane.queue.size()) >= config_.dispatcher.queue_limit) {
    record_final(stored, crane_dds::JOB_REJECTED, "queue_full",
                 "crane '" + lane.crane_id + "' has " + std::to_string(lane.queue.size()) +
                     " jobs queued (dispatcher.queue_limit)");
    return;
  }
  stored.status.state(crane_dds::JOB_QUEUED);
  journal_accept(stored);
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
    std::string known;
    for (const auto& [id, l] : lanes_) known += (known.empty() ? "'" : ", '") + id + "'";
    return Error{"unknown_crane", "crane '" + r.crane_id() + "' is not a crane of this plant (known: " + known + ")"};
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
  const config::CraneConfig& crane = lane->second.crane;
  const plan::CraneLimits& limits = crane.limits;
  const double slack = config_.dispatcher.limit_slack_m;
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
  task.start_m = onto_range(latest ? latest->trolley_position_m() : crane.park_position_m, limits.rail_min_m,
                            limits.rail_max_m, slack);
  task.cable_start_m = onto_range(latest ? latest->cable_length_m() : crane.park_cable_m, limits.cable_min_m,
                                  limits.cable_max_m, slack);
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

std::string DispatcherNode::missing_component(const Lane& lane, bool need_planner) const {
  const double now = dds::mono_s();
  // The simulator (telemetry_rate_hz), the controller (5 Hz idle, 20 Hz busy) and the planner
  // (5 Hz) report often: silence for half the timeout is several periods, and keeps the
  // detection within dispatcher.component_timeout_s.
  const double timeout = config_.dispatcher.component_timeout_s * 0.5;
  if (!lane.latest || lane.simulator_lost || now - lane.latest_s > timeout) return "simulator";
  if (!lane.controller_seen || lane.controller_lost || now - lane.controller_s > timeout ||
      lane.controller_state == crane_dds::CONTROLLER_FAULT) {
    return "controller";
  }
  if (need_planner) {
    bool planner = false;
    for (const auto& [id, beat] : planner_beats_) planner = planner || now - beat.beat_s <= timeout;
    if (!planner) return "planner";
  }
  return "";
}

void DispatcherNode::pump(Lane& lane) {
  if (!lane.active.empty() || lane.queue.empty()) return;
  // Queued jobs wait (they do not fail) until every component of the crane is up and the
  // controller is free.
  std::string waiting = missing_component(lane, true);
  if (waiting.empty() && !controller_free(lane.controller_state)) waiting = "controller to be idle";
  if (waiting != lane.waiting_for) {
    if (!waiting.empty()) {
      std::cerr << "crane-dispatcher: crane '" << lane.crane_id << "': " << lane.queue.size()
                << " queued job(s) wait for the " << waiting << "\n";
    } else {
      std::cerr << "crane-dispatcher: crane '" << lane.crane_id << "': components up\n";
    }
    lane.waiting_for = waiting;
  }
  if (!waiting.empty()) return;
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
  if (!lane.latest) return;  // cannot happen: checked by check_components()
  const crane_dds::Telemetry& t = *lane.latest;
  if (!at_rest(t, config_.simulator.crane.gravity_mps2, config_.dispatcher)) {
    if (waited > kRestWaitS) {
      finish(lane, job, crane_dds::JOB_REJECTED, "crane_not_at_rest",
             "crane not at rest within " + num(kRestWaitS) + " s (speed " + num(t.trolley_speed_mps()) +
                 " m/s, swing " + num(t.swing_rad()) + " rad, swing rate " + num(t.swing_rate_radps()) +
                 " rad/s)");
    }
    return;
  }
  // A planner that is alive (heartbeat) gets the request once its own reader is matched: a
  // killed planner's reader stays matched until its participant lease ends, and a volatile
  // request written to it alone is lost (a restarted planner would then wait for the retry).
  const double timeout = config_.dispatcher.component_timeout_s * 0.5;
  bool planner_reader = false;
  for (const auto& [id, beat] : planner_beats_) {
    planner_reader = planner_reader ||
                     (now - beat.beat_s <= timeout && plan_requests_->matched_with_participant_of(beat.writer));
  }
  if (!planner_reader) return;  // matches soon (tick)
  crane_dds::PlanRequest request;
  request.job_id(job.request.job_id());
  request.crane_id(lane.crane_id);
  const plan::CraneLimits& crane = lane.crane.limits;
  const double slack = config_.dispatcher.limit_slack_m;
  request.start_position_m(onto_range(t.trolley_position_m(), crane.rail_min_m, crane.rail_max_m, slack));
  request.target_position_m(job.request.target_position_m());
  request.cable_start_m(onto_range(t.cable_length_m(), crane.cable_min_m, crane.cable_max_m, slack));
  request.cable_travel_m(job.request.cable_travel_m());
  request.cable_end_m(job.request.cable_drop_m());
  request.max_speed_mps(job.max_speed_mps);
  request.alpha_s_per_rad(job.alpha);
  request.attempt(++job.plan_attempts);
  // The crane may have moved since the job was accepted: check the task as it is now.
  plan::CraneLimits limits = lane.crane.limits;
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
  // The plan goes to this crane's controller once the reader of the process that reports its
  // status is matched (it matches soon: tick). execute_->matched() would also count a killed
  // controller's reader, matched until its participant lease ends: the plan, volatile, would
  // reach only the dead process and the restarted controller would never start the job.
  if (!execute_->matched_with_participant_of(lane.controller_writer)) return;
  lane.metrics = Metrics{};
  job.execute_sent = true;
  job.phase_start_s = dds::mono_s();
  job.status.state(crane_dds::JOB_EXECUTING);
  job.status.started_ns(dds::wall_ns());
  job.status.progress(0.0);
  journal_start(job);  // on disk before the controller can move the crane
  execute_->write(*job.plan);
  std::cerr << "crane-dispatcher: job '" << job.request.job_id() << "' executing (" << job.plan->duration_s()
            << " s, theta_max " << job.plan->peak_swing_rad() << " rad)\n";
  publish(job);
}

// ------------------------------------------------------------------------------- execution

void DispatcherNode::on_controller_status(const crane_dds::ControllerStatus& s, const WriterHandle& writer,
                                          double arrived_s) {
  Lane* lane = lane_of(s.crane_id());
  if (lane == nullptr) return;
  const double now = arrived_s;
  if (!lane->controller_seen || lane->controller_lost) {
    std::cerr << "crane-dispatcher: crane '" << lane->crane_id << "': controller up\n";
  }
  lane->controller_seen = true;
  lane->controller_lost = false;
  lane->controller_s = now;
  lane->controller_writer = writer;
  lane->controller_state = s.state();
  lane->controller_status = s;
  if (lane->active.empty()) return;
  Job& job = jobs_.at(lane->active);
  if (job.out_of_contact) {
    job.last_controller_s = now;
    return;  // reconcile_contact() reads the newest status once the backlog is in
  }
  if (lane->active != s.job_id()) return;
  if (job.status.state() != crane_dds::JOB_EXECUTING) return;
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
      } else if (o.telemetry_samples() == 0 && (!lane->latest || now - lane->latest_s > 0.1)) {
        // (A move over within one telemetry period has no sample of its own: the newest one,
        // fresh, measures it.)
        finish(*lane, job, crane_dds::JOB_FAILED, "no_telemetry", "no telemetry received during the move");
      } else if (o.final_position_error_m() > config_.dispatcher.position_tolerance_m) {
        finish(*lane, job, crane_dds::JOB_FAILED, "tolerance",
               "final position error " + num(o.final_position_error_m()) + " m exceeds " +
                   num(config_.dispatcher.position_tolerance_m) + " m");
      } else {
        finish(*lane, job, crane_dds::JOB_SUCCEEDED, "", "");
      }
      break;
    }
    case crane_dds::CONTROLLER_FAULT:
      check_components(*lane, job);
      break;
    case crane_dds::CONTROLLER_STOPPED:
      fill_outcome(*lane, job);
      finish(*lane, job, crane_dds::JOB_CANCELLED, job.cancel_requested ? job.cancel_code : "stopped",
             job.cancel_requested ? job.cancel_text : "the controller stopped the move");
      break;
    default:
      break;
  }
}

void DispatcherNode::on_telemetry(const crane_dds::Telemetry& t, const WriterHandle& writer, double arrived_s) {
  Lane* lane = lane_of(t.crane_id());
  if (lane == nullptr) return;
  const double now = arrived_s;
  if (!lane->latest || lane->simulator_lost || now - lane->latest_s > config_.dispatcher.component_timeout_s) {
    std::cerr << "crane-dispatcher: crane '" << lane->crane_id << "': telemetry up\n";
  }
  lane->simulator_lost = false;
  lane->telemetry_writer = writer;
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
  // The controller saw every sample the crane sent it (also while the dispatcher was out of
  // contact): its figures for this move count too.
  double max_swing = m.max_swing, residual_swing = m.residual_swing;
  const crane_dds::ControllerStatus& c = lane.controller_status;
  if (c.job_id() == job.request.job_id() || c.last_job_id() == job.request.job_id()) {
    max_swing = std::max(max_swing, c.max_swing_rad());
    residual_swing = std::max(residual_swing, c.residual_swing_rad());
  }
  o.max_swing_rad(max_swing);
  o.residual_swing_rad(residual_swing);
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
  if (job.out_of_contact) {
    reconcile_contact(lane, job);
    return;
  }
  const double since = job.controller_seen ? now - job.last_controller_s : now - job.phase_start_s;
  if (since > 2.0 * config_.dispatcher.component_timeout_s + 1.0) {
    // The controller is alive (check_components) but does not report on this job.
    fill_outcome(lane, job);
    finish(lane, job, crane_dds::JOB_FAILED, "controller_timeout",
           "no progress from the controller on this job for " + num(since) + " s");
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

void DispatcherNode::record_final(Job& job, JobState state, const std::string& code, const std::string& text) {
  job.status.state(state);
  job.status.reason_code(code);
  job.status.reason_text(text);
  job.status.finished_ns(dds::wall_ns());
  if (state == crane_dds::JOB_SUCCEEDED) job.status.progress(1.0);
  journal_final(job);
  publish(job);
  retain_final(job);
}

void DispatcherNode::finish(Lane& lane, Job& job, JobState state, const std::string& code,
                            const std::string& text) {
  record_final(job, state, code, text);
  const auto& o = job.status.outcome();
  std::cerr << "crane-dispatcher: job '" << job.request.job_id() << "' " << dds::to_string(state)
            << (code.empty() ? "" : ": " + code + ": " + text);
  if (o.valid()) {
    std::cerr << " (final error " << o.final_position_error_m() * 1e3 << " mm, max swing "
              << o.max_swing_rad() << " rad, residual " << o.residual_swing_rad() << " rad, "
              << o.telemetry_samples() << " samples)";
  }
  std::cerr << "\n";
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
  if (const double now = dds::mono_s(); now - last_beat_s_ >= 0.1) {  // heartbeat, 10 Hz
    last_beat_s_ = now;
    std::uint32_t active = 0, queued = 0;
    for (const auto& [id, lane] : lanes_) {
      active += lane.active.empty() ? 0 : 1;
      queued += static_cast<std::uint32_t>(lane.queue.size());
    }
    beat_.stamp_ns(dds::wall_ns());
    beat_.beat(beat_.beat() + 1);
    beat_.jobs_active(active);
    beat_.jobs_queued(queued);
    heartbeat_->write(beat_);
  }
  for (auto& [id, lane] : lanes_) {
    if (lane.active.empty()) {
      pump(lane);
      continue;
    }
    Job& job = jobs_.at(lane.active);
    if (!check_components(lane, job)) continue;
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

namespace crane::services {

// ------------------------------------------------------------------------------ components

void DispatcherNode::on_planner_status(const crane_dds::PlannerStatus& status, const WriterHandle& writer,
                                       double arrived_s) {
  auto [it, fresh] = planner_beats_.try_emplace(status.planner_id());
  if (fresh || arrived_s - it->second.beat_s > config_.dispatcher.component_timeout_s) {
    std::cerr << "crane-dispatcher: planner '" << status.planner_id() << "' up\n";
  }
  it->second.beat_s = std::max(it->second.beat_s, arrived_s);
  it->second.writer = writer;
}

void DispatcherNode::on_writer_lost(const WriterHandle& writer) {
  // The writer is named by its handle; should a Fast DDS version not fill it in, a lane whose
  // stream stopped (beyond a few periods of a busy component) is taken as the one lost.
  const double now = dds::mono_s();
  constexpr double kQuietS = 0.15;
  for (auto& [id, lane] : lanes_) {
    if (lane.latest && !lane.simulator_lost && (writer == lane.telemetry_writer || now - lane.latest_s > kQuietS)) {
      std::cerr << "crane-dispatcher: crane '" << id << "': simulator lost (liveliness)\n";
      lane.simulator_lost = true;
    }
    if (lane.controller_seen && !lane.controller_lost &&
        (writer == lane.controller_writer || (!lane.active.empty() && now - lane.controller_s > kQuietS))) {
      std::cerr << "crane-dispatcher: crane '" << id << "': controller lost (liveliness)\n";
      lane.controller_lost = true;
    }
    if (!lane.active.empty()) check_components(lane, jobs_.at(lane.active));
  }
}

bool DispatcherNode::crane_unreachable(const Lane& lane, double now) const {
  // A dead simulator leaves the controller reporting (it faults), a dead controller leaves the
  // telemetry flowing: only a lost host or link silences both at once.
  constexpr double kQuietS = 0.15;
  const bool telemetry_quiet = !lane.latest || lane.simulator_lost || now - lane.latest_s > kQuietS;
  const bool controller_quiet = lane.controller_lost || now - lane.controller_s > kQuietS;
  return telemetry_quiet && controller_quiet;
}

bool DispatcherNode::check_components(Lane& lane, Job& job) {
  const bool planning = job.status.state() == crane_dds::JOB_PLANNING && !job.plan;
  const std::string lost = missing_component(lane, planning);
  if (lost.empty()) return true;
  const double now = dds::mono_s();
  const bool moving = job.status.state() == crane_dds::JOB_EXECUTING && job.execute_sent;
  const bool fault = lost == "controller" && lane.controller_state == crane_dds::CONTROLLER_FAULT;
  if (moving && lost != "planner" && !fault && (job.out_of_contact || crane_unreachable(lane, now))) {
    // The crane may still be moving (the controller's loss-of-supervision policy decides):
    // the job's end is what the controller reports once contact is back.
    job.contact_back_s = 0.0;
    if (job.out_of_contact) return false;
    job.out_of_contact = true;
    job.out_of_contact_s = now;
    const std::string policy =
        config_.controller.on_supervision_loss == config::SupervisionLossPolicy::kFinishMove ? "finish" : "stop";
    job.status.reason_code("link_lost");
    job.status.reason_text("no contact with crane '" + lane.crane_id + "' (controller and telemetry silent for " +
                           num(now - std::min(lane.latest_s, lane.controller_s)) +
                           " s); its controller's policy on loss of supervision is '" + policy +
                           "'; the job's final state follows when contact is back");
    std::cerr << "crane-dispatcher: job '" << job.request.job_id() << "': link_lost: " << job.status.reason_text()
              << "\n";
    publish(job);
    return false;
  }
  std::string text = "the " + lost + " of crane '" + lane.crane_id + "' was lost ";
  if (lost == "planner") {
    text = "the planner was lost (no heartbeat for " + num(config_.dispatcher.component_timeout_s / 2) +
           " s) while planning the job";
  } else if (fault) {
    // The controller stopped driving because the crane's telemetry went stale: the simulator
    // (the crane) is what is lost, whether or not the dispatcher has noticed yet.
    fill_outcome(lane, job);
    finish(lane, job, crane_dds::JOB_FAILED, "simulator_lost",
           "the controller of crane '" + lane.crane_id + "' lost the crane's telemetry (fault)");
    return false;
  } else {
    text += "(" + std::string((lost == "simulator" ? lane.simulator_lost : lane.controller_lost)
                                  ? "liveliness lost"
                                  : "silent for " + num(config_.dispatcher.component_timeout_s / 2) + " s") +
            ")";
  }
  if (job.status.state() == crane_dds::JOB_EXECUTING) fill_outcome(lane, job);
  finish(lane, job, crane_dds::JOB_FAILED, lost + "_lost", text);
  return false;
}

void DispatcherNode::reconcile_contact(Lane& lane, Job& job) {
  // Reliable samples written while out of contact (controller status) arrive first, in a burst:
  // decide on the newest status once they are in, and on fresh telemetry.
  constexpr double kBacklogS = 0.3;
  const double now = dds::mono_s();
  const std::string& id = job.request.job_id();
  if (job.contact_back_s == 0.0) {
    job.contact_back_s = now;
    std::cerr << "crane-dispatcher: crane '" << lane.crane_id << "': contact back after "
              << num(now - job.out_of_contact_s) << " s\n";
  }
  if (now - job.contact_back_s < kBacklogS || !lane.latest || now - lane.latest_s > 0.1) return;
  const crane_dds::ControllerStatus& s = lane.controller_status;
  const std::string lost_for = "contact with crane '" + lane.crane_id + "' was lost for " +
                               num(now - job.out_of_contact_s) + " s";
  job.out_of_contact = false;
  job.last_controller_s = now;
  const bool busy = s.state() == crane_dds::CONTROLLER_TRACKING || s.state() == crane_dds::CONTROLLER_SETTLING ||
                    s.state() == crane_dds::CONTROLLER_STOPPING;
  if (s.job_id() == id && busy) {
    std::cerr << "crane-dispatcher: job '" << id << "': " << lost_for << "; the move goes on\n";
    job.status.reason_code("");
    job.status.reason_text("");
    publish(job);
    return;
  }
  fill_outcome(lane, job);
  const auto& o = job.status.outcome();
  if (s.last_job_id() != id) {
    finish(lane, job, crane_dds::JOB_FAILED, "controller_lost",
           lost_for + "; the controller does not know the job (restarted?), so how far it moved is unknown; "
                      "the crane is at " + num(o.final_position_m()) + " m");
    return;
  }
  switch (s.last_job_end()) {
    case crane_dds::MOVE_END_COMPLETED:
      if (o.final_position_error_m() > config_.dispatcher.position_tolerance_m) {
        finish(lane, job, crane_dds::JOB_FAILED, "tolerance",
               lost_for + "; final position error " + num(o.final_position_error_m()) + " m exceeds " +
                   num(config_.dispatcher.position_tolerance_m) + " m");
      } else if (job.cancel_requested) {
        finish(lane, job, crane_dds::JOB_CANCELLED, job.cancel_code, job.cancel_text + " (the move had ended)");
      } else {
        finish(lane, job, crane_dds::JOB_SUCCEEDED, "",
               lost_for + "; the controller completed the move (policy 'finish')");
      }
      break;
    case crane_dds::MOVE_END_STOPPED:
      if (job.cancel_requested) {
        finish(lane, job, crane_dds::JOB_CANCELLED, job.cancel_code, job.cancel_text);
      } else {
        finish(lane, job, crane_dds::JOB_FAILED, "supervision_lost",
               lost_for + "; the controller stopped the move swing-free at " + num(s.last_job_end_position_m()) +
                   " m (policy 'stop'); the crane is at " + num(o.final_position_m()) + " m");
      }
      break;
    default:
      finish(lane, job, crane_dds::JOB_FAILED, "simulator_lost",
             lost_for + "; the controller lost the crane's telemetry and abandoned the move at " +
                 num(s.last_job_end_position_m()) + " m");
      break;
  }
}

// --------------------------------------------------------------------------------- journal

void DispatcherNode::journal_write(const std::string& record) {
  if (!journal_) return;
  if (auto error = journal_->append(record)) {
    // Without the journal a restart could lose this job: say so loudly, keep serving.
    std::cerr << "crane-dispatcher: journal: " << error->code << ": " << error->message << "\n";
  }
  if (++appended_since_compaction_ >= kCompactEvery) compact_journal();
}

std::string DispatcherNode::accept_record(const Job& job) const {
  nlohmann::json j = {{"e", "accept"}, {"request", request_json(job.request)},
                      {"submitted_ns", job.status.submitted_ns()}};
  return j.dump();
}

std::string DispatcherNode::start_record(const Job& job) const {
  nlohmann::json j = {{"e", "start"}, {"job_id", job.request.job_id()}, {"started_ns", job.status.started_ns()}};
  return j.dump();
}

std::string DispatcherNode::final_record(const Job& job) const {
  const auto& st = job.status;
  const auto& o = st.outcome();
  const auto& p = st.plan();
  nlohmann::json j = {{"e", "final"},
                      {"request", request_json(job.request)},
                      {"state", static_cast<int>(st.state())},
                      {"reason_code", st.reason_code()},
                      {"reason_text", st.reason_text()},
                      {"submitted_ns", st.submitted_ns()},
                      {"started_ns", st.started_ns()},
                      {"finished_ns", st.finished_ns()},
                      {"start_m", st.start_position_m()},
                      {"progress", st.progress()}};
  if (p.valid()) {
    j["plan"] = {p.duration_s(), p.peak_swing_rad(), p.cruise_speed_mps(), p.objective(), p.tf1_s(), p.tf2_s()};
  }
  if (o.valid()) {
    j["outcome"] = {o.final_position_m(), o.final_position_error_m(), o.max_swing_rad(),
                    o.residual_swing_rad(), o.max_speed_mps(), o.telemetry_samples(), o.telemetry_gap_max_s()};
  }
  return j.dump();
}

void DispatcherNode::journal_accept(const Job& job) {
  if (journal_) journal_write(accept_record(job));
}

void DispatcherNode::journal_start(const Job& job) {
  if (journal_) journal_write(start_record(job));
}

void DispatcherNode::journal_final(const Job& job) {
  if (journal_) journal_write(final_record(job));
}

void DispatcherNode::compact_journal() {
  appended_since_compaction_ = 0;
  if (!journal_) return;
  // Journal order is arrival order (a replay rebuilds the queues' tie-break from it).
  std::vector<const Job*> by_order;
  by_order.reserve(jobs_.size());
  for (const auto& [id, job] : jobs_) by_order.push_back(&job);
  std::sort(by_order.begin(), by_order.end(), [](const Job* a, const Job* b) { return a->order < b->order; });
  std::vector<std::string> records;
  records.reserve(by_order.size() + 1);
  for (const Job* job : by_order) {
    if (dds::is_final(job->status.state())) {
      records.push_back(final_record(*job));
    } else {
      records.push_back(accept_record(*job));
      if (job->execute_sent) records.push_back(start_record(*job));
    }
  }
  const std::uint64_t before = journal_->size_bytes();
  if (auto error = journal_->rewrite(records)) {
    std::cerr << "crane-dispatcher: journal: compaction failed, kept appending to the old file: " << error->code
              << ": " << error->message << "\n";
    return;
  }
  std::cerr << "crane-dispatcher: journal compacted: " << before << " -> " << journal_->size_bytes() << " bytes, "
            << records.size() << " records for " << jobs_.size() << " jobs\n";
}

void DispatcherNode::replay_journal() {
  journal::Replay replay;
  auto opened = journal::Journal::open(config_.dispatcher.journal_file, &replay);
  if (!opened) {
    throw std::runtime_error("journal '" + config_.dispatcher.journal_file + "': " + opened.error().message);
  }
  journal_.emplace(std::move(opened).value());
  for (const auto& w : replay.warnings) std::cerr << "crane-dispatcher: journal: warning: " << w << "\n";

  // Rebuild every job in journal order.
  std::vector<std::string> order;
  std::map<std::string, bool> started;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < replay.records.size(); ++i) {
    try {
      const nlohmann::json j = nlohmann::json::parse(replay.records[i]);
      const std::string e = j.at("e").get<std::string>();
      if (e == "start") {
        const std::string id = j.at("job_id").get<std::string>();
        auto it = jobs_.find(id);
        if (it == jobs_.end()) continue;
        started[id] = true;
        it->second.status.started_ns(j.at("started_ns").get<std::int64_t>());
        continue;
      }
      const crane_dds::JobRequest request = request_of(j.at("request"));
      auto [it, fresh] = jobs_.try_emplace(request.job_id());
      Job& job = it->second;
      if (fresh) {
        job.request = request;
        job.order = next_order_++;
        job.status.job_id(request.job_id());
        job.status.crane_id(request.crane_id());
        job.status.target_position_m(request.target_position_m());
        order.push_back(request.job_id());
      }
      job.status.submitted_ns(j.at("submitted_ns").get<std::int64_t>());
      if (e == "accept") {
        job.status.state(crane_dds::JOB_QUEUED);
      } else if (e == "final") {
        job.status.state(static_cast<JobState>(j.at("state").get<int>()));
        job.status.reason_code(j.at("reason_code").get<std::string>());
        job.status.reason_text(j.at("reason_text").get<std::string>());
        job.status.started_ns(j.at("started_ns").get<std::int64_t>());
        job.status.finished_ns(j.at("finished_ns").get<std::int64_t>());
        job.status.start_position_m(j.at("start_m").get<double>());
        job.status.progress(j.at("progress").get<double>());
        if (j.contains("plan")) {
          const auto& a = j["plan"];
          auto& p = job.status.plan();
          p.valid(true);
          p.duration_s(a[0]);
          p.peak_swing_rad(a[1]);
          p.cruise_speed_mps(a[2]);
          p.objective(a[3]);
          p.tf1_s(a[4]);
          p.tf2_s(a[5]);
        }
        if (j.contains("outcome")) {
          const auto& a = j["outcome"];
          auto& o = job.status.outcome();
          o.valid(true);
          o.final_position_m(a[0]);
          o.final_position_error_m(a[1]);
          o.max_swing_rad(a[2]);
          o.residual_swing_rad(a[3]);
          o.max_speed_mps(a[4]);
          o.telemetry_samples(a[5]);
          o.telemetry_gap_max_s(a[6]);
        }
      }
    } catch (const std::exception& ex) {
      ++bad;
      std::cerr << "crane-dispatcher: journal: warning: record " << i << " unreadable, skipped (" << ex.what()
                << ")\n";
    }
  }

  std::size_t finals = 0, requeued = 0, aborted = 0;
  for (const auto& id : order) {
    Job& job = jobs_.at(id);
    Lane* lane = lane_of(job.request.crane_id());
    if (dds::is_final(job.status.state())) {
      ++finals;
    } else if (started.count(id) || lane == nullptr) {
      // Its move may have run (all or part): never run it again.
      ++aborted;
      job.status.state(crane_dds::JOB_FAILED);
      job.status.reason_code("dispatcher_restarted");
      job.status.reason_text(lane == nullptr ? "crane '" + job.request.crane_id() + "' is no longer in the plant"
                                             : "the dispatcher restarted while the job was executing; "
                                               "it is not run again");
      job.status.finished_ns(dds::wall_ns());
      journal_final(job);
      std::cerr << "crane-dispatcher: job '" << id << "' failed: dispatcher_restarted\n";
    } else {
      ++requeued;
      const plan::CraneLimits& limits = lane->crane.limits;
      job.max_speed_mps = job.request.max_speed_mps() > 0.0 ? job.request.max_speed_mps() : limits.trolley_speed_max_mps;
      job.alpha = job.request.alpha_s_per_rad() > 0.0 ? job.request.alpha_s_per_rad() : config_.planner.alpha;
      lane->queue.push_back(id);
    }
    publish(job);
    if (dds::is_final(job.status.state())) retain_final(job);
  }
  for (auto& [id, lane] : lanes_) {
    sort_queue(lane);
    publish_queue_positions(lane);
  }
  std::cerr << "crane-dispatcher: journal '" << config_.dispatcher.journal_file << "': " << replay.records.size()
            << " records, " << order.size() << " jobs (" << finals << " final, " << requeued << " queued again, "
            << aborted << " failed dispatcher_restarted)" << (bad ? ", " + std::to_string(bad) + " unreadable" : "")
            << (replay.warnings.empty() ? "" : ", damaged tail skipped") << "\n";
  if (!replay.records.empty()) compact_journal();
}

}  // namespace crane::services
