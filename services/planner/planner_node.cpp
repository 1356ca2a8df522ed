#include "planner_node.h"

#include <asio/post.hpp>
#include <unistd.h>

#include <chrono>
#include <iostream>

#include "crane/plan/planner.h"
#include "crane_dds/convert.h"

namespace crane::services {

Expected<std::unique_ptr<dds::Node>> PlannerNode::create(asio::io_context& io,
                                                         const config::PlantConfig& config) {
  auto participant = dds::Participant::create(config, "crane-planner");
  if (!participant) return participant.error();
  std::cerr << "crane-planner: " << (*participant)->describe() << "\n";
  return std::unique_ptr<dds::Node>(new PlannerNode(io, config, std::move(participant).value()));
}

PlannerNode::PlannerNode(asio::io_context& io, const config::PlantConfig& config,
                         std::unique_ptr<dds::Participant> participant)
    : io_(io), config_(config), participant_(std::move(participant)) {
  // Liveliness: the dispatcher notices within dds::kComponentLivelinessS that the planner is gone.
  plans_ = std::make_unique<dds::Writer<crane_dds::PlanPubSubType>>(
      *participant_, dds::kPlanTopic, dds::EndpointTiming{0.0, dds::kComponentLivelinessS});
  requests_ = std::make_unique<dds::Reader<crane_dds::PlanRequestPubSubType>>(
      *participant_, dds::kPlanRequestTopic,
      [this](const crane_dds::PlanRequest& r) { asio::post(io_, [this, r] { on_request(r); }); });
  heartbeat_ = std::make_unique<dds::Writer<crane_dds::PlannerStatusPubSubType>>(*participant_,
                                                                                 dds::kPlannerStatusTopic);
  const std::string id = dds::process_id();
  heartbeat_thread_ = std::thread([this, id] {
    crane_dds::PlannerStatus beat;
    beat.planner_id(id);
    std::unique_lock lock(heartbeat_mutex_);
    while (!stopping_) {
      beat.stamp_ns(dds::wall_ns());
      beat.beat(beat.beat() + 1);
      beat.job_id(planning_job_);
      heartbeat_->write(beat);
      heartbeat_stop_.wait_for(lock, std::chrono::milliseconds(200));
    }
  });
}

PlannerNode::~PlannerNode() {
  {
    std::lock_guard lock(heartbeat_mutex_);
    stopping_ = true;
  }
  heartbeat_stop_.notify_all();
  heartbeat_thread_.join();
  requests_.reset();
}

crane_dds::Plan PlannerNode::answer(const crane_dds::PlanRequest& request,
                                    const config::PlantConfig& config) {
  const double t0 = dds::mono_s();
  crane_dds::Plan out;
  out.job_id(request.job_id());
  out.crane_id(request.crane_id());
  const plan::Task task = dds::task_of(request);
  out.start_position_m(task.start_m);
  out.target_position_m(task.target_m);
  out.cable_start_m(task.cable_start_m);
  out.cable_travel_m(task.cable_travel_m);
  out.cable_end_m(task.cable_end_m);
  out.max_speed_mps(request.max_speed_mps());
  out.alpha_s_per_rad(request.alpha_s_per_rad());

  const config::CraneConfig* crane = config.find_crane(request.crane_id());
  plan::CraneLimits limits = crane != nullptr ? crane->limits : config.crane.limits;
  limits.trolley_speed_max_mps = request.max_speed_mps();
  plan::PlannerSettings settings = config.planner;
  settings.alpha = request.alpha_s_per_rad();
  const auto result = plan::plan_move(task, limits, settings);
  if (result) {
    dds::fill_plan(out, task, *result, kSamplePeriodS);
  } else {
    out.feasible(false);
    out.reason_code(result.error().code);
    out.reason_text(result.error().message);
  }
  out.planning_time_s(dds::mono_s() - t0);
  return out;
}

void PlannerNode::on_request(const crane_dds::PlanRequest& request) {
  std::cerr << "crane-planner: job '" << request.job_id() << "': planning (attempt " << request.attempt() << ")\n";
  {
    std::lock_guard lock(heartbeat_mutex_);
    planning_job_ = request.job_id();
  }
  crane_dds::Plan plan = answer(request, config_);
  {
    std::lock_guard lock(heartbeat_mutex_);
    planning_job_.clear();
  }
  if (plan.feasible()) {
    std::cerr << "crane-planner: job '" << plan.job_id() << "': tf1 " << plan.tf1_s() << " s, k0 "
              << plan.accel().k() << ", duration " << plan.duration_s() << " s, theta_max "
              << plan.peak_swing_rad() << " rad (" << plan.planning_time_s() * 1e3 << " ms)\n";
  } else {
    std::cerr << "crane-planner: job '" << plan.job_id() << "': " << plan.reason_code() << ": "
              << plan.reason_text() << "\n";
  }
  plans_->write(plan);
}

}  // namespace crane::services
