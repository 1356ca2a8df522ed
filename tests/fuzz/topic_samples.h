#pragma once
// The plant the topic fuzzers run against and valid samples of every topic (the seed corpora
// fuzz_topic_seeds writes). Shared by fuzz_topic.cpp and topic_seeds.cpp.

#include <string>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/plan/planner.h"
#include "crane/dds/convert.h"
#include "crane_dds/crane.h"

namespace crane::fuzz {

/// Two cranes: the lab crane (rail [0, 1] m, cable [0.2, 0.8] m, Vmax 0.3 m/s) and a crane with
/// no rail or cable limits and a Vmax of 1000 m/s, so that hostile-but-valid requests reach the
/// planner unhindered by the crane's own limits; and the lab crane on a bridge (runway [0, 1.5] m,
/// 0.2 m/s), whose plans are along a path in the plane. The PSO is kept small so each input runs
/// fast.
inline config::PlantConfig plant() {
  static const char* const kYaml = R"(
cranes:
  - id: lab-crane
    rail_min_m: 0.0
    rail_max_m: 1.0
    cable_min_m: 0.2
    cable_max_m: 0.8
    trolley_speed_max_mps: 0.3
    hoist_speed_max_mps: 0.3
    swing_limit_rad: 0.2
    park_cable_m: 0.4
  - id: open-crane
    trolley_speed_max_mps: 1000
    hoist_speed_max_mps: 1000
    park_cable_m: 0.4
  - id: bridge-crane
    rail_min_m: 0.0
    rail_max_m: 1.0
    cable_min_m: 0.2
    cable_max_m: 0.8
    trolley_speed_max_mps: 0.3
    hoist_speed_max_mps: 0.3
    swing_limit_rad: 0.2
    park_cable_m: 0.4
    bridge: {runway_min_m: 0.0, runway_max_m: 1.5, speed_max_mps: 0.2, mass_kg: 20.0}
)";
  auto config = config::parse_plant_config(kYaml, "fuzz-plant.yaml");
  if (!config.ok()) return config::default_config();
  auto c = config.value();
  c.planner.pso.swarm_size = 6;
  c.planner.pso.iterations = 5;
  c.planner.pso.max_redraws = 10;
  return c;
}

inline crane_dds::JobRequest job_request(const std::string& id, double target_m) {
  crane_dds::JobRequest r;
  r.job_id(id);
  r.crane_id("lab-crane");
  r.target_position_m(target_m);
  r.cable_travel_m(0.4);
  r.cable_drop_m(0.5);
  r.max_speed_mps(0.2);
  r.alpha_s_per_rad(5.0);
  r.priority(3);
  r.submitter("mes");
  return r;
}

inline crane_dds::PlanRequest plan_request(const std::string& crane, double start_m, double target_m,
                                           double cable_start_m, double cable_travel_m, double cable_end_m) {
  crane_dds::PlanRequest r;
  r.job_id("job-" + crane);
  r.crane_id(crane);
  r.start_position_m(start_m);
  r.target_position_m(target_m);
  r.cable_start_m(cable_start_m);
  r.cable_travel_m(cable_travel_m);
  r.cable_end_m(cable_end_m);
  r.max_speed_mps(0.3);
  r.alpha_s_per_rad(5.0);
  r.attempt(1);
  r.payload_mass_kg(1.025);
  return r;
}

/// A plan request of the crane with a bridge, from (x0, y0) to (x1, y1).
inline crane_dds::PlanRequest bridge_plan_request(double x0, double y0, double x1, double y1) {
  crane_dds::PlanRequest r = plan_request("bridge-crane", x0, x1, 0.4, 0.4, 0.4);
  r.start_bridge_position_m(y0);
  r.target_bridge_position_m(y1);
  r.bridge_speed_max_mps(0.2);
  return r;
}

/// A feasible plan of the crane with a bridge along the path (0.1, 0.1) -> (x1, y1).
inline crane_dds::Plan bridge_plan(double x1, double y1) {
  const auto c = plant();
  const auto* crane = c.find_crane("bridge-crane");
  plan::PlanarTask task{0.1, 0.1, x1, y1, 0.4, 0.4, 0.4, 0.0};
  crane_dds::Plan out;
  out.job_id("job-2");
  out.crane_id("bridge-crane");
  out.max_speed_mps(0.3);
  out.alpha_s_per_rad(5.0);
  out.payload_mass_kg(1.025);
  const auto planned = plan::plan_path(task, crane->limits, crane->bridge->runway, c.planner);
  if (planned.ok()) dds::fill_path_plan(out, planned.value(), task, 0.2, 0.01);
  return out;
}

/// A feasible plan of the lab crane, as the planner node would send it.
inline crane_dds::Plan plan(double target_m, double cable_end_m) {
  const auto c = plant();
  plan::Task task{0.0, target_m, 0.4, 0.4, cable_end_m};
  crane_dds::Plan out;
  out.job_id("job-1");
  out.crane_id("lab-crane");
  out.max_speed_mps(0.3);
  out.alpha_s_per_rad(5.0);
  out.payload_mass_kg(1.025);
  const auto planned = plan::plan_move(task, c.cranes.front().limits, c.planner);
  if (planned.ok()) {
    dds::fill_plan(out, task, planned.value(), 0.01);
  } else {
    out.feasible(false);
    out.reason_code(planned.error().code);
  }
  return out;
}

inline crane_dds::Telemetry telemetry(double x_m, int end_stop) {
  crane_dds::Telemetry t;
  t.crane_id("lab-crane");
  t.sample_number(42);
  t.stamp_ns(dds::wall_ns());
  t.time_s(3.5);
  t.trolley_position_m(x_m);
  t.trolley_speed_mps(0.1);
  t.cable_length_m(0.4);
  t.swing_rad(0.01);
  t.applied_force_n(5.0);
  t.braked(end_stop != 0);
  t.end_stop(end_stop);
  return t;
}

inline crane_dds::Telemetry bridge_telemetry(double y_m, int end_stop_y) {
  crane_dds::Telemetry t = telemetry(0.4, 0);
  t.crane_id("bridge-crane");
  t.bridge_position_m(y_m);
  t.bridge_speed_mps(0.1);
  t.swing_y_rad(-0.01);
  t.swing_y_rate_radps(0.02);
  t.bridge_force_n(12.0);
  t.bridge_end_stop(end_stop_y);
  return t;
}

inline crane_dds::ActuatorCommand actuator_command(double force_n, bool brake) {
  crane_dds::ActuatorCommand c;
  c.crane_id("lab-crane");
  c.command_number(9);
  c.stamp_ns(dds::wall_ns());
  c.trolley_force_n(force_n);
  c.hoist_cable_m(0.4);
  c.hoist_cable_speed_mps(0.05);
  c.hoist_cable_accel_mps2(0.1);
  c.brake(brake);
  return c;
}

inline crane_dds::JobStatus job_status() {
  crane_dds::JobStatus s;
  s.job_id("job-1");
  s.crane_id("lab-crane");
  s.state(crane_dds::JOB_SUCCEEDED);
  s.progress(1.0);
  s.submitted_ns(dds::wall_ns());
  s.started_ns(dds::wall_ns());
  s.finished_ns(dds::wall_ns());
  s.target_position_m(0.6);
  s.plan().valid(true);
  s.plan().duration_s(3.0);
  s.outcome().valid(true);
  s.outcome().final_position_m(0.6);
  s.outcome().telemetry_samples(1500);
  return s;
}

inline crane_dds::StopCommand stop_command(crane_dds::StopKind kind) {
  crane_dds::StopCommand s;
  s.crane_id(kind == crane_dds::STOP_CANCEL_JOB ? "" : "lab-crane");
  s.kind(kind);
  s.job_id(kind == crane_dds::STOP_CANCEL_JOB ? "job-1" : "");
  s.submitter("operator");
  s.issued_ns(dds::wall_ns());
  return s;
}

inline crane_dds::ResetCommand reset_command() {
  crane_dds::ResetCommand r;
  r.crane_id("lab-crane");
  r.identity("operator");
  r.person("alice");
  r.issued_ns(dds::wall_ns());
  return r;
}

inline crane_dds::LoadHandling load_handling(bool attached) {
  crane_dds::LoadHandling c;
  c.crane_id("lab-crane-3d");
  c.job_id("order-1");
  c.action(attached ? crane_dds::LOAD_ATTACHED : crane_dds::LOAD_RELEASED);
  c.who("alice");
  c.issued_ns(dds::wall_ns());
  return c;
}

inline crane_dds::ControllerStatus controller_status() {
  crane_dds::ControllerStatus s;
  s.crane_id("lab-crane");
  s.job_id("job-1");
  s.state(crane_dds::CONTROLLER_TRACKING);
  s.stamp_ns(dds::wall_ns());
  s.move_time_s(1.0);
  s.move_duration_s(3.0);
  s.settle_s(3.0);
  s.rate_hz(1000.0);
  s.last_job_id("job-0");
  s.last_job_end(crane_dds::MOVE_END_STOPPED);
  s.refusals(1);
  s.refused_job_id("job-x");
  s.refusal_code("plan_rejected_by_controller");
  s.refusal_text("beyond_rail_max: max x is 1.2, limit 1");
  return s;
}

inline crane_dds::PlannerStatus planner_status() {
  crane_dds::PlannerStatus s;
  s.planner_id(dds::process_id());
  s.stamp_ns(dds::wall_ns());
  s.beat(17);
  s.job_id("job-1");
  return s;
}

inline crane_dds::DispatcherStatus dispatcher_status(int stopped) {
  crane_dds::DispatcherStatus s;
  s.dispatcher_id(dds::process_id());
  s.stamp_ns(dds::wall_ns());
  s.beat(5);
  s.jobs_active(1);
  s.jobs_queued(4);
  for (int i = 0; i < stopped; ++i) s.emergency_stopped_cranes().push_back("crane-" + std::to_string(i));
  return s;
}

}  // namespace crane::fuzz
