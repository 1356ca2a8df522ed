#pragma once
// Planner node: answers every PlanRequest with crane::plan::plan_move against the plant's crane
// limits (the request's Vmax and α already resolved by the dispatcher). A feasible answer
// carries the optimised parameters and the reference sampled at kSamplePeriodS; an infeasible
// one says why (the core planner's error code and message, cut to the IDL bounds).
// The request has passed dds::validate(); answer() also refuses, as infeasible answers, a crane
// the plant does not have ("unknown_crane"), a Vmax above the crane's limit or an α above
// planner.alpha_max ("bad_speed_limit", "bad_alpha", plan::apply_overrides), and a plan that
// would itself fail dds::validate() ("infeasible"), so every answer is one its readers accept.
// A travel below plan::kMinTravelM is planned as hoist-only, from and to the start position.
// on_request() never throws: std::bad_alloc in the planner becomes the answer "planner_error".
//
// Requests wait in a plan::FairQueue (cranes in turn; a newer attempt of a queued job replaces
// it; at most kMaxQueued, a request beyond that is dropped and logged, and the dispatcher asks
// again) and are answered by planner.workers threads at once (0: one per core), so a slow plan
// holds up another crane's plan by at most one plan time.
//
// In: crane/plan_request.  Out: crane/plan, crane/planner_status (a 5 Hz heartbeat from its own
// thread, so that it goes on while plans are computed; its job_id is the oldest job being
// planned).  State: the queue of requests and the job each worker plans.
// Metrics (with --metrics): crane_plan_duration_seconds (histogram of the time to answer a
// request), crane_plans_total{result="feasible"|"infeasible"|"error"} (error: the planner failed,
// e.g. ran out of memory; infeasible: no plan within the limits, or a request it refuses).

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "crane/plan/fair_queue.h"

#include "crane/config/plant_config.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane/dds/metrics.h"
#include "crane/dds/participant.h"
#include "crane/dds/service.h"

namespace crane::services {

class PlannerNode : public dds::Node {
 public:
  static constexpr double kSamplePeriodS = 0.01;  ///< spacing of Plan.samples (100 Hz)
  /// Most requests waiting for a worker (a bus flooded with requests cannot exhaust memory).
  static constexpr std::size_t kMaxQueued = 1024;

  static Expected<std::unique_ptr<dds::Node>> create(asio::io_context& io, const config::PlantConfig& config);
  PlannerNode(asio::io_context& io, const config::PlantConfig& config,
              std::unique_ptr<dds::Participant> participant);
  ~PlannerNode() override;

  /// The answer to one request (pure: no DDS involved).
  static crane_dds::Plan answer(const crane_dds::PlanRequest& request, const config::PlantConfig& config);

 private:
  /// A request off the bus (DDS thread): queued for the workers.
  void enqueue(const crane_dds::PlanRequest& request);
  void work(std::size_t worker);
  /// Plans and answers one request (on worker `worker`).
  void on_request(const crane_dds::PlanRequest& request, std::size_t worker);

  config::PlantConfig config_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<crane_dds::PlanPubSubType>> plans_;
  std::unique_ptr<dds::Reader<crane_dds::PlanRequestPubSubType>> requests_;
  std::unique_ptr<dds::Writer<crane_dds::PlannerStatusPubSubType>> heartbeat_;
  std::mutex heartbeat_mutex_;
  std::condition_variable heartbeat_stop_;
  bool stopping_ = false;                  // guarded by heartbeat_mutex_
  std::vector<std::string> planning_;      // per worker: its job, "" idle; guarded by heartbeat_mutex_
  std::vector<double> planning_since_s_;   // per worker: when it began; guarded by heartbeat_mutex_
  std::thread heartbeat_thread_;
  std::mutex queue_mutex_;
  std::condition_variable queue_changed_;
  plan::FairQueue<crane_dds::PlanRequest> queue_;  // guarded by queue_mutex_
  bool workers_stopping_ = false;                  // guarded by queue_mutex_
  std::uint64_t dropped_ = 0;                      // requests beyond kMaxQueued; guarded by queue_mutex_
  std::vector<std::thread> workers_;
  dds::Histogram plan_duration_;
  dds::Counter plans_feasible_, plans_infeasible_, plans_error_;
};

}  // namespace crane::services
