#pragma once
// The dispatcher's Prometheus metrics (dds::metrics(): no-ops without --metrics), kept out of the
// node: DispatcherNode::apply hands every effect it applies to observe(), DispatcherNode::tick
// the 10 Hz heartbeat content to heartbeat().
//
//   crane_jobs_total{crane,state}  counter: jobs that reached each state (queued, planning,
//                                  executing, succeeded, failed, rejected, cancelled), counted
//                                  when a published status shows a job in another state than the
//                                  one last published for it
//   crane_queue_length{crane}      gauge: jobs waiting in the crane's queue (newest status queued)
//   crane_jobs_active              gauge: cranes with a job planning or executing (the
//                                  heartbeat's jobs_active)
//
// crane is the effect's lane: the plant crane's id, "" (no label) for a job that names no crane
// of the plant (also for any lane that is not a plant crane's: labels stay few). The plant's cranes have
// their series from the start, at zero.
//
// State: the newest published state of each live job (the core bounds those by its queue limit),
// and of the last kRecentFinalJobs final ones, so that a final status published again (a
// repeated request gets its job's status back) is not counted twice. A final status of a job
// not seen live counts only when it is fresh (finished at most kFreshFinalS ago): the final
// statuses a restarted dispatcher re-publishes from its records are history, not new jobs.

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <unordered_map>

#include "crane/config/plant_config.h"
#include "crane/dispatch/effects.h"
#include "crane/dds/metrics.h"

namespace crane::services {

class DispatcherMetrics {
 public:
  static constexpr std::size_t kRecentFinalJobs = 1024;
  static constexpr double kFreshFinalS = 10.0;
  using WallClock = std::int64_t (*)();  ///< UNIX-epoch nanoseconds

  /// The process's one instance (one dispatcher per process), made on first use with `plant`'s
  /// cranes; after service_main has started the metrics server.
  static DispatcherMetrics& instance(const config::PlantConfig& plant);

  /// Registers the metrics in `metrics` (default: the process's); `wall_ns` judges freshness.
  explicit DispatcherMetrics(const config::PlantConfig& plant, const dds::Metrics& metrics = dds::metrics(),
                             WallClock wall_ns = nullptr);

  /// Counts a PublishStatus effect (others are ignored).
  void observe(const dispatch::Effect& effect);
  /// crane_jobs_active from the heartbeat content.
  void heartbeat(const dispatch::HeartbeatInfo& info);

 private:
  static constexpr std::size_t kStates = 7;  // dispatch::JobState kQueued .. kCancelled
  struct Lane {
    std::array<dds::Counter, kStates> jobs;  // by dispatch::JobState
    dds::Gauge queue_length;
    int queued = 0;
  };
  Lane& lane_of(const std::string& lane);  ///< a plant crane's, or the "" lane for any other
  Lane& add_lane(const std::string& crane_id);
  void remember_final(const std::string& job_id);

  const dds::Metrics& metrics_;
  WallClock wall_ns_;
  std::map<std::string, Lane> lanes_;  // crane id (lane) ->
  dds::Gauge jobs_active_;
  std::unordered_map<std::string, dispatch::JobState> jobs_;  // job id -> newest state published
  std::deque<std::string> finals_;                            // final jobs in jobs_, oldest first
};

}  // namespace crane::services
