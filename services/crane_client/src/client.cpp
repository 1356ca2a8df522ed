#include "crane_client/client.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "crane/dds/convert.h"

namespace crane::client {
namespace {

using Clock = std::chrono::steady_clock;

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(static_cast<long long>(s * 1e3)); }

double deg(double rad) { return rad * 180.0 / std::numbers::pi; }

}  // namespace

Expected<config::PlantConfig> load_config(const std::string& config_file) {
  if (config_file.empty()) return config::default_config();
  return config::load_plant_config(config_file);
}

Expected<std::unique_ptr<CraneClient>> CraneClient::create(const config::PlantConfig& config,
                                                           const std::string& identity) {
  std::unique_ptr<CraneClient> c(new CraneClient(config, identity));
  auto participant = dds::Participant::create(config, "crane-client", identity);
  if (!participant) return participant.error();
  c->participant_ = std::move(participant).value();
  auto& p = *c->participant_;
  // The job-request writer is made by the first submit(): an identity whose permissions do not
  // grant job requests (the operator's) still stops, resets and watches.
  c->stops_ = std::make_unique<dds::Writer<crane_dds::StopCommandPubSubType>>(p, dds::kStopCommandTopic);
  CraneClient* self = c.get();
  c->status_reader_ = std::make_unique<dds::Reader<crane_dds::JobStatusPubSubType>>(
      p, dds::kJobStatusTopic, [self](const crane_dds::JobStatus& s) { self->handle_status(s); });
  c->telemetry_reader_ = std::make_unique<dds::Reader<crane_dds::TelemetryPubSubType>>(
      p, dds::kTelemetryTopic, [self](const crane_dds::Telemetry& t) { self->handle_telemetry(t); });
  c->controller_reader_ = std::make_unique<dds::Reader<crane_dds::ControllerStatusPubSubType>>(
      p, dds::kControllerStatusTopic, [self](const crane_dds::ControllerStatus& s) {
        {
          std::lock_guard lock(self->mutex_);
          self->controllers_[s.crane_id().to_string()] = s;
        }
        self->changed_.notify_all();
      });
  c->dispatcher_reader_ = std::make_unique<dds::Reader<crane_dds::DispatcherStatusPubSubType>>(
      p, dds::kDispatcherStatusTopic, [self](const crane_dds::DispatcherStatus& s) {
        {
          std::lock_guard lock(self->mutex_);
          self->dispatcher_ = s;
        }
        self->changed_.notify_all();
      });
  return c;
}

CraneClient::~CraneClient() {
  dispatcher_reader_.reset();
  controller_reader_.reset();
  telemetry_reader_.reset();
  status_reader_.reset();
  resets_.reset();
  stops_.reset();
  requests_.reset();
}

void CraneClient::handle_status(const crane_dds::JobStatus& s) {
  std::optional<crane_dds::JobRequest> done;
  {
    std::lock_guard lock(mutex_);
    const std::string id = s.job_id().to_string();
    auto& list = history_[id];
    if (list.size() >= kHistoryPerJob) list.erase(list.begin());
    const bool was_final = !list.empty() && dds::is_final(list.back().state());
    list.push_back(s);
    last_status_at_ = Clock::now();
    if (dds::is_final(s.state()) && !was_final) {
      final_jobs_.push_back(id);
      while (history_.size() > kHistoryJobs && !final_jobs_.empty()) {
        history_.erase(final_jobs_.front());
        final_jobs_.pop_front();
      }
    }
    if (dds::is_final(s.state())) {
      if (auto it = pending_.find(s.job_id().to_string()); it != pending_.end()) {
        done = it->second;
        pending_.erase(it);
      }
    }
  }
  if (auto* requests = requests_writer_.load(); done && requests) {
    requests->raw()->unregister_instance(&*done, eprosima::fastdds::dds::HANDLE_NIL);
  }
  changed_.notify_all();
  std::lock_guard lock(callback_mutex_);  // held during the call: replacing waits for it
  if (status_callback_) status_callback_(s);
}

void CraneClient::handle_telemetry(const crane_dds::Telemetry& t) {
  {
    std::lock_guard lock(mutex_);
    telemetry_[t.crane_id().to_string()] = t;
    ++telemetry_count_;
  }
  changed_.notify_all();
  std::lock_guard lock(callback_mutex_);
  if (telemetry_callback_) telemetry_callback_(t);
}

bool CraneClient::wait_for_dispatcher(double timeout_s) {
  // The dispatcher's status writer matched: a dispatcher is on the bus. (A job request written
  // before the dispatcher's reader matches still arrives: the topic is transient-local.)
  return status_reader_->wait_matched(1, ms(timeout_s));
}

bool CraneClient::wait_for_stop_readers(int readers, double timeout_s) {
  return stops_->wait_matched(readers, ms(timeout_s));
}

bool CraneClient::wait_for_reset_readers(int readers, double timeout_s) {
  return resets_ && resets_->wait_matched(readers, ms(timeout_s));
}

bool CraneClient::wait_for_telemetry(double timeout_s) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, seconds(timeout_s), [&] { return telemetry_count_ > 0; });
}

bool CraneClient::submit(const crane_dds::JobRequest& request) {
  {
    // Not under mutex_: creating a writer takes Fast DDS's locks, which its threads hold while
    // they hand us samples (and wait for mutex_).
    std::lock_guard lock(requests_mutex_);
    if (!requests_) {
      try {
        requests_ = std::make_unique<dds::Writer<crane_dds::JobRequestPubSubType>>(*participant_, dds::kJobRequestTopic);
      } catch (const std::runtime_error&) {
        return false;  // this identity may not publish job requests (DDS Security)
      }
      requests_writer_.store(requests_.get());
      // A dispatcher is on the bus (its status reached us): let it read the new writer before the
      // first request, so that requests arrive in submission order. (Requests written before a
      // reader matches arrive too, the topic is transient-local, but as a history replayed per
      // instance, in no particular order.) Without a dispatcher nothing waits.
      if (status_reader_->wait_matched(1, std::chrono::milliseconds(0))) {
        requests_->wait_matched(1, ms(kRequestMatchS));
      }
    }
  }
  {
    std::lock_guard lock(mutex_);
    pending_[request.job_id().to_string()] = request;
  }
  return requests_writer_.load()->write(request);
}

bool CraneClient::cancel(const std::string& job_id, const std::string& submitter) {
  crane_dds::StopCommand c;
  c.kind(crane_dds::STOP_CANCEL_JOB);
  c.job_id(job_id);
  if (auto s = status(job_id)) c.crane_id(s->crane_id().to_string());
  c.submitter(submitter);
  c.issued_ns(dds::wall_ns());
  return stops_->write(c);
}

bool CraneClient::emergency_stop(const std::string& crane_id, const std::string& submitter) {
  crane_dds::StopCommand c;
  c.kind(crane_dds::STOP_EMERGENCY);
  c.crane_id(crane_id);
  c.submitter(submitter);
  c.issued_ns(dds::wall_ns());
  return stops_->write(c);
}

std::string CraneClient::bus() const { return participant_->describe(); }
bool CraneClient::secured() const { return participant_->security().rfind("secured", 0) == 0; }

bool lists_crane(const crane_dds::DispatcherStatus& heartbeat, const std::string& crane_id) {
  const auto& latched = heartbeat.emergency_stopped_cranes();
  return std::any_of(latched.begin(), latched.end(), [&](const auto& c) { return c == crane_id; });
}

std::string Confirmation::missing() const {
  if (controller && dispatcher) return "";
  if (!controller && !dispatcher) return "the controller and the dispatcher";
  return controller ? "the dispatcher" : "the controller";
}

bool CraneClient::keep_until(const std::function<bool()>& send, const std::function<bool()>& done, double period_s,
                             double timeout_s) {
  const auto deadline = Clock::now() + seconds(timeout_s);
  while (true) {
    send();
    const auto next = std::min(deadline, Clock::now() + seconds(period_s));
    std::unique_lock lock(mutex_);
    if (changed_.wait_until(lock, next, done)) return true;
    if (Clock::now() >= deadline) return false;
  }
}

Confirmation CraneClient::emergency_stop_confirmed(const std::string& crane_id, const std::string& submitter,
                                                   double timeout_s) {
  std::vector<std::string> cranes;
  if (crane_id.empty()) {
    for (const auto& c : config_.cranes) cranes.push_back(c.id);
  } else {
    cranes.push_back(crane_id);
  }
  const auto start = Clock::now();
  const auto since = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  Confirmation result;
  const auto done = [&] {  // under mutex_
    bool controllers = true, listed = dispatcher_.has_value();
    for (const auto& id : cranes) {
      const auto it = controllers_.find(id);
      controllers = controllers && it != controllers_.end() && it->second.state() == crane_dds::CONTROLLER_EMERGENCY_STOP;
      listed = listed && lists_crane(*dispatcher_, id);
    }
    if (controllers && !result.controller) result.controller_s = since();
    if (listed && !result.dispatcher) result.dispatcher_s = since();
    result.controller = controllers;
    result.dispatcher = listed;
    return controllers && listed;
  };
  keep_until([&] { return emergency_stop(crane_id, submitter); }, done, kResendPeriodS, timeout_s);
  result.elapsed_s = since();
  return result;
}

std::optional<crane_dds::JobStatus> CraneClient::cancel_confirmed(const std::string& job_id,
                                                                  const std::string& submitter, double timeout_s) {
  const auto done = [&] {  // under mutex_
    const auto it = history_.find(job_id);
    if (it == history_.end() || it->second.empty()) return false;
    const auto& newest = it->second.back();
    return dds::is_final(newest.state()) || newest.reason_code().to_string() == "stopping";
  };
  if (!keep_until([&] { return cancel(job_id, submitter); }, done, 4 * kResendPeriodS, timeout_s)) return std::nullopt;
  return status(job_id);
}

std::optional<crane_dds::JobStatus> CraneClient::confirm_load_confirmed(const std::string& crane_id,
                                                                       const std::string& job_id, bool attached,
                                                                       const std::string& who, double timeout_s) {
  if (!loads_) {
    try {
      loads_ = std::make_unique<dds::Writer<crane_dds::LoadHandlingPubSubType>>(*participant_, dds::kLoadHandlingTopic);
    } catch (const std::runtime_error&) {
      return std::nullopt;  // this identity may not publish confirmations
    }
  }
  crane_dds::LoadHandling c;
  c.crane_id(crane_id);
  c.job_id(job_id);
  c.action(attached ? crane_dds::LOAD_ATTACHED : crane_dds::LOAD_RELEASED);
  c.who(who);
  const crane_dds::OrderStep waiting = attached ? crane_dds::STEP_ATTACH : crane_dds::STEP_RELEASE;
  const auto done = [&] {
    const auto it = history_.find(job_id);
    if (it == history_.end() || it->second.empty()) return false;
    const auto& newest = it->second.back();
    return dds::is_final(newest.state()) || newest.step() > waiting;
  };
  const auto send = [&] {
    c.issued_ns(dds::wall_ns());
    return loads_->write(c);
  };
  if (!keep_until(send, done, 4 * kResendPeriodS, timeout_s)) return std::nullopt;
  return status(job_id);
}

std::optional<Error> CraneClient::open_resets() {
  if (resets_) return std::nullopt;
  try {
    resets_ = std::make_unique<dds::Writer<crane_dds::ResetCommandPubSubType>>(*participant_, dds::kResetCommandTopic);
  } catch (const std::runtime_error&) {
    return Error{"reset_not_permitted",
                 "identity '" + identity_ + "' may not publish crane/reset_command: resets belong to operators (a "
                 "person releases an emergency stop; use --identity " + kOperatorIdentity + ")"};
  }
  return std::nullopt;
}

bool CraneClient::reset(const std::string& crane_id, const std::string& person) {
  if (!resets_) return false;
  crane_dds::ResetCommand r;
  r.crane_id(crane_id);
  r.identity(identity_);
  r.person(person);
  r.issued_ns(dds::wall_ns());
  return resets_->write(r);
}

ResetAnswer CraneClient::reset_confirmed(const std::string& crane_id, const std::string& person, double timeout_s) {
  wait_crane(crane_id, [](const auto& c, const auto& d) { return c && d; }, 2.0);
  const auto before = controller_status(crane_id);
  const std::uint32_t refusals = before ? before->refusals() : 0;
  ResetAnswer answer;
  const auto done = [&] {  // under mutex_
    const auto it = controllers_.find(crane_id);
    const crane_dds::ControllerStatus* c = it == controllers_.end() ? nullptr : &it->second;
    answer.refused = c && c->refusals() > refusals && c->refusal_code() == std::string("reset_refused");
    if (answer.refused) answer.refusal_text = c->refusal_text().to_string();
    answer.controller_released = c && c->state() != crane_dds::CONTROLLER_EMERGENCY_STOP;
    answer.dispatcher_released = dispatcher_ && !lists_crane(*dispatcher_, crane_id);
    return answer.refused || answer.done();
  };
  keep_until([&] { return reset(crane_id, person); }, done, 4 * kResendPeriodS, timeout_s);
  return answer;
}

std::optional<crane_dds::ControllerStatus> CraneClient::controller_status(const std::string& crane_id) const {
  std::lock_guard lock(mutex_);
  auto it = controllers_.find(crane_id);
  if (it == controllers_.end()) return std::nullopt;
  return it->second;
}

std::optional<crane_dds::DispatcherStatus> CraneClient::dispatcher_status() const {
  std::lock_guard lock(mutex_);
  return dispatcher_;
}

bool CraneClient::wait_crane(const std::string& crane_id,
                             const std::function<bool(const std::optional<crane_dds::ControllerStatus>&,
                                                      const std::optional<crane_dds::DispatcherStatus>&)>& done,
                             double timeout_s) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, seconds(timeout_s), [&] {
    auto it = controllers_.find(crane_id);
    return done(it == controllers_.end() ? std::nullopt : std::optional(it->second), dispatcher_);
  });
}

std::optional<crane_dds::JobStatus> CraneClient::status(const std::string& job_id) const {
  std::lock_guard lock(mutex_);
  auto it = history_.find(job_id);
  if (it == history_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::map<std::string, crane_dds::JobStatus> CraneClient::statuses() const {
  std::lock_guard lock(mutex_);
  std::map<std::string, crane_dds::JobStatus> out;
  for (const auto& [id, list] : history_) {
    if (!list.empty()) out.emplace(id, list.back());
  }
  return out;
}

std::vector<crane_dds::JobStatus> CraneClient::history(const std::string& job_id) const {
  std::lock_guard lock(mutex_);
  auto it = history_.find(job_id);
  return it == history_.end() ? std::vector<crane_dds::JobStatus>{} : it->second;
}

std::optional<crane_dds::JobStatus> CraneClient::wait_status(
    const std::string& job_id, const std::function<bool(const crane_dds::JobStatus&)>& done,
    double timeout_s) const {
  std::unique_lock lock(mutex_);
  std::optional<crane_dds::JobStatus> last;
  changed_.wait_for(lock, seconds(timeout_s), [&] {
    auto it = history_.find(job_id);
    if (it == history_.end() || it->second.empty()) return false;
    last = it->second.back();
    return done(*last);
  });
  return last;
}

std::optional<crane_dds::JobStatus> CraneClient::wait_final(const std::string& job_id,
                                                            double timeout_s) const {
  return wait_status(
      job_id, [](const crane_dds::JobStatus& s) { return dds::is_final(s.state()); }, timeout_s);
}

void CraneClient::wait_status_quiet(double quiet_s, double timeout_s) const {
  const auto deadline = Clock::now() + seconds(timeout_s);
  std::unique_lock lock(mutex_);
  std::size_t known = history_.size();
  auto quiet_until = Clock::now() + seconds(quiet_s);
  while (true) {
    const auto now = Clock::now();
    if (now >= quiet_until || now >= deadline) return;
    changed_.wait_until(lock, std::min(quiet_until, deadline));
    if (history_.size() != known) {  // a job not seen before: its stored statuses keep coming
      known = history_.size();
      quiet_until = Clock::now() + seconds(quiet_s);
    }
  }
}

std::optional<crane_dds::Telemetry> CraneClient::latest_telemetry(const std::string& crane_id) const {
  std::lock_guard lock(mutex_);
  auto it = telemetry_.find(crane_id);
  if (it == telemetry_.end()) return std::nullopt;
  return it->second;
}

std::uint64_t CraneClient::telemetry_count() const {
  std::lock_guard lock(mutex_);
  return telemetry_count_;
}

void CraneClient::on_telemetry(std::function<void(const crane_dds::Telemetry&)> callback) {
  std::lock_guard lock(callback_mutex_);
  telemetry_callback_ = std::move(callback);
}

void CraneClient::on_status(std::function<void(const crane_dds::JobStatus&)> callback) {
  std::lock_guard lock(callback_mutex_);
  status_callback_ = std::move(callback);
}

nlohmann::json to_json(const crane_dds::JobStatus& s) {
  nlohmann::json j;
  j["job_id"] = s.job_id().to_string();
  j["crane_id"] = s.crane_id().to_string();
  j["state"] = dds::to_string(s.state());
  j["reason_code"] = s.reason_code().to_string();
  j["reason_text"] = s.reason_text().to_string();
  j["progress"] = s.progress();
  j["queue_position"] = s.queue_position();
  j["submitted_ns"] = s.submitted_ns();
  j["started_ns"] = s.started_ns();
  j["finished_ns"] = s.finished_ns();
  j["start_position_m"] = s.start_position_m();
  j["target_position_m"] = s.target_position_m();
  j["start_bridge_position_m"] = s.start_bridge_position_m();
  j["target_bridge_position_m"] = s.target_bridge_position_m();
  const auto& p = s.plan();
  if (p.valid()) {
    j["plan"] = {{"duration_s", p.duration_s()},
                 {"peak_swing_rad", p.peak_swing_rad()},
                 {"peak_swing_deg", deg(p.peak_swing_rad())},
                 {"cruise_speed_mps", p.cruise_speed_mps()},
                 {"objective", p.objective()},
                 {"tf1_s", p.tf1_s()},
                 {"tf2_s", p.tf2_s()}};
  } else {
    j["plan"] = nullptr;
  }
  const auto& o = s.outcome();
  if (o.valid()) {
    j["outcome"] = {{"final_position_m", o.final_position_m()},
                    {"final_position_error_m", o.final_position_error_m()},
                    {"final_position_error_mm", o.final_position_error_m() * 1e3},
                    {"max_swing_rad", o.max_swing_rad()},
                    {"max_swing_deg", deg(o.max_swing_rad())},
                    {"residual_swing_rad", o.residual_swing_rad()},
                    {"residual_swing_deg", deg(o.residual_swing_rad())},
                    {"max_speed_mps", o.max_speed_mps()},
                    {"telemetry_samples", o.telemetry_samples()},
                    {"telemetry_gap_max_s", o.telemetry_gap_max_s()},
                    {"final_bridge_position_m", o.final_bridge_position_m()},
                    {"max_bridge_speed_mps", o.max_bridge_speed_mps()}};
  } else {
    j["outcome"] = nullptr;
  }
  if (s.from_location().size() > 0 || s.to_location().size() > 0) {
    // A transport order (interface version 7).
    static constexpr const char* kSteps[] = {"none", "to_pick", "attach", "carry", "release", "done"};
    const auto step_name = [](crane_dds::OrderStep step) {
      return step <= crane_dds::STEP_DONE ? kSteps[step] : "?";
    };
    j["from_location"] = s.from_location().to_string();
    j["to_location"] = s.to_location().to_string();
    j["step"] = step_name(s.step());
    j["load_on_hook"] = s.load_on_hook();
    nlohmann::json steps = nlohmann::json::array();
    for (const auto& step : s.steps()) {
      nlohmann::json one{{"step", step_name(step.step())}, {"finished_ns", step.finished_ns()}};
      if (step.outcome().valid()) {
        one["final_position_error_mm"] = step.outcome().final_position_error_m() * 1e3;
        one["max_swing_deg"] = deg(step.outcome().max_swing_rad());
        one["residual_swing_deg"] = deg(step.outcome().residual_swing_rad());
        one["duration_s"] = step.plan().duration_s();
      }
      steps.push_back(one);
    }
    j["steps"] = steps;
  }
  return j;
}

nlohmann::json to_json(const crane_dds::Telemetry& t) {
  return {{"crane_id", t.crane_id().to_string()},
          {"sample_number", t.sample_number()},
          {"stamp_ns", t.stamp_ns()},
          {"time_s", t.time_s()},
          {"trolley_position_m", t.trolley_position_m()},
          {"trolley_speed_mps", t.trolley_speed_mps()},
          {"cable_length_m", t.cable_length_m()},
          {"cable_speed_mps", t.cable_speed_mps()},
          {"swing_rad", t.swing_rad()},
          {"swing_rate_radps", t.swing_rate_radps()},
          {"applied_force_n", t.applied_force_n()},
          {"braked", t.braked()},
          {"bridge_position_m", t.bridge_position_m()},
          {"bridge_speed_mps", t.bridge_speed_mps()},
          {"swing_y_rad", t.swing_y_rad()},
          {"swing_y_rate_radps", t.swing_y_rate_radps()},
          {"bridge_force_n", t.bridge_force_n()},
          {"bridge_end_stop", t.bridge_end_stop()}};
}

}  // namespace crane::client
