#include "offline.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "crane/config/plant_config.h"
#include "crane/control/closed_loop.h"
#include "crane/plan/planner.h"

namespace cranectl {
namespace {

using nlohmann::json;

struct PreparedJob {
  crane::config::PlantConfig config;
  crane::plan::Task task;
  crane::plan::CraneLimits limits;
  crane::plan::PlannerSettings settings;
};

void print(const json& j) { std::cout << j.dump(2) << std::endl; }

int report_error(const crane::Error& error, int exit_code) {
  print(json{{"feasible", false}, {"error", {{"code", error.code}, {"message", error.message}}}});
  return exit_code;
}

/// Loads the plant, fills the task from the flags (defaults from the plant), applies overrides.
crane::Expected<PreparedJob> prepare(const JobFlags& flags) {
  PreparedJob job;
  if (flags.config_file.empty()) {
    job.config = crane::config::default_config();
  } else {
    auto loaded = crane::config::load_plant_config(flags.config_file);
    if (!loaded) return loaded.error();
    job.config = std::move(loaded).value();
  }
  if (!flags.to_m) return crane::Error{"usage", "--to is required"};
  job.task.start_m = flags.from_m.value_or(job.config.crane.park_position_m);
  job.task.target_m = *flags.to_m;
  job.task.cable_start_m = flags.cable_start_m.value_or(job.config.crane.park_cable_m);
  job.task.cable_travel_m = flags.cable_travel_m.value_or(job.task.cable_start_m);
  job.task.cable_end_m = flags.cable_end_m.value_or(job.task.cable_start_m);
  job.limits = job.config.crane.limits;
  job.settings = job.config.planner;
  crane::plan::JobOverrides overrides;
  overrides.vmax_mps = flags.vmax_mps;
  overrides.alpha = flags.alpha;
  if (flags.seed) overrides.seed = static_cast<std::uint64_t>(*flags.seed);
  // Without a plant file there is no crane limit to respect: the job's speed limit stands.
  if (auto error = crane::plan::apply_overrides(overrides, job.limits, job.settings,
                                                !flags.config_file.empty())) {
    return *error;
  }
  return job;
}

int prepare_error_code(const crane::Error& error) {
  if (error.code == "config") return kConfigError;
  if (error.code == "usage") return kUsageError;
  return kJobRejected;
}

json plan_json(const PreparedJob& job, const crane::plan::Plan& plan,
               const crane::plan::Trajectory& trajectory, double plan_time_ms) {
  json j{{"feasible", true},
         {"objective", plan.objective},
         {"duration_s", plan.duration_s},
         {"tf1_s", trajectory.tf1_s()},
         {"tf2_s", trajectory.tf2_s()},
         {"ttot_s", trajectory.duration_s()},
         {"k0", plan.accel.k},
         {"theta_max_rad", plan.peak_swing_rad},
         {"cruise_speed_mps", plan.cruise_speed_mps},
         {"evaluations", plan.evaluations},
         {"pso_objective", plan.pso_objective},
         {"plan_time_ms", plan_time_ms},
         {"task",
          {{"from_m", job.task.start_m},
           {"to_m", job.task.target_m},
           {"cable_start_m", job.task.cable_start_m},
           {"cable_travel_m", job.task.cable_travel_m},
           {"cable_end_m", job.task.cable_end_m},
           {"vmax_mps", job.limits.trolley_speed_max_mps},
           {"alpha", job.settings.alpha}}}};
  if (!job.task.symmetric() && job.task.distance_m() > 0.0) {
    j["stage3"] = {{"duration_s", plan.decel.duration_s},
                   {"k3", plan.decel.k},
                   {"theta_max_rad", plan.decel.peak_swing_rad()}};
  }
  return j;
}

struct Planned {
  crane::plan::Plan plan;
  double plan_time_ms;
};

crane::Expected<Planned> timed_plan(const PreparedJob& job) {
  const auto start = std::chrono::steady_clock::now();
  auto plan = crane::plan::plan_move(job.task, job.limits, job.settings);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (!plan) return plan.error();
  return Planned{std::move(plan).value(), ms};
}

}  // namespace

void print_usage_error(const std::string& message) { report_error({"usage", message}, kUsageError); }

void add_job_flags(CLI::App& cmd, JobFlags& flags) {
  cmd.add_option("--config", flags.config_file, "Plant YAML file (default: built-in lab crane)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--from", flags.from_m, "Start trolley position x0 [m] (default: park position)");
  cmd.add_option("--to", flags.to_m, "Target trolley position xtot [m]")->required();
  cmd.add_option("--cable-start", flags.cable_start_m, "Cable length at pick-up L0 [m]");
  cmd.add_option("--cable-travel", flags.cable_travel_m, "Cable length while travelling Lf [m]");
  cmd.add_option("--cable-end", flags.cable_end_m, "Cable length at set-down Le [m] (default: L0, the paper's mirror)");
  cmd.add_option("--vmax", flags.vmax_mps, "Trolley speed limit for this job [m/s]");
  cmd.add_option("--alpha", flags.alpha, "Weight of the peak swing in the objective [s/rad]");
  cmd.add_option("--seed", flags.seed, "PSO random seed");
}

int run_plan(const PlanOptions& options) {
  auto job = prepare(options.job);
  if (!job) return report_error(job.error(), prepare_error_code(job.error()));
  auto planned = timed_plan(*job);
  if (!planned) return report_error(planned.error(), kJobRejected);
  const auto trajectory = crane::plan::make_trajectory(job->task, planned->plan);
  if (!options.csv_file.empty()) {
    std::ofstream csv(options.csv_file);
    if (!csv) return report_error({"io", "cannot write " + options.csv_file}, kUsageError);
    csv.precision(10);
    csv << "t,x,xd,xdd,L,Ld,theta,thetad\n";
    const double dt = 1.0 / options.csv_rate_hz;
    const long n = static_cast<long>(trajectory.duration_s() / dt);
    for (long i = 0; i <= n + 1; ++i) {
      const auto s = trajectory.at(std::min(i * dt, trajectory.duration_s()));
      csv << s.time_s << ',' << s.x_m << ',' << s.xd_mps << ',' << s.xdd_mps2 << ',' << s.cable_m << ','
          << s.cabled_mps << ',' << s.theta_rad << ',' << s.thetad_radps << '\n';
    }
  }
  print(plan_json(*job, planned->plan, trajectory, planned->plan_time_ms));
  return kOk;
}

int run_simulate(const SimulateOptions& options) {
  auto job = prepare(options.job);
  if (!job) return report_error(job.error(), prepare_error_code(job.error()));
  auto planned = timed_plan(*job);
  if (!planned) return report_error(planned.error(), kJobRejected);
  const auto trajectory = crane::plan::make_trajectory(job->task, planned->plan);

  const auto& plant = job->config;
  crane::control::ControllerSettings controller_settings;
  controller_settings.gains = plant.controller.gains;
  const std::string mode =
      options.controller.empty() ? (plant.controller.feedforward ? "pd-ff" : "pd") : options.controller;
  controller_settings.feedforward = mode == "pd-ff";
  controller_settings.model = plant.simulator.crane;
  const crane::control::PdController controller(controller_settings);

  crane::control::ClosedLoopSettings loop;
  loop.control_rate_hz = plant.controller.rate_hz;
  loop.sim_step_s = options.sim_step_s.value_or(plant.simulator.step_s);
  loop.settle_s = options.settle_s.value_or(plant.controller.settle_s);

  std::ofstream csv;
  if (!options.csv_file.empty()) {
    csv.open(options.csv_file);
    if (!csv) return report_error({"io", "cannot write " + options.csv_file}, kUsageError);
    csv.precision(10);
    csv << "t,x_ref,x,xd_ref,xd,theta_ref,theta,L,force\n";
  }
  const auto result = crane::control::run_closed_loop(
      trajectory, controller, plant.simulator.crane, loop, [&](const crane::control::ClosedLoopRecord& r) {
        if (!csv.is_open()) return;
        csv << r.time_s << ',' << r.ref.x_m << ',' << r.state.x_m << ',' << r.ref.xd_mps << ','
            << r.state.xd_mps << ',' << r.ref.theta_rad << ',' << r.state.theta_rad << ','
            << r.state.cable_m << ',' << r.force_n << '\n';
      });
  json j = plan_json(*job, planned->plan, trajectory, planned->plan_time_ms);
  j["controller"] = mode;
  j["settle_s"] = loop.settle_s;
  j["max_swing_deg"] = result.max_swing_deg;
  j["residual_swing_deg"] = result.residual_swing_deg;
  j["final_position_error_mm"] = result.final_position_error_mm;
  j["max_speed_mps"] = result.max_speed_mps;
  j["rms_tracking_error_mm"] = result.rms_tracking_error_mm;
  j["max_force_n"] = result.max_force_n;
  print(j);
  return kOk;
}

}  // namespace cranectl
