#pragma once
// Planner node: answers every PlanRequest with crane::plan::plan_move against the plant's crane
// limits (the request's Vmax and α already resolved by the dispatcher). A feasible answer
// carries the optimised parameters and the reference sampled at kSamplePeriodS; an infeasible
// one says why (the core planner's error code and message).
//
// In: crane/plan_request.  Out: crane/plan, crane/planner_status (a 5 Hz heartbeat from its own
// thread, so that it goes on while a plan is computed).  State: none besides the DDS entities.

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "crane/config/plant_config.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane_dds/participant.h"
#include "crane_dds/service.h"

namespace crane::services {

class PlannerNode : public dds::Node {
 public:
  static constexpr double kSamplePeriodS = 0.01;  ///< spacing of Plan.samples (100 Hz)

  static Expected<std::unique_ptr<dds::Node>> create(asio::io_context& io, const config::PlantConfig& config);
  PlannerNode(asio::io_context& io, const config::PlantConfig& config,
              std::unique_ptr<dds::Participant> participant);
  ~PlannerNode() override;

  /// The answer to one request (pure: no DDS involved).
  static crane_dds::Plan answer(const crane_dds::PlanRequest& request, const config::PlantConfig& config);

 private:
  void on_request(const crane_dds::PlanRequest& request);

  asio::io_context& io_;
  config::PlantConfig config_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<crane_dds::PlanPubSubType>> plans_;
  std::unique_ptr<dds::Reader<crane_dds::PlanRequestPubSubType>> requests_;
  std::unique_ptr<dds::Writer<crane_dds::PlannerStatusPubSubType>> heartbeat_;
  std::mutex heartbeat_mutex_;
  std::condition_variable heartbeat_stop_;
  bool stopping_ = false;        // guarded by heartbeat_mutex_
  std::string planning_job_;     // guarded by heartbeat_mutex_
  std::thread heartbeat_thread_;
};

}  // namespace crane::services
