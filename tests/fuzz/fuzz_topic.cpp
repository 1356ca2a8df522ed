// Fuzzes one DDS topic type (compile with -DCRANE_FUZZ_TOPIC=<IDL type>, e.g. JobRequest) the
// way a service receives it: arbitrary bytes, encapsulation header included, go through the
// deserialiser Fast DDS calls (crane::dds::SafePubSubType over the generated PubSubType, key computed as
// on the receive thread), then crane::dds::validate(), then, for a valid sample, what the adapter
// reading the topic does with it. Nothing may throw, crash, hang or trip a sanitizer, and:
//  - a payload the deserialiser refuses leaves a sample validate() refuses;
//  - a refusal has a known code and a clean message (valid UTF-8, no control characters);
//  - a JobRequest refused with a code other than bad_job_id has an echoable job id;
//  - a valid sample survives serialise + deserialise unchanged and still valid;
//  - PlanRequest: the planner node's answer (PlannerNode::answer) is itself a valid Plan;
//  - Plan: the trajectory a valid feasible plan defines is finite wherever it is evaluated;
//  - ActuatorCommand: a command the simulator accepts keeps the simulated crane finite, and
//    its telemetry valid.

#include <fastdds/rtps/common/SerializedPayload.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>

#include "crane/control/pd_controller.h"
#include "crane/plan/constraints.h"
#include "crane/plan/planner.h"
#include "crane/sim/crane_dynamics.h"
#include "crane/util/text.h"
#include "crane/dds/convert.h"
#include "crane/dds/safe_type.h"
#include "crane/dds/validate.h"
#include "topic_samples.h"
#ifdef CRANE_FUZZ_PLANNER_NODE
#include "planner_node.h"
#endif

#ifndef CRANE_FUZZ_TOPIC
#error "compile with -DCRANE_FUZZ_TOPIC=<IDL type name>, e.g. -DCRANE_FUZZ_TOPIC=JobRequest"
#endif
#define CRANE_FUZZ_CAT2(a, b) a##b
#define CRANE_FUZZ_CAT(a, b) CRANE_FUZZ_CAT2(a, b)

using Sample = crane_dds::CRANE_FUZZ_TOPIC;
using PubSub = crane_dds::CRANE_FUZZ_CAT(CRANE_FUZZ_TOPIC, PubSubType);

namespace {

using namespace crane;

[[noreturn]] void fail(const char* what, const std::string& detail = "") {
  std::fprintf(stderr, "fuzz_topic: %s %s\n", what, text::printable(detail, 1000).c_str());
  std::abort();
}
#define FUZZ_CHECK(condition, detail)           \
  do {                                          \
    if (!(condition)) fail(#condition, detail); \
  } while (0)

bool finite(const plan::TrajectorySample& s) {
  return std::isfinite(s.x_m) && std::isfinite(s.xd_mps) && std::isfinite(s.xdd_mps2) &&
         std::isfinite(s.theta_rad) && std::isfinite(s.thetad_radps) && std::isfinite(s.cable_m) &&
         std::isfinite(s.cabled_mps);
}

const config::PlantConfig& plant() {
  static const config::PlantConfig config = fuzz::plant();
  return config;
}

// ---- what the adapters do with a valid sample (one overload per topic type; each
// fuzzer uses its own) ----

[[maybe_unused]] void exercise(const crane_dds::JobRequest& r) {
  // The dispatcher: echo the ids, resolve the job against the crane and check the task.
  FUZZ_CHECK(crane::dds::echoable_id(r.job_id().to_string()), r.job_id().to_string());
  FUZZ_CHECK(crane::dds::echoable_id(r.crane_id().to_string()), r.crane_id().to_string());
  plan::CraneLimits limits = plant().cranes.front().limits;
  plan::PlannerSettings settings = plant().planner;
  plan::JobOverrides overrides;
  if (r.max_speed_mps() > 0.0) overrides.vmax_mps = r.max_speed_mps();
  if (r.alpha_s_per_rad() > 0.0) overrides.alpha = r.alpha_s_per_rad();
  if (plan::apply_overrides(overrides, limits, settings, true)) return;
  const plan::Task task{0.0, r.target_position_m(), 0.4, r.cable_travel_m(), r.cable_drop_m()};
  (void)plan::validate_task(task, limits);
}

[[maybe_unused]] void exercise(const crane_dds::PlanRequest& r) {
  const plan::Task task = crane::dds::task_of(r);
  (void)plan::validate_task(task, plant().cranes.front().limits);
#ifdef CRANE_FUZZ_PLANNER_NODE
  // The planner node's answer goes back on the bus: its readers must accept it.
  const crane_dds::Plan answer = services::PlannerNode::answer(r, plant());
  const auto error = crane::dds::validate(answer);
  FUZZ_CHECK(!error, error->message);
#endif
}

[[maybe_unused]] void exercise(const crane_dds::Plan& p) {
  // The controller (crane/execute) and the dispatcher (crane/plan) rebuild the trajectory.
  const auto task = crane::dds::task_of(p);
  const auto core = crane::dds::core_plan(p);
  if (!p.feasible()) return;
  const plan::Trajectory trajectory = plan::make_trajectory(task, core);
  const double duration = trajectory.duration_s();
  FUZZ_CHECK(std::isfinite(duration), std::to_string(duration));
  for (int i = 0; i <= 64; ++i) {
    const auto s = trajectory.at(duration * i / 64.0);
    FUZZ_CHECK(finite(s), "trajectory at " + std::to_string(duration * i / 64.0));
  }
  for (const auto& point : p.samples()) {
    FUZZ_CHECK(finite(trajectory.at(point.time_s())), "trajectory at " + std::to_string(point.time_s()));
  }
  (void)plan::check_trajectory(trajectory, plant().cranes.front().limits, plan::CheckSettings{50, 1e-9});
  // A route's legs: each rebuilt from its own ramps, as the controller does.
  for (const auto& leg : p.legs()) {
    const plan::Trajectory t = plan::make_trajectory(crane::dds::task_of(leg, p.along_path()), crane::dds::core_plan(leg));
    FUZZ_CHECK(std::isfinite(t.duration_s()), "leg duration " + std::to_string(t.duration_s()));
    FUZZ_CHECK(finite(t.at(0.5 * t.duration_s())), "leg at its middle");
  }
  // Along a path (a crane with a bridge): the path and its points in the plane.
  if (const auto path = crane::dds::path_of(p)) {
    for (int i = 0; i <= 16; ++i) {
      const auto q = path->map(trajectory.at(duration * i / 16.0));
      FUZZ_CHECK(std::isfinite(q.x_m) && std::isfinite(q.y_m) && std::isfinite(q.theta_x_rad) &&
                     std::isfinite(q.theta_y_rad),
                 "path point at " + std::to_string(duration * i / 16.0));
    }
  }
}

[[maybe_unused]] void exercise(const crane_dds::Telemetry& t) {
  // The controller: a PD force from the measured state.
  control::ControllerSettings settings;
  settings.gains = plant().controller.gains;
  settings.mode = crane::control::ControlMode::kPdFf;
  settings.model = plant().simulator.crane;
  const control::PdController controller(settings);
  plan::TrajectorySample ref;
  ref.x_m = 0.5;
  ref.cable_m = 0.4;
  const double force = controller.update(ref, t.trolley_position_m(), t.trolley_speed_mps());
  FUZZ_CHECK(std::isfinite(force), std::to_string(force));
}

[[maybe_unused]] void exercise(const crane_dds::ActuatorCommand& c) {
  // The simulator node: its own drive range, then 0.1 s (the command timeout) of simulated
  // crane driven by the command, the hoist set-point extrapolated as the node does.
  const auto& crane = plant().cranes.front();
  const auto limits = sim::drive_limits(plant().simulator.crane, crane.limits.cable_min_m,
                                        crane.limits.cable_max_m, crane.limits.hoist_speed_max_mps);
  sim::CraneState park;
  park.x_m = 0.5;
  park.cable_m = 0.4;
  sim::CraneSimulator simulator(plant().simulator.crane, park);
  simulator.set_end_stops(crane.limits.rail_min_m - crane.end_stop_overtravel_m,
                          crane.limits.rail_max_m + crane.end_stop_overtravel_m);
  simulator.set_hoist_range(limits.cable_min_m, limits.cable_max_m);
  const sim::HoistSetpoint hoist{c.hoist_cable_m(), c.hoist_cable_speed_mps(), c.hoist_cable_accel_mps2()};
  const bool accepted = c.brake() || !sim::drive_command_problem(c.trolley_force_n(), hoist, limits);
  if (!accepted) return;
  if (c.brake()) simulator.apply_brake();
  for (int tick = 0; tick < 10; ++tick) {
    const double tau = 0.01 * tick;
    const sim::HoistSetpoint at{hoist.cable_m + hoist.cabled_mps * tau + 0.5 * hoist.cabledd_mps2 * tau * tau,
                                hoist.cabled_mps + hoist.cabledd_mps2 * tau, hoist.cabledd_mps2};
    simulator.advance(c.brake() ? 0.0 : c.trolley_force_n(), at, 0.01, plant().simulator.step_s);
  }
  const auto& s = simulator.state();
  crane_dds::Telemetry t;
  t.crane_id(crane.id);
  t.sample_number(1);
  t.stamp_ns(crane::dds::wall_ns());
  t.time_s(simulator.time_s());
  t.trolley_position_m(s.x_m);
  t.trolley_speed_mps(s.xd_mps);
  t.cable_length_m(s.cable_m);
  t.cable_speed_mps(s.cabled_mps);
  t.swing_rad(std::remainder(s.theta_rad, 2.0 * std::numbers::pi));
  t.swing_rate_radps(s.thetad_radps);
  t.applied_force_n(c.brake() || simulator.end_stop() * c.trolley_force_n() > 0.0 ? 0.0
                                                                                  : c.trolley_force_n());
  t.end_stop(simulator.end_stop());
  const auto error = crane::dds::validate(t);
  FUZZ_CHECK(!error, error->message);
}

[[maybe_unused]] void exercise(const crane_dds::JobStatus& s) {
  (void)crane::dds::to_string(s.state());
  (void)crane::dds::is_final(s.state());
}
[[maybe_unused]] void exercise(const crane_dds::ControllerStatus& s) {
  (void)crane::dds::to_string(s.state());
}
[[maybe_unused]] void exercise(const crane_dds::StopCommand&) {}
[[maybe_unused]] void exercise(const crane_dds::LoadHandling&) {}
[[maybe_unused]] void exercise(const crane_dds::ResetCommand& r) { (void)crane::dds::who_asked(r); }
[[maybe_unused]] void exercise(const crane_dds::PlannerStatus&) {}
[[maybe_unused]] void exercise(const crane_dds::DispatcherStatus&) {}

// ---- what the adapters do with an invalid one ----

template <typename T>
[[maybe_unused]] void exercise_invalid(const T&, const Error&) {}

[[maybe_unused]] void exercise_invalid(const crane_dds::JobRequest& r, const Error& error) {
  // The dispatcher answers a refused request only when it can echo its job id (code other than
  // bad_job_id); it then names the crane only when that passed too.
  if (error.code != "bad_job_id") FUZZ_CHECK(crane::dds::echoable_id(r.job_id().to_string()), error.message);
  if (error.code == "bad_field") FUZZ_CHECK(crane::dds::echoable_id(r.crane_id().to_string()), error.message);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > (1u << 20)) return 0;  // larger than any DDS sample this system reads
  static crane::dds::SafePubSubType<PubSub> type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(
      static_cast<std::uint32_t>(std::max<std::size_t>(size, 1)));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);

  Sample sample;
  const bool deserialized = type.deserialize(&payload, &sample);
  if (type.m_isGetKeyDefined) {  // what Fast DDS does with a sample sent without a key hash
    eprosima::fastrtps::rtps::InstanceHandle_t handle;
    type.getKey(&sample, &handle, false);
    type.getKey(&sample, &handle, true);
  }
  const auto error = crane::dds::validate(sample);
  if (error) {
    FUZZ_CHECK(error->code == "bad_job_id" || error->code == "bad_crane_id" || error->code == "bad_field",
               error->code);
    FUZZ_CHECK(text::is_clean_text(error->message, crane::dds::bounds::kTextBytes, false), error->message);
    exercise_invalid(sample, *error);
    return 0;
  }
  FUZZ_CHECK(deserialized, "a refused payload left a valid sample");

  // Serialise + deserialise: the same sample, still valid.
  Sample copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t again(type.getSerializedSizeProvider(&copy)());
  FUZZ_CHECK(type.serialize(&copy, &again), "serialize");
  Sample back;
  FUZZ_CHECK(type.deserialize(&again, &back), "deserialize after serialize");
  FUZZ_CHECK(back == sample, "round trip changed the sample");
  exercise(sample);
  return 0;
}
