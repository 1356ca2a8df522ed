#include "planner_node.h"
#include "crane/dds/log_line.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <optional>

#include "crane/plan/planner.h"
#include "crane/util/text.h"
#include "crane/dds/convert.h"
#include "crane/dds/validate.h"

namespace crane::services {
namespace {

dds::Counter plans_total(const std::string& result) {
  return dds::metrics().counter("crane_plans_total", "Plan requests answered, by result.",
                                {{"result", result}});
}

}  // namespace

Expected<std::unique_ptr<dds::Node>> PlannerNode::create(asio::io_context& io,
                                                         const config::PlantConfig& config) {
  auto participant = dds::Participant::create(config, "crane-planner", "planner");
  if (!participant) return participant.error();
  dds::LogLine() << (*participant)->describe();
  return std::unique_ptr<dds::Node>(new PlannerNode(io, config, std::move(participant).value()));
}

PlannerNode::PlannerNode(asio::io_context&, const config::PlantConfig& config,
                         std::unique_ptr<dds::Participant> participant)
    : config_(config),
      participant_(std::move(participant)),
      plan_duration_(dds::metrics().histogram("crane_plan_duration_seconds", "Time to answer a plan request.",
                                              {0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30})),
      plans_feasible_(plans_total("feasible")),
      plans_infeasible_(plans_total("infeasible")),
      plans_error_(plans_total("error")) {
  // Liveliness: the dispatcher notices within dds::kComponentLivelinessS that the planner is gone.
  plans_ = std::make_unique<dds::Writer<crane_dds::PlanPubSubType>>(
      *participant_, dds::kPlanTopic, dds::EndpointTiming{0.0, dds::kComponentLivelinessS});
  const std::size_t workers =
      config.planner.workers > 0 ? static_cast<std::size_t>(config.planner.workers)
                                 : std::max(1u, std::thread::hardware_concurrency());
  planning_.assign(workers, "");
  planning_since_s_.assign(workers, 0.0);
  for (std::size_t i = 0; i < workers; ++i) workers_.emplace_back([this, i] { work(i); });
  dds::LogLine() << workers << (workers == 1 ? " worker" : " workers") << " (planner.workers "
                 << config.planner.workers << ")";
  requests_ = std::make_unique<dds::Reader<crane_dds::PlanRequestPubSubType>>(
      *participant_, dds::kPlanRequestTopic, [this](const crane_dds::PlanRequest& r) { enqueue(r); });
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
      // The job planned longest (a heartbeat names one job).
      std::size_t oldest = 0;
      for (std::size_t i = 0; i < planning_.size(); ++i) {
        if (!planning_[i].empty() && (planning_[oldest].empty() || planning_since_s_[i] < planning_since_s_[oldest])) {
          oldest = i;
        }
      }
      beat.job_id(planning_[oldest]);
      heartbeat_->write(beat);
      plans_->retire_acknowledged();  // the plans delivered (dds::Writer::write_once)
      heartbeat_stop_.wait_for(lock, std::chrono::milliseconds(200));
    }
  });
}

PlannerNode::~PlannerNode() {
  requests_.reset();  // no more requests; then the workers finish the plan they compute
  {
    std::lock_guard lock(queue_mutex_);
    workers_stopping_ = true;
  }
  queue_changed_.notify_all();
  for (auto& w : workers_) w.join();
  {
    std::lock_guard lock(heartbeat_mutex_);
    stopping_ = true;
  }
  heartbeat_stop_.notify_all();
  heartbeat_thread_.join();
}

void PlannerNode::enqueue(const crane_dds::PlanRequest& request) {
  std::uint64_t dropped = 0;
  {
    std::lock_guard lock(queue_mutex_);
    if (queue_.size() < kMaxQueued) {
      queue_.push(request.crane_id().to_string(), request.job_id().to_string(), request);
    } else {
      dropped = ++dropped_;
    }
  }
  if (dropped == 0) {
    queue_changed_.notify_one();
  } else if (dds::worth_logging(dropped)) {
    dds::LogLine(dds::Level::kWarn).crane(request.crane_id().to_string()).job(request.job_id().to_string())
        << "plan request for job '" << request.job_id().to_string() << "' dropped: " << kMaxQueued
        << " requests wait already (" << dropped << " dropped so far; the dispatcher asks again)";
  }
}

void PlannerNode::work(std::size_t worker) {
  while (true) {
    std::optional<crane_dds::PlanRequest> request;
    {
      std::unique_lock lock(queue_mutex_);
      // Woken by every request and by the destructor (bounded all the same: it looks again).
      queue_changed_.wait_for(lock, std::chrono::seconds(1), [&] { return workers_stopping_ || !queue_.empty(); });
      if (workers_stopping_) return;
      request = queue_.pop();
    }
    if (request) on_request(*request, worker);
  }
}

namespace {

/// Makes `out` the infeasible answer `error` (the code and text cut to their IDL bounds).
void refuse(crane_dds::Plan& out, const Error& error) {
  out.feasible(false);
  out.reason_code(text::fit(text::printable(error.code, dds::bounds::kIdBytes), dds::bounds::kIdBytes));
  out.reason_text(
      text::fit(text::printable(error.message, dds::bounds::kTextBytes), dds::bounds::kTextBytes));
}

/// The answer for a crane with a bridge: the move in the plane along its straight path.
void plan_in_plane(crane_dds::Plan& out, const crane_dds::PlanRequest& request, const config::CraneConfig& crane,
                   const plan::CraneLimits& limits, const plan::PlannerSettings& settings) {
  plan::RunwayLimits runway = crane.bridge->runway;
  if (request.bridge_speed_max_mps() > runway.bridge_speed_max_mps) {
    refuse(out, Error{"bad_speed_limit", "bridge speed limit " + text::number(request.bridge_speed_max_mps()) +
                                             " m/s is above the plant's " +
                                             text::number(runway.bridge_speed_max_mps) + " m/s"});
    return;
  }
  runway.bridge_speed_max_mps = request.bridge_speed_max_mps();
  plan::PlanarTask task = dds::planar_task_of(request);
  task.pendulum_offset_m = request.pendulum_offset_m();
  out.start_bridge_position_m(task.start_y_m);
  out.target_bridge_position_m(task.target_y_m);
  out.bridge_speed_max_mps(runway.bridge_speed_max_mps);
  out.along_path(true);
  if (const auto result = plan::plan_path(task, limits, runway, settings)) {
    dds::fill_path_plan(out, *result, task, runway.bridge_speed_max_mps, PlannerNode::kSamplePeriodS);
  } else {
    refuse(out, result.error());
  }
}

/// The answer on a plant with a floor (blocked regions), or for a request that leaves the travel
/// cable to the planner (a transport order's move): a route over and around the regions.
void plan_over_floor(crane_dds::Plan& out, const crane_dds::PlanRequest& request, const config::CraneConfig& crane,
                     const plan::CraneLimits& limits, const plan::PlannerSettings& settings,
                     const config::PlantConfig& config) {
  std::optional<plan::RunwayLimits> runway;
  if (crane.bridge) {
    runway = crane.bridge->runway;
    if (request.bridge_speed_max_mps() > runway->bridge_speed_max_mps) {
      refuse(out, Error{"bad_speed_limit", "bridge speed limit " + text::number(request.bridge_speed_max_mps()) +
                                               " m/s is above the plant's " +
                                               text::number(runway->bridge_speed_max_mps) + " m/s"});
      return;
    }
    runway->bridge_speed_max_mps = request.bridge_speed_max_mps();
  }
  plan::RouteTask task;
  task.start_x_m = request.start_position_m();
  task.start_y_m = request.start_bridge_position_m();
  task.start_cable_m = request.cable_start_m();
  task.target_x_m = request.target_position_m();
  task.target_y_m = request.target_bridge_position_m();
  task.target_cable_m = request.cable_end_m();
  task.travel_cable_m = request.cable_travel_m();
  task.load_height_m = request.load_height_m();
  task.pendulum_offset_m = request.pendulum_offset_m();
  if (const auto route = plan::plan_route(task, config::floor_of(config, crane), limits, runway, settings, config.route)) {
    dds::fill_route_plan(out, *route, runway ? runway->bridge_speed_max_mps : 0.0, PlannerNode::kSamplePeriodS);
  } else {
    refuse(out, route.error());
  }
}

}  // namespace

crane_dds::Plan PlannerNode::answer(const crane_dds::PlanRequest& request,
                                    const config::PlantConfig& config) {
  const double t0 = dds::mono_s();
  crane_dds::Plan out;
  out.job_id(request.job_id().to_string());  // validated: at most 63 bytes, clean
  out.crane_id(request.crane_id().to_string());
  plan::Task task = dds::task_of(request);
  // The swing is designed for the pendulum the dispatcher names: the model's with a load, the
  // hook's alone on an order's empty travel.
  task.pendulum_offset_m = request.pendulum_offset_m();
  // Travel below a nanometre is no travel (plan::Task::travels): the plan is hoist-only, and its
  // target is stated as the start position.
  if (!task.travels()) task.target_m = task.start_m;
  out.start_position_m(task.start_m);
  out.target_position_m(task.target_m);
  out.cable_start_m(task.cable_start_m);
  out.cable_travel_m(task.cable_travel_m);
  out.cable_end_m(task.cable_end_m);
  out.max_speed_mps(request.max_speed_mps());
  out.alpha_s_per_rad(request.alpha_s_per_rad());
  out.payload_mass_kg(request.payload_mass_kg());
  out.load_height_m(request.load_height_m());
  out.pendulum_offset_m(request.pendulum_offset_m());

  // The request comes off the bus: its numbers passed dds::validate() (finite, plausible), but
  // only this plant's crane limits say whether they are this crane's. The dispatcher resolved Vmax
  // and alpha against the same plant file, so a request beyond them is not the dispatcher's.
  const config::CraneConfig* crane = config.find_crane(request.crane_id().to_string());
  if (crane == nullptr) {
    refuse(out, Error{"unknown_crane",
                      "the planner's plant has no crane '" + request.crane_id().to_string() + "'"});
  } else {
    plan::CraneLimits limits = crane->limits;
    plan::PlannerSettings settings = config.planner;
    settings.max_duration_s = config.dispatcher.max_move_s;  // no plan the dispatcher would refuse
    plan::JobOverrides overrides;
    overrides.vmax_mps = request.max_speed_mps();
    overrides.alpha = request.alpha_s_per_rad();
    const bool bridge_move = request.bridge_speed_max_mps() > 0.0;
    if (auto error = plan::apply_overrides(overrides, limits, settings, true)) {
      refuse(out, *error);
    } else if (bridge_move != crane->bridge.has_value()) {
      refuse(out, Error{"no_bridge", bridge_move ? "a move of the bridge for crane '" + crane->id +
                                                       "', which has no bridge in the planner's plant"
                                                 : "no bridge speed limit for crane '" + crane->id +
                                                       "', which has a bridge in the planner's plant"});
    } else if (request.cable_travel_m() == 0.0 || !config::floor_of(config, *crane).empty()) {
      plan_over_floor(out, request, *crane, limits, settings, config);
    } else if (bridge_move) {
      plan_in_plane(out, request, *crane, limits, settings);
    } else if (const auto result = plan::plan_move(task, limits, settings)) {
      dds::fill_plan(out, task, *result, kSamplePeriodS);
    } else {
      refuse(out, result.error());
    }
  }
  out.planning_time_s(dds::mono_s() - t0);
  // Never publish what every reader would drop: a plan beyond the bus's plausibility bounds
  // (a move of more than a day, a swing rate a cable of micrometres needs) is refused here.
  if (out.feasible()) {
    if (auto error = dds::validate(out)) {
      out.samples().clear();
      refuse(out, Error{"infeasible", "the plan is outside the interface's bounds: " + error->message});
    }
  }
  return out;
}

void PlannerNode::on_request(const crane_dds::PlanRequest& request, std::size_t worker) {
  dds::LogLine().crane(request.crane_id().to_string()).job(request.job_id().to_string())
      << "job '" << request.job_id().to_string() << "': planning (attempt " << request.attempt() << ")";
  {
    std::lock_guard lock(heartbeat_mutex_);
    planning_[worker] = request.job_id().to_string();
    planning_since_s_[worker] = dds::mono_s();
  }
  crane_dds::Plan plan;
  const double started_s = dds::mono_s();
  bool failed = false;
  try {
    plan = answer(request, config_);
  } catch (const std::bad_alloc&) {
    // The only exception the planner core can raise (its searches and the sampled reference
    // allocate). The request is answered, not lost, and the planner lives on; the answer is
    // built without allocating (fixed strings).
    failed = true;
    plan = crane_dds::Plan();
    plan.job_id(request.job_id());
    plan.crane_id(request.crane_id());
    plan.start_position_m(request.start_position_m());
    plan.target_position_m(request.target_position_m());
    plan.cable_start_m(request.cable_start_m());
    plan.cable_travel_m(request.cable_travel_m());
    plan.cable_end_m(request.cable_end_m());
    plan.max_speed_mps(request.max_speed_mps());
    plan.alpha_s_per_rad(request.alpha_s_per_rad());
    plan.payload_mass_kg(request.payload_mass_kg());
    plan.feasible(false);
    plan.reason_code("planner_error");
    plan.reason_text("the planner ran out of memory");
  }
  plan_duration_.observe(dds::mono_s() - started_s);
  (failed ? plans_error_ : plan.feasible() ? plans_feasible_ : plans_infeasible_).inc();
  {
    std::lock_guard lock(heartbeat_mutex_);
    planning_[worker].clear();
  }
  if (plan.feasible()) {
    dds::LogLine().crane(plan.crane_id().to_string()).job(plan.job_id().to_string())
        << "job '" << plan.job_id().to_string() << "': tf1 " << plan.tf1_s() << " s, k0 " << plan.accel().k()
        << ", duration " << plan.duration_s() << " s, theta_max " << plan.peak_swing_rad() << " rad ("
        << plan.planning_time_s() * 1e3 << " ms)";
  } else {
    dds::LogLine(dds::Level::kWarn).crane(plan.crane_id().to_string()).job(plan.job_id().to_string())
        << "job '" << plan.job_id().to_string() << "': " << plan.reason_code().to_string() << ": "
        << plan.reason_text().to_string();
  }
  plans_->write_once(plan);  // one job id: freed once delivered (see dds::Writer::write_once)
}

}  // namespace crane::services
