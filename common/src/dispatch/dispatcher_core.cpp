#include "crane/dispatch/dispatcher_core.h"

#include "core_rules.h"

// The core's set-up, its ticks, observers and the effects every part writes (logs, store
// records). The job life cycle is in the other files of this folder (dispatcher_core.h lists them).

namespace crane::dispatch {

using namespace rules;

namespace {
constexpr std::size_t kMaxLatchedListed = 64;  // DispatcherStatus.emergency_stopped_cranes bound
}  // namespace

bool is_final(JobState s) { return s >= JobState::kSucceeded; }

const char* to_string(JobState s) {
  switch (s) {
    case JobState::kQueued: return "QUEUED";
    case JobState::kPlanning: return "PLANNING";
    case JobState::kExecuting: return "EXECUTING";
    case JobState::kSucceeded: return "SUCCEEDED";
    case JobState::kFailed: return "FAILED";
    case JobState::kRejected: return "REJECTED";
    case JobState::kCancelled: return "CANCELLED";
  }
  return "?";
}

const char* to_string(OrderStep s) {
  switch (s) {
    case OrderStep::kNone: return "none";
    case OrderStep::kToPick: return "to_pick";
    case OrderStep::kAttach: return "attach";
    case OrderStep::kCarry: return "carry";
    case OrderStep::kRelease: return "release";
    case OrderStep::kDone: return "done";
  }
  return "?";
}

// ------------------------------------------------------------------------------ set-up

DispatcherCore::DispatcherCore(const config::PlantConfig& config, bool store) : config_(config), store_(store) {
  for (const auto& crane : config_.cranes) {
    lanes_.try_emplace(crane.id, crane, silent_after_s());
  }
}

Lane* DispatcherCore::lane_of(const std::string& crane_id) {
  auto it = lanes_.find(crane_id);
  return it == lanes_.end() ? nullptr : &it->second;
}

const Lane* DispatcherCore::lane_of(const std::string& crane_id) const {
  auto it = lanes_.find(crane_id);
  return it == lanes_.end() ? nullptr : &it->second;
}

std::string DispatcherCore::lane_key(const std::string& crane_id) const {
  return lanes_.count(crane_id) ? crane_id : std::string();
}

// ------------------------------------------------------------------------------ observers

const JobStatus* DispatcherCore::status(const std::string& job_id) const {
  auto it = jobs_.find(job_id);
  return it == jobs_.end() ? nullptr : &it->second.status;
}

std::optional<Phase> DispatcherCore::phase(const std::string& job_id) const {
  auto it = jobs_.find(job_id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second.phase;
}

bool DispatcherCore::emergency_stopped(const std::string& crane_id) const {
  const Lane* lane = lane_of(crane_id);
  return lane != nullptr && lane->latch.has_value();
}

HeartbeatInfo DispatcherCore::heartbeat() const {
  HeartbeatInfo beat;
  for (const auto& [id, lane] : lanes_) {
    beat.jobs_active += lane.active.empty() ? 0 : 1;
    beat.jobs_queued += static_cast<std::uint32_t>(lane.queue_size());
    if (lane.latch && beat.emergency_stopped_cranes.size() < kMaxLatchedListed) {
      beat.emergency_stopped_cranes.push_back(id);
    }
  }
  return beat;
}

// ------------------------------------------------------------------------------ ticks

Effects DispatcherCore::tick(Now now, const Links& links) {
  Effects out;
  links_ = links;
  for (auto it = planner_beats_.begin(); it != planner_beats_.end();) {
    it = now.mono_s - it->second > kForgetPlannerS ? planner_beats_.erase(it) : std::next(it);
  }
  for (auto& [id, lane] : lanes_) {
    if (lane.pending_reset && now.mono_s - lane.pending_reset->second >= kResetWaitS) {
      const StopCommand reset = lane.pending_reset->first;
      judge_reset(lane, reset, now, out);
    }
    check_latch_agreement(lane, now, out);
    if (!lane.active.empty()) advance(lane, jobs_.at(lane.active), now, out);
    pump(lane, now, out);
  }
  return out;
}

// ------------------------------------------------------------------------------ effects

void DispatcherCore::log(const std::string& lane, Severity severity, const std::string& line, Effects& out) const {
  out.push_back({lane, Log{line, severity}});
}

void DispatcherCore::record(const std::string& lane, Expected<std::string> record, Effects& out) {
  if (!store_) return;
  if (record) {
    out.push_back({lane, StoreAppend{std::move(record).value()}});
  } else {
    log(lane, Severity::kError, "job store: " + record.error().message, out);
  }
}

}  // namespace crane::dispatch
