#pragma once
// Planner node: answers every PlanRequest with crane::plan::plan_move against the plant's crane
// limits (the request's Vmax and α already resolved by the dispatcher). A feasible answer
// carries the optimised parameters and the reference sampled at kSamplePeriodS; an infeasible
// one says why (the core planner's error code and message).
//
// In: crane/plan_request.  Out: crane/plan.  State: none besides the DDS entities.

#include <memory>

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
  ~PlannerNode() override { requests_.reset(); }

  /// The answer to one request (pure: no DDS involved).
  static crane_dds::Plan answer(const crane_dds::PlanRequest& request, const config::PlantConfig& config);

 private:
  void on_request(const crane_dds::PlanRequest& request);

  asio::io_context& io_;
  config::PlantConfig config_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<crane_dds::PlanPubSubType>> plans_;
  std::unique_ptr<dds::Reader<crane_dds::PlanRequestPubSubType>> requests_;
};

}  // namespace crane::services
