#include "dispatcher_metrics.h"

#include <cctype>

#include "crane/dds/convert.h"

namespace crane::services {
namespace {

constexpr std::array<dispatch::JobState, 7> kAllStates = {
    dispatch::JobState::kQueued,    dispatch::JobState::kPlanning, dispatch::JobState::kExecuting,
    dispatch::JobState::kSucceeded, dispatch::JobState::kFailed,   dispatch::JobState::kRejected,
    dispatch::JobState::kCancelled};

std::size_t index_of(dispatch::JobState state) { return static_cast<std::size_t>(state); }

/// "succeeded" for kSucceeded: the state's name in lower case.
std::string label_of(dispatch::JobState state) {
  std::string name = dispatch::to_string(state);
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name;
}

}  // namespace

DispatcherMetrics& DispatcherMetrics::instance(const config::PlantConfig& plant) {
  static DispatcherMetrics process_metrics(plant);
  return process_metrics;
}

DispatcherMetrics::DispatcherMetrics(const config::PlantConfig& plant, const dds::Metrics& metrics,
                                     WallClock wall_ns)
    : metrics_(metrics),
      wall_ns_(wall_ns != nullptr ? wall_ns : &dds::wall_ns),
      jobs_active_(metrics.gauge("crane_jobs_active", "Cranes with a job planning or executing.")) {
  static_assert(kAllStates.size() == kStates);
  for (const auto& crane : plant.cranes) add_lane(crane.id);
}

void DispatcherMetrics::observe(const dispatch::Effect& effect) {
  const auto* publish = std::get_if<dispatch::PublishStatus>(&effect.action);
  if (publish == nullptr) return;
  const dispatch::JobStatus& status = publish->status;
  auto seen = jobs_.find(status.job_id);
  if (seen != jobs_.end()) {
    // The same state again (a queue position, progress, a repeated request), or after the end.
    if (seen->second == status.state || dispatch::is_final(seen->second)) return;
  } else if (dispatch::is_final(status.state) &&
             static_cast<double>(wall_ns_() - status.finished_ns) > kFreshFinalS * 1e9) {
    jobs_.emplace(status.job_id, status.state);  // history: remembered, not counted
    remember_final(status.job_id);
    return;
  }

  Lane& counted = lane_of(effect.lane);
  if (seen != jobs_.end() && seen->second == dispatch::JobState::kQueued) --counted.queued;
  if (status.state == dispatch::JobState::kQueued) ++counted.queued;
  counted.queue_length.set(counted.queued);
  counted.jobs[index_of(status.state)].inc();

  jobs_[status.job_id] = status.state;
  if (dispatch::is_final(status.state)) remember_final(status.job_id);
}

void DispatcherMetrics::heartbeat(const dispatch::HeartbeatInfo& info) { jobs_active_.set(info.jobs_active); }

DispatcherMetrics::Lane& DispatcherMetrics::lane_of(const std::string& lane) {
  // Only the plant's cranes and "" are labels: never a crane id an MES made up.
  auto it = lanes_.find(lane);
  if (it == lanes_.end()) it = lanes_.find("");
  return it != lanes_.end() ? it->second : add_lane("");
}

DispatcherMetrics::Lane& DispatcherMetrics::add_lane(const std::string& crane_id) {
  Lane& made = lanes_[crane_id];
  for (dispatch::JobState state : kAllStates) {
    made.jobs[index_of(state)] = metrics_.counter("crane_jobs_total", "Jobs that reached each state.",
                                                  {{"crane", crane_id}, {"state", label_of(state)}});
  }
  made.queue_length =
      metrics_.gauge("crane_queue_length", "Jobs waiting in the crane's queue.", {{"crane", crane_id}});
  return made;
}

void DispatcherMetrics::remember_final(const std::string& job_id) {
  finals_.push_back(job_id);
  if (finals_.size() > kRecentFinalJobs) {
    jobs_.erase(finals_.front());
    finals_.pop_front();
  }
}

}  // namespace crane::services
