#include "offline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/control/closed_loop.h"
#include "crane/plan/baselines.h"
#include "crane/plan/constraints.h"
#include "crane/plan/floor.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/planner.h"
#include "crane/plan/route.h"
#include "crane/util/text.h"
#include "plot.h"

namespace cranectl {
namespace {

using nlohmann::json;

struct PreparedJob {
  crane::config::PlantConfig config;
  crane::plan::Task task;
  crane::plan::CraneLimits limits;
  crane::plan::PlannerSettings settings;
  /// A crane with a bridge: the move in the plane (task is then its trolley's part) and the runway.
  std::optional<crane::plan::PlanarTask> planar;
  std::optional<crane::plan::RunwayLimits> runway;
};

void print(const json& j) { std::cout << j.dump(2) << std::endl; }

/// One line of a CSV file: the values with 10 significant digits each, comma-separated.
std::string csv_row(std::initializer_list<double> values) {
  std::string line;
  for (double v : values) {
    if (!line.empty()) line += ',';
    line += crane::text::number(v, 10);
  }
  return line + '\n';
}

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
  if (!flags.to_m) return crane::Error{"usage", "--to (or --from-location and --to-location) is required"};
  job.task.start_m = flags.from_m.value_or(job.config.crane.park_position_m);
  job.task.target_m = *flags.to_m;
  job.task.cable_start_m = flags.cable_start_m.value_or(job.config.crane.park_cable_m);
  job.task.cable_travel_m = flags.cable_travel_m.value_or(job.task.cable_start_m);
  job.task.cable_end_m = flags.cable_end_m.value_or(job.task.cable_start_m);
  job.task.pendulum_offset_m = job.config.model.pendulum_offset_m;  // the model's pendulum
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
  const auto& bridge = job.config.crane.bridge;
  if (!bridge) {
    for (const auto& [flag, value] : {std::pair{"--from-y", flags.from_y_m}, std::pair{"--to-y", flags.to_y_m}}) {
      if (value && *value != 0.0) {
        return crane::Error{"no_bridge", std::string(flag) + " " + crane::text::number(*value) + ": crane '" +
                                             job.config.crane.id + "' has no bridge"};
      }
    }
    return job;
  }
  crane::plan::PlanarTask planar;
  planar.start_x_m = job.task.start_m;
  planar.target_x_m = job.task.target_m;
  planar.start_y_m = flags.from_y_m.value_or(bridge->park_position_m);
  planar.target_y_m = flags.to_y_m.value_or(planar.start_y_m);
  planar.cable_start_m = job.task.cable_start_m;
  planar.cable_travel_m = job.task.cable_travel_m;
  planar.cable_end_m = job.task.cable_end_m;
  planar.pendulum_offset_m = job.task.pendulum_offset_m;
  job.planar = planar;
  job.runway = bridge->runway;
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
  if (job.planar) {
    const crane::plan::PathFrame path = crane::plan::PathFrame::between(
        job.planar->start_x_m, job.planar->start_y_m, job.planar->target_x_m, job.planar->target_y_m);
    auto& task = j["task"];
    task["from_y_m"] = job.planar->start_y_m;
    task["to_y_m"] = job.planar->target_y_m;
    task["bridge_vmax_mps"] = job.runway->bridge_speed_max_mps;
    task["path_length_m"] = trajectory.task().target_m - trajectory.task().start_m;
    task["heading_deg"] = std::atan2(path.sin_psi, path.cos_psi) * 180.0 / std::numbers::pi;
  }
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
  /// A crane with a bridge: the plan along the path (plan is its Plan), and the path.
  std::optional<crane::plan::PathPlan> path;
  /// The trajectory the controller is given: along the path, or the trolley's own.
  crane::plan::Trajectory trajectory(const crane::plan::Task& task) const {
    return path ? path->trajectory() : crane::plan::make_trajectory(task, plan);
  }
  std::optional<crane::plan::PathFrame> frame() const {
    return path ? std::optional(path->frame()) : std::nullopt;
  }
};

/// plan and simulate of a move between two locations (the end of this file).
int plan_between_locations(const PlanOptions& options);
int simulate_between_locations(const SimulateOptions& options);

/// A flag of a move between locations given for a move of coordinates (`plot`: plan's --plot).
std::optional<std::string> route_flag_without_locations(const RouteFlags& flags, bool plot) {
  if (flags.order) return "--order";
  if (!flags.crane_id.empty()) return "--crane";
  if (flags.load_height_m) return "--load-height";
  if (flags.stop_at_corners) return "--stop-at-corners";
  if (plot) return "--plot";
  return std::nullopt;
}

crane::Expected<Planned> timed_plan(const PreparedJob& job) {
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed_ms = [&] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  };
  if (job.planar) {
    auto path = crane::plan::plan_path(*job.planar, job.limits, *job.runway, job.settings);
    const double ms = elapsed_ms();
    if (!path) return path.error();
    crane::plan::Plan plan = path->plan();
    return Planned{std::move(plan), ms, std::move(path).value()};
  }
  auto plan = crane::plan::plan_move(job.task, job.limits, job.settings);
  const double ms = elapsed_ms();
  if (!plan) return plan.error();
  return Planned{std::move(plan).value(), ms, std::nullopt};
}

}  // namespace

void print_usage_error(const std::string& message) { report_error({"usage", message}, kUsageError); }

void add_job_flags(CLI::App& cmd, JobFlags& flags) {
  cmd.add_option("--config", flags.config_file, "Plant YAML file (default: built-in lab crane)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--from", flags.from_m, "Start trolley position x0 [m] (default: park position)");
  cmd.add_option("--to", flags.to_m,
                 "Target trolley position xtot [m] (required unless a move between locations)");
  cmd.add_option("--from-y", flags.from_y_m,
                 "Start bridge position y0 on the runway [m] (a crane with a bridge; default: its park position)");
  cmd.add_option("--to-y", flags.to_y_m,
                 "Target bridge position y1 [m] (a crane with a bridge; default: y0, a move of the trolley alone)");
  cmd.add_option("--cable-start", flags.cable_start_m, "Cable length at pick-up L0 [m]");
  cmd.add_option("--cable-travel", flags.cable_travel_m, "Cable length while travelling Lf [m]");
  cmd.add_option("--cable-end", flags.cable_end_m, "Cable length at set-down Le [m] (default: L0, the paper's mirror)");
  cmd.add_option("--vmax", flags.vmax_mps, "Trolley speed limit for this job [m/s]");
  cmd.add_option("--alpha", flags.alpha, "Weight of the peak swing in the objective [s/rad]");
  cmd.add_option("--seed", flags.seed, "PSO random seed");
}

void add_route_flags(CLI::App& cmd, RouteFlags& flags) {
  cmd.add_option("--from-location", flags.from_location,
                 "Start at this location of the plant file (with --to-location: a route over its floor)");
  cmd.add_option("--to-location", flags.to_location, "Target location of the plant file");
  cmd.add_option("--crane", flags.crane_id, "Crane that moves (default: the plant's first)");
  cmd.add_option("--load-height", flags.load_height_m,
                 "From the hook to the load's lowest point [m] (default: the crane's load_height_m)")
      ->check(CLI::Range(0.0, 100.0));
  cmd.add_flag("--order", flags.order,
               "The whole transport order: the empty travel from the park position to --from-location, then "
               "the carry");
  cmd.add_flag("--stop-at-corners", flags.stop_at_corners,
               "Stop at every corner of a route (default: the plant's planner.blend_corners)");
}

int run_plan(const PlanOptions& options) {
  if (options.route.given()) return plan_between_locations(options);
  if (auto flag = route_flag_without_locations(options.route, !options.plot_file.empty())) {
    return report_error(
        {"usage", *flag + ": only for a move between locations (--from-location, --to-location)"},
        kUsageError);
  }
  auto job = prepare(options.job);
  if (!job) return report_error(job.error(), prepare_error_code(job.error()));
  auto planned = timed_plan(*job);
  if (!planned) return report_error(planned.error(), kJobRejected);
  const auto trajectory = planned->trajectory(job->task);
  if (!options.csv_file.empty()) {
    std::ofstream csv(options.csv_file);
    if (!csv) return report_error({"io", "cannot write " + options.csv_file}, kUsageError);
    // A crane with a bridge: theta is θx, and the bridge's columns follow.
    csv << (planned->path ? "t,x,xd,xdd,L,Ld,theta,thetad,y,yd,ydd,theta_y,theta_yd\n" : "t,x,xd,xdd,L,Ld,theta,thetad\n");
    const double dt = 1.0 / options.csv_rate_hz;
    const long n = static_cast<long>(trajectory.duration_s() / dt);
    for (long i = 0; i <= n + 1; ++i) {
      const double t = std::min(i * dt, trajectory.duration_s());
      if (planned->path) {
        const auto s = planned->path->at(t);
        csv << csv_row({s.time_s, s.x_m, s.xd_mps, s.xdd_mps2, s.cable_m, s.cabled_mps, s.theta_x_rad,
                        s.theta_xd_radps, s.y_m, s.yd_mps, s.ydd_mps2, s.theta_y_rad, s.theta_yd_radps});
        continue;
      }
      const auto s = trajectory.at(t);
      csv << csv_row(
          {s.time_s, s.x_m, s.xd_mps, s.xdd_mps2, s.cable_m, s.cabled_mps, s.theta_rad, s.thetad_radps});
    }
  }
  print(plan_json(*job, planned->plan, trajectory, planned->plan_time_ms));
  return kOk;
}

namespace {

/// The deployed controller core of the plant's crane in the chosen mode, with the job's limits.
crane::Expected<crane::control::ControllerCoreSettings> controller_for(
    const crane::config::PlantConfig& plant, const crane::plan::CraneLimits& limits,
    const std::string& mode_flag) {
  crane::control::ControllerCoreSettings controller = crane::config::controller_core_settings(plant);
  controller.limits = limits;
  if (!mode_flag.empty()) {
    crane::control::ControlMode mode;
    if (!crane::control::parse_control_mode(mode_flag, mode)) {
      return crane::Error{"usage", "--controller: unknown mode '" + mode_flag + "'"};
    }
    controller.pd.mode = mode;
  }
  return controller;
}

crane::Expected<crane::control::ClosedLoopSettings> loop_for(const crane::config::PlantConfig& plant,
                                                             const TrueCraneFlags& flags,
                                                             std::optional<double> settle_s,
                                                             std::optional<double> sim_step_s) {
  crane::control::ClosedLoopSettings loop;
  loop.control_rate_hz = plant.controller.rate_hz;
  loop.sim_step_s = sim_step_s.value_or(plant.simulator.step_s);
  loop.settle_s = settle_s.value_or(plant.controller.settle_s);
  // The crane obeys as the deployed simulator makes it (sim::CraneDrive, the plant's values).
  loop.command_timeout_s = plant.simulator.command_timeout_s;
  loop.end_stop_overtravel_m = plant.crane.end_stop_overtravel_m;
  loop.initial_swing_rad = flags.initial_swing_deg * std::numbers::pi / 180.0;
  loop.sensor_noise_rad = flags.sensor_noise_rad;
  loop.noise_seed = static_cast<std::uint64_t>(flags.noise_seed);
  loop.telemetry_delay_s = flags.telemetry_delay_s;
  if (!(flags.telemetry_delay_s < plant.controller.telemetry_timeout_s)) {
    return crane::Error{"usage", "--telemetry-delay " + crane::text::number(flags.telemetry_delay_s) +
                                     " s: must be below the plant's controller.telemetry_timeout_s (" +
                                     crane::text::number(plant.controller.telemetry_timeout_s) +
                                     " s), or every sample is stale"};
  }
  return loop;
}

json true_crane_json(const TrueCraneFlags& flags) {
  const crane::config::ModelError& e = flags.model_error;
  json j{{"payload_scale", e.payload_scale.value_or(1.0)},
         {"cable_scale", e.cable_scale.value_or(1.0)},
         {"friction_scale", e.friction_scale.value_or(1.0)},
         {"initial_swing_deg", flags.initial_swing_deg},
         {"sensor_noise_rad", flags.sensor_noise_rad},
         {"telemetry_delay_s", flags.telemetry_delay_s}};
  if (!e.any()) j["crane"] = "simulator section";
  return j;
}

constexpr double kDeg = 180.0 / std::numbers::pi;

/// Keeps one record in `every` for a plot (and always the first).
struct PlotRecorder {
  explicit PlotRecorder(double control_rate_hz) : every(std::max(1L, std::lround(control_rate_hz / 200.0))) {}
  bool take() { return count++ % every == 0; }
  long every;
  long count = 0;
};

/// A job planned and ready for the closed loop: the plant's controller in the chosen mode, the
/// loop settings and the true crane from the flags.
struct ClosedLoopJob {
  PreparedJob job;
  Planned planned;
  crane::plan::Trajectory trajectory;
  crane::control::ControllerCoreSettings controller;
  crane::control::ClosedLoopSettings loop;
  crane::sim::CraneParams crane;
  std::optional<crane::sim::BridgeParams> bridge;  ///< the true bridge (a crane with one)
};

/// Prepares `simulate` and `compare`; on an error prints it and sets `exit_code`.
std::optional<ClosedLoopJob> prepare_closed_loop(const JobFlags& flags, const TrueCraneFlags& crane_flags,
                                                 const std::string& mode, std::optional<double> settle_s,
                                                 std::optional<double> sim_step_s, int& exit_code) {
  auto job = prepare(flags);
  if (!job) {
    exit_code = report_error(job.error(), prepare_error_code(job.error()));
    return std::nullopt;
  }
  auto planned = timed_plan(*job);
  if (!planned) {
    exit_code = report_error(planned.error(), kJobRejected);
    return std::nullopt;
  }
  // The deployed controller core, as the controller service runs it for this plant's crane, with
  // the job's own speed limit (a plan is checked against it).
  auto controller = controller_for(job->config, job->limits, mode);
  auto loop = controller ? loop_for(job->config, crane_flags, settle_s, sim_step_s) : controller.error();
  if (!controller || !loop) {
    exit_code = report_error(controller ? loop.error() : controller.error(), kUsageError);
    return std::nullopt;
  }
  auto trajectory = planned->trajectory(job->task);
  controller->settle_s = loop->settle_s;
  const crane::sim::CraneParams crane = crane::config::true_crane(job->config, crane_flags.model_error);
  const auto bridge = crane::config::true_bridge(job->config.crane, crane_flags.model_error);
  if (controller->bridge) controller->bridge->runway = *job->runway;
  return ClosedLoopJob{std::move(job).value(), std::move(planned).value(), std::move(trajectory),
                       std::move(controller).value(), std::move(loop).value(), crane, bridge};
}

/// Draws `figure` (a plot::Figure or plot::FloorFigure) to `plot_file` (when given) and prints
/// `j`; a figure that cannot be drawn is the command's error.
template <typename Figure>
int print_with_plot(json& j, const Figure& figure, const std::string& plot_file) {
  if (!plot_file.empty()) {
    if (auto problem = cranectl::plot::render(figure, plot_file)) {
      return report_error({"plot", "--plot " + plot_file + ": " + *problem}, kUsageError);
    }
    j["plot"] = plot_file;
  }
  print(j);
  return kOk;
}

/// The figures of a closed loop in the plane, as `simulate` reports them for a crane with a bridge
/// (and for a route): the total swing φ = acos(cos θx·cos θy), the position error as a distance in
/// the plane, each axis's speed and force, where the crane ended.
void add_planar_figures(json& j, const crane::control::PlanarClosedLoopResult& result) {
  j["max_swing_deg"] = result.max_swing_deg;
  j["residual_swing_deg"] = result.residual_swing_deg;
  j["final_position_error_mm"] = result.final_position_error_mm;
  j["max_speed_mps"] = result.max_trolley_speed_mps;
  j["max_bridge_speed_mps"] = result.max_bridge_speed_mps;
  j["max_force_n"] = result.max_trolley_force_n;
  j["max_bridge_force_n"] = result.max_bridge_force_n;
  j["final_position_m"] = result.final_crane.x_m;
  j["final_bridge_position_m"] = result.final_crane.y_m;
}

/// The end of `simulate`'s report: the controller's state, a refusal (exit kJobFailed), or the
/// stop's figures (stop_time_s: from the command until the controller reported the crane at
/// rest; residual_swing_deg is then measured after that rest, over the settle window), the plot.
int finish_simulate(json& j, crane::control::Reported state, const std::string& refusal,
                    const std::optional<double>& stop_time_s, const SimulateOptions& options,
                    const cranectl::plot::Figure& figure) {
  j["controller_state"] = crane::control::to_string(state);
  if (!refusal.empty()) {
    j["refused"] = refusal;
    print(j);
    return kJobFailed;
  }
  if (stop_time_s) {
    j["stop"] = options.estop_at_s ? "emergency" : "cancel";
    j["stop_at_s"] = options.estop_at_s ? *options.estop_at_s : *options.cancel_at_s;
    j["stop_time_s"] = std::isfinite(*stop_time_s) ? json(*stop_time_s) : json(nullptr);
  }
  return print_with_plot(j, figure, options.plot_file);
}

/// `simulate` on a crane with a bridge: the move in the plane through the planar closed loop.
int simulate_in_plane(const SimulateOptions& options, ClosedLoopJob& prepared) {
  const PreparedJob& job = prepared.job;
  const crane::plan::PathFrame path = *prepared.planned.frame();
  std::ofstream csv;
  if (!options.csv_file.empty()) {
    csv.open(options.csv_file);
    if (!csv) return report_error({"io", "cannot write " + options.csv_file}, kUsageError);
    csv << "t,x_ref,x,xd_ref,xd,theta_ref,theta,L,force,y_ref,y,yd_ref,yd,theta_y_ref,theta_y,bridge_force\n";
  }
  cranectl::plot::Figure figure;
  figure.title = "cranectl simulate: (" + crane::text::number(job.planar->start_x_m) + ", " +
                 crane::text::number(job.planar->start_y_m) + ") -> (" + crane::text::number(job.planar->target_x_m) +
                 ", " + crane::text::number(job.planar->target_y_m) + ") m, controller " +
                 crane::control::to_string(prepared.controller.pd.mode);
  const auto pair = [] { return std::vector<cranectl::plot::Series>{{"planned", {}, {}, true}, {"measured", {}, {}, false}}; };
  figure.panels = {{"trolley position x [m]", pair()}, {"bridge position y [m]", pair()},
                   {"swing theta_x [deg]", pair()},    {"swing theta_y [deg]", pair()},
                   {"cable length [m]", {{"hoist set-point", {}, {}, true}, {"measured", {}, {}, false}}}};
  const auto add = [&](int panel, int series, double t, double v) {
    figure.panels[panel].series[series].time_s.push_back(t);
    figure.panels[panel].series[series].value.push_back(v);
  };
  PlotRecorder sampler(prepared.loop.control_rate_hz);
  const auto result = crane::control::run_planar_closed_loop(
      prepared.trajectory, path, prepared.controller, prepared.crane, *prepared.bridge, prepared.loop,
      [&](const crane::control::PlanarClosedLoopRecord& r) {
        if (csv.is_open()) {
          csv << csv_row({r.time_s, r.ref.x_m, r.state.x_m, r.ref.xd_mps, r.state.xd_mps, r.ref.theta_x_rad,
                          r.state.theta_x_rad, r.state.cable_m, r.force_n, r.ref.y_m, r.state.y_m, r.ref.yd_mps,
                          r.state.yd_mps, r.ref.theta_y_rad, r.state.theta_y_rad, r.bridge_force_n});
        }
        if (options.plot_file.empty() || !sampler.take()) return;
        add(0, 0, r.time_s, r.ref.x_m);
        add(0, 1, r.time_s, r.state.x_m);
        add(1, 0, r.time_s, r.ref.y_m);
        add(1, 1, r.time_s, r.state.y_m);
        add(2, 0, r.time_s, r.ref.theta_x_rad * kDeg);
        add(2, 1, r.time_s, r.state.theta_x_rad * kDeg);
        add(3, 0, r.time_s, r.ref.theta_y_rad * kDeg);
        add(3, 1, r.time_s, r.state.theta_y_rad * kDeg);
        add(4, 0, r.time_s, r.cable_ref_m);
        add(4, 1, r.time_s, r.state.cable_m);
      });
  json j = plan_json(job, prepared.planned.plan, prepared.trajectory, prepared.planned.plan_time_ms);
  j["controller"] = crane::control::to_string(prepared.controller.pd.mode);
  j["true_crane"] = true_crane_json(options.crane);
  j["settle_s"] = prepared.loop.settle_s;
  // The total swing φ = acos(cos θx·cos θy), and the position error as a distance in the plane.
  add_planar_figures(j, result);
  return finish_simulate(j, result.final_state, result.refusal, result.stop_time_s, options, figure);
}

}  // namespace

void add_true_crane_flags(CLI::App& cmd, TrueCraneFlags& flags) {
  cmd.add_option("--payload-scale", flags.model_error.payload_scale,
                 "The simulated payload is the model's × F (the controller keeps its model)")
      ->check(CLI::Range(0.01, 100.0));
  cmd.add_option("--cable-scale", flags.model_error.cable_scale,
                 "The simulated pendulum is the model's × F over the whole hoist profile")
      ->check(CLI::Range(0.1, 10.0));
  cmd.add_option("--friction-scale", flags.model_error.friction_scale, "The simulated rail friction is the model's × F")
      ->check(CLI::Range(0.0, 100.0));
  cmd.add_option("--initial-swing", flags.initial_swing_deg, "Swing of the payload when the move starts [deg]")
      ->check(CLI::Range(-30.0, 30.0));
  cmd.add_option("--sensor-noise", flags.sensor_noise_rad,
                 "σ of white noise on the measured swing [rad] (and σ·√(g/L) on its rate)")
      ->check(CLI::Range(0.0, 0.1));
  cmd.add_option("--noise-seed", flags.noise_seed, "Seed of the sensor noise")->check(CLI::NonNegativeNumber);
  cmd.add_option("--telemetry-delay", flags.telemetry_delay_s, "Age of the telemetry the controller sees [s]")
      ->check(CLI::Range(0.0, 10.0));
}

int run_simulate(const SimulateOptions& options) {
  if (options.route.given()) return simulate_between_locations(options);
  if (auto flag = route_flag_without_locations(options.route, false)) {
    return report_error(
        {"usage", *flag + ": only for a move between locations (--from-location, --to-location)"},
        kUsageError);
  }
  int exit_code = kOk;
  auto prepared = prepare_closed_loop(options.job, options.crane, options.controller, options.settle_s,
                                      options.sim_step_s, exit_code);
  if (!prepared) return exit_code;
  const PreparedJob& job = prepared->job;
  const Planned& planned = prepared->planned;
  const crane::plan::Trajectory& trajectory = prepared->trajectory;
  const crane::control::ControllerCoreSettings& controller = prepared->controller;
  crane::control::ClosedLoopSettings& loop = prepared->loop;
  loop.cancel_at_s = options.cancel_at_s;
  loop.estop_at_s = options.estop_at_s;
  if (planned.path) {
    if (options.crane.sensor_noise_rad > 0.0 || options.crane.telemetry_delay_s > 0.0) {
      return report_error(
          {"usage", "--sensor-noise and --telemetry-delay: the simulation of a crane with a bridge has no sensor "
                    "noise or telemetry delay"},
          kUsageError);
    }
    return simulate_in_plane(options, *prepared);
  }
  const crane::sim::CraneParams& crane = prepared->crane;

  std::ofstream csv;
  if (!options.csv_file.empty()) {
    csv.open(options.csv_file);
    if (!csv) return report_error({"io", "cannot write " + options.csv_file}, kUsageError);
    csv << "t,x_ref,x,xd_ref,xd,theta_ref,theta,L,force\n";
  }
  cranectl::plot::Figure figure;
  figure.title = "cranectl simulate: " + crane::text::number(job.task.start_m) + " -> " +
                 crane::text::number(job.task.target_m) + " m, controller " +
                 crane::control::to_string(controller.pd.mode);
  figure.panels = {{"trolley position [m]", {{"planned", {}, {}, true}, {"measured", {}, {}, false}}},
                   {"trolley speed [m/s]", {{"planned", {}, {}, true}, {"measured", {}, {}, false}}},
                   {"swing [deg]", {{"planned", {}, {}, true}, {"measured", {}, {}, false}}},
                   {"cable length [m]", {{"hoist set-point", {}, {}, true}, {"measured", {}, {}, false}}}};
  const auto add = [&](int panel, int series, double t, double v) {
    figure.panels[panel].series[series].time_s.push_back(t);
    figure.panels[panel].series[series].value.push_back(v);
  };
  PlotRecorder sampler(loop.control_rate_hz);
  const auto result = crane::control::run_closed_loop(
      trajectory, controller, crane, loop, [&](const crane::control::ClosedLoopRecord& r) {
        if (csv.is_open()) {
          csv << csv_row({r.time_s, r.ref.x_m, r.state.x_m, r.ref.xd_mps, r.state.xd_mps, r.ref.theta_rad,
                          r.state.theta_rad, r.state.cable_m, r.force_n});
        }
        if (options.plot_file.empty() || !sampler.take()) return;
        add(0, 0, r.time_s, r.ref.x_m);
        add(0, 1, r.time_s, r.state.x_m);
        add(1, 0, r.time_s, r.ref.xd_mps);
        add(1, 1, r.time_s, r.state.xd_mps);
        add(2, 0, r.time_s, r.ref.theta_rad * kDeg);
        add(2, 1, r.time_s, r.state.theta_rad * kDeg);
        add(3, 0, r.time_s, r.cable_ref_m);
        add(3, 1, r.time_s, r.state.cable_m);
      });
  json j = plan_json(job, planned.plan, trajectory, planned.plan_time_ms);
  j["controller"] = crane::control::to_string(controller.pd.mode);
  j["true_crane"] = true_crane_json(options.crane);
  j["settle_s"] = loop.settle_s;
  j["max_swing_deg"] = result.max_swing_deg;
  j["residual_swing_deg"] = result.residual_swing_deg;
  j["end_swing_amplitude_deg"] = result.end_swing_amplitude_deg;
  j["final_position_error_mm"] = result.final_position_error_mm;
  j["max_speed_mps"] = result.max_speed_mps;
  j["rms_tracking_error_mm"] = result.rms_tracking_error_mm;
  j["max_force_n"] = result.max_force_n;
  j["final_position_m"] = result.final_position_m;
  return finish_simulate(j, result.final_state, result.refusal, result.stop_time_s, options, figure);
}

int run_compare(const CompareOptions& options) {
  int exit_code = kOk;
  auto prepared =
      prepare_closed_loop(options.job, options.crane, options.controller, options.settle_s, std::nullopt, exit_code);
  if (!prepared) return exit_code;
  const PreparedJob& job = prepared->job;
  const Planned& planned = prepared->planned;
  const crane::plan::Trajectory& direct = prepared->trajectory;
  const auto& plant = job.config;
  crane::control::ControllerCoreSettings& controller = prepared->controller;
  const crane::control::ClosedLoopSettings& loop = prepared->loop;
  const crane::sim::CraneParams& crane = prepared->crane;
  // Each method is checked against the crane's limits and the result reported; a method that
  // breaks one (a trapezoid swings more than the crane allows) still runs, offline, with the
  // swing limit lifted, so that the table shows what it would do.
  // A crane with a bridge: every method moves along the same straight path (the shapers shape
  // the path's trapezoid, so each axis's by the same factor), checked in the path's coordinate.
  const std::optional<crane::plan::PathFrame> path = planned.frame();
  const crane::plan::CraneLimits crane_limits =
      path ? path->limits_along(controller.limits, *job.runway) : controller.limits;
  const crane::plan::Task& along = direct.task();
  controller.limits.swing_limit_rad = std::numbers::pi / 2.0 - 1e-6;

  // The trapezoid accelerates as hard as the direct plan does at its peak.
  const double peak_accel = crane::plan::peak_trolley_accel_mps2(direct);
  struct Method {
    std::string name;
    crane::plan::Trajectory trajectory;
  };
  std::vector<Method> methods{{"direct-swing", direct}};
  if (along.travels()) {
    for (const auto baseline : {crane::plan::Baseline::kTrapezoid, crane::plan::Baseline::kZv,
                                crane::plan::Baseline::kZvd, crane::plan::Baseline::kEi}) {
      crane::plan::BaselineSpec spec;
      spec.method = baseline;
      spec.vmax_mps = planned.path ? planned.path->speed_limit_mps() : job.limits.trolley_speed_max_mps;
      spec.accel_mps2 = peak_accel;
      // Tuned to the pendulum the model predicts while travelling.
      spec.pendulum_length_m = crane::sim::pendulum(plant.model, {job.task.cable_travel_m, 0.0, 0.0}).length_m;
      spec.gravity_mps2 = plant.simulator.crane.gravity_mps2;
      auto built = crane::plan::baseline_trajectory(along, direct, spec);
      if (!built) return report_error(built.error(), kJobRejected);
      methods.push_back({crane::plan::to_string(baseline), std::move(built).value()});
    }
  }

  cranectl::plot::Figure figure;
  figure.title = "cranectl compare: " + crane::text::number(job.task.start_m) + " -> " +
                 crane::text::number(job.task.target_m) + " m, controller " +
                 crane::control::to_string(controller.pd.mode);
  figure.panels = {{"swing [deg]", {}}, {"trolley speed [m/s]", {}}};
  json rows = json::array();
  for (const Method& method : methods) {
    cranectl::plot::Series swing{method.name, {}, {}, false}, speed{method.name, {}, {}, false};
    PlotRecorder sampler(loop.control_rate_hz);
    crane::control::ClosedLoopResult result;
    std::optional<double> max_bridge_speed;
    if (path) {
      // The total swing and the speed along the path.
      const auto planar = crane::control::run_planar_closed_loop(
          method.trajectory, *path, controller, crane, *prepared->bridge, loop,
          [&](const crane::control::PlanarClosedLoopRecord& r) {
            if (options.plot_file.empty() || !sampler.take()) return;
            swing.time_s.push_back(r.time_s);
            swing.value.push_back(crane::sim::total_swing(r.state.theta_x_rad, r.state.theta_y_rad) * kDeg);
            speed.time_s.push_back(r.time_s);
            speed.value.push_back(r.state.xd_mps * path->cos_psi + r.state.yd_mps * path->sin_psi);
          });
      result.max_swing_deg = planar.max_swing_deg;
      result.residual_swing_deg = planar.residual_swing_deg;
      result.final_position_error_mm = planar.final_position_error_mm;
      result.max_speed_mps = planar.max_trolley_speed_mps;
      result.refusal = planar.refusal;
      max_bridge_speed = planar.max_bridge_speed_mps;
    } else {
      result = crane::control::run_closed_loop(
          method.trajectory, controller, crane, loop, [&](const crane::control::ClosedLoopRecord& r) {
            if (options.plot_file.empty() || !sampler.take()) return;
            swing.time_s.push_back(r.time_s);
            swing.value.push_back(r.state.theta_rad * kDeg);
            speed.time_s.push_back(r.time_s);
            speed.value.push_back(r.state.xd_mps);
          });
    }
    if (!result.refusal.empty()) {
      return report_error({"refused", method.name + ": the controller refused the reference: " + result.refusal},
                          kJobFailed);
    }
    json row{{"method", method.name},
             {"duration_s", method.trajectory.duration_s()},
             {"max_swing_deg", result.max_swing_deg},
             {"residual_swing_deg", result.residual_swing_deg},
             {"final_position_error_mm", result.final_position_error_mm},
             {"max_speed_mps", result.max_speed_mps}};
    if (max_bridge_speed) row["max_bridge_speed_mps"] = *max_bridge_speed;
    const auto violations = crane::plan::check_trajectory(method.trajectory, crane_limits);
    row["within_crane_limits"] = violations.empty();
    if (!violations.empty()) row["limit_violation"] = violations.front().name + ": " + violations.front().message;
    rows.push_back(std::move(row));
    figure.panels[0].series.push_back(std::move(swing));
    figure.panels[1].series.push_back(std::move(speed));
  }
  json j{{"methods", rows},
         {"controller", crane::control::to_string(controller.pd.mode)},
         {"true_crane", true_crane_json(options.crane)},
         {"settle_s", loop.settle_s},
         {"trapezoid_accel_mps2", peak_accel},
         {"task", plan_json(job, planned.plan, direct, planned.plan_time_ms)["task"]}};
  return print_with_plot(j, figure, options.plot_file);
}

// ------------------------------------------------------------- moves between named locations

namespace {

/// One move of a job between locations: the carry, or (--order) the empty travel before it.
struct RouteMove {
  std::string step;      ///< "to_pick" (the empty hook, park -> pick) or "carry" (the load, pick -> drop)
  std::string from, to;  ///< location names ("park": the crane's park position)
  crane::plan::RouteTask task;
  double payload_mass_kg = 0.0;  ///< what swings on the cable: the hook alone, or the load
};

/// A job between locations, ready to plan: the plant (config.crane the crane that moves), its
/// limits with the job's overrides, its floor and the moves.
struct RouteJob {
  crane::config::PlantConfig config;
  crane::plan::CraneLimits limits;
  crane::plan::PlannerSettings settings;
  std::optional<crane::plan::RunwayLimits> runway;
  crane::plan::Floor floor;
  std::vector<RouteMove> moves;
};

/// One move planned.
struct PlannedRoute {
  crane::plan::RoutePlan route;
  double plan_time_ms = 0.0;
};

/// The location `name` of the plant that `crane` reaches; "unknown_location" or
/// "unreachable_location" (config::unreachable's reason) otherwise.
crane::Expected<crane::config::Location> find_location(const crane::config::PlantConfig& config,
                                                       const std::string& name) {
  if (const crane::config::Location* location = config.floor.find(name)) {
    if (auto why = crane::config::unreachable(*location, config.crane)) {
      return crane::Error{"unreachable_location",
                          "crane '" + config.crane.id + "' cannot reach location '" + name + "': " + *why};
    }
    return *location;
  }
  std::string known;
  for (const auto& location : config.floor.locations)
    known += (known.empty() ? "'" : ", '") + location.name + "'";
  return crane::Error{"unknown_location",
                      "location '" + name + "' is not in " + config.source +
                          (known.empty() ? " (it names no locations)" : " (its locations: " + known + ")")};
}

/// Loads the plant and builds the moves from the flags.
crane::Expected<RouteJob> prepare_route(const JobFlags& flags, const RouteFlags& route) {
  if (route.from_location.empty() || route.to_location.empty()) {
    return crane::Error{"usage", "--from-location and --to-location go together"};
  }
  if (flags.config_file.empty()) {
    return crane::Error{"usage",
                        "--from-location, --to-location: name the plant file with its locations (--config)"};
  }
  for (const auto& [flag, value] :
       {std::pair{"--from", flags.from_m}, std::pair{"--to", flags.to_m},
        std::pair{"--from-y", flags.from_y_m}, std::pair{"--to-y", flags.to_y_m},
        std::pair{"--cable-start", flags.cable_start_m}, std::pair{"--cable-end", flags.cable_end_m}}) {
    if (value) {
      return crane::Error{
          "usage", std::string(flag) + ": a move between locations takes its ends from the plant file"};
    }
  }
  auto loaded = crane::config::load_plant_config(flags.config_file);
  if (!loaded) return loaded.error();
  RouteJob job;
  job.config = std::move(loaded).value();
  if (!route.crane_id.empty()) {
    auto selected = crane::config::select_crane(std::move(job.config), route.crane_id);
    if (!selected) return selected.error();
    job.config = std::move(selected).value();
  }
  const crane::config::CraneConfig& crane = job.config.crane;
  job.limits = crane.limits;
  job.settings = job.config.planner;
  crane::plan::JobOverrides overrides;
  overrides.vmax_mps = flags.vmax_mps;
  overrides.alpha = flags.alpha;
  if (flags.seed) overrides.seed = static_cast<std::uint64_t>(*flags.seed);
  if (auto error = crane::plan::apply_overrides(overrides, job.limits, job.settings, true)) return *error;
  if (crane.bridge) job.runway = crane.bridge->runway;
  job.floor = crane::config::floor_of(job.config, crane);
  if (route.stop_at_corners) job.config.route.blend_corners = false;

  auto from = find_location(job.config, route.from_location);
  if (!from) return from.error();
  auto to = find_location(job.config, route.to_location);
  if (!to) return to.error();
  // The travel cable: the flag's for every move, or 0: the planner chooses (plan/route.h).
  const double travel_cable_m = flags.cable_travel_m.value_or(0.0);
  if (route.order) {
    // The empty hook from the park position to the pick: its pendulum, its height, its mass.
    RouteMove to_pick{"to_pick", "park", from->name, {}, crane.hook.mass_kg};
    to_pick.task.start_x_m = crane.park_position_m;
    to_pick.task.start_y_m = crane.bridge ? crane.bridge->park_position_m : 0.0;
    to_pick.task.start_cable_m = crane.park_cable_m;
    to_pick.task.target_x_m = from->x_m;
    to_pick.task.target_y_m = from->y_m;
    to_pick.task.target_cable_m = from->cable_m;
    to_pick.task.travel_cable_m = travel_cable_m;
    to_pick.task.load_height_m = crane.hook.height_m;
    to_pick.task.pendulum_offset_m = crane.hook.pendulum_offset_m;
    job.moves.push_back(to_pick);
  }
  // The load from the pick to the drop: the model's pendulum and payload.
  RouteMove carry{"carry", from->name, to->name, {}, job.config.model.payload_mass_kg};
  carry.task.start_x_m = from->x_m;
  carry.task.start_y_m = from->y_m;
  carry.task.start_cable_m = from->cable_m;
  carry.task.target_x_m = to->x_m;
  carry.task.target_y_m = to->y_m;
  carry.task.target_cable_m = to->cable_m;
  carry.task.travel_cable_m = travel_cable_m;
  carry.task.load_height_m = route.load_height_m.value_or(crane.load_height_m);
  carry.task.pendulum_offset_m = job.config.model.pendulum_offset_m;
  job.moves.push_back(carry);
  return job;
}

/// Plans every move of `job`; the first refusal is returned, its message naming the step of an order.
crane::Expected<std::vector<PlannedRoute>> plan_routes(const RouteJob& job) {
  std::vector<PlannedRoute> planned;
  for (const RouteMove& move : job.moves) {
    const auto start = std::chrono::steady_clock::now();
    auto route =
        crane::plan::plan_route(move.task, job.floor, job.limits, job.runway, job.settings, job.config.route);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!route) {
      crane::Error error = route.error();
      if (job.moves.size() > 1)
        error.message = move.step + " (" + move.from + " -> " + move.to + "): " + error.message;
      return error;
    }
    planned.push_back({std::move(route).value(), ms});
  }
  return planned;
}

/// A clearance for JSON: null when the load passes over no region.
json clearance_json(double clearance_m) {
  return std::isfinite(clearance_m) ? json(clearance_m) : json(nullptr);
}

/// The JSON of one planned move: the figures of a plan of coordinates that a route has (the legs'
/// objectives and evaluations summed, the largest peak swing and cruise speed), and the route's.
json route_json(const RouteJob& job, const RouteMove& move, const PlannedRoute& planned) {
  const crane::plan::RoutePlan& route = planned.route;
  json legs = json::array();
  double objective = 0.0, peak_swing = 0.0, cruise = 0.0;
  long evaluations = 0;
  for (const crane::plan::RouteLeg& leg : route.legs()) {
    const crane::plan::PlanarTask& t = leg.task;
    legs.push_back({{"start", {{"x_m", t.start_x_m}, {"y_m", t.start_y_m}}},
                    {"target", {{"x_m", t.target_x_m}, {"y_m", t.target_y_m}}},
                    {"cable_start_m", t.cable_start_m},
                    {"cable_travel_m", t.cable_travel_m},
                    {"cable_end_m", t.cable_end_m},
                    {"start_s", leg.start_s},
                    {"duration_s", leg.duration_s()},
                    {"objective", leg.plan.objective},
                    {"theta_max_rad", leg.plan.peak_swing_rad},
                    {"cruise_speed_mps", leg.plan.cruise_speed_mps},
                    {"k0", leg.plan.accel.k},
                    {"tf1_s", leg.trajectory.tf1_s()},
                    {"tf2_s", leg.trajectory.tf2_s()}});
    objective += leg.plan.objective;
    peak_swing = std::max(peak_swing, leg.plan.peak_swing_rad);
    cruise = std::max(cruise, leg.plan.cruise_speed_mps);
    evaluations += leg.plan.evaluations;
  }
  json waypoints = json::array();
  for (const auto& [x, y] : route.waypoints()) waypoints.push_back({{"x_m", x}, {"y_m", y}});
  const crane::plan::RouteTask& task = move.task;
  json task_json{{"from_location", move.from},
                 {"to_location", move.to},
                 {"from_m", task.start_x_m},
                 {"to_m", task.target_x_m},
                 {"cable_start_m", task.start_cable_m},
                 {"cable_travel_m", route.travel_cable_m()},
                 {"cable_end_m", task.target_cable_m},
                 {"load_height_m", task.load_height_m},
                 {"pendulum_offset_m", task.pendulum_offset_m},
                 {"payload_mass_kg", move.payload_mass_kg},
                 {"vmax_mps", job.limits.trolley_speed_max_mps},
                 {"alpha", job.settings.alpha}};
  if (job.runway) {
    task_json["from_y_m"] = task.start_y_m;
    task_json["to_y_m"] = task.target_y_m;
    task_json["bridge_vmax_mps"] = job.runway->bridge_speed_max_mps;
  }
  return json{{"feasible", true},
              {"step", move.step},
              {"crane_id", job.config.crane.id},
              {"objective", objective},
              {"duration_s", route.duration_s()},
              {"ttot_s", route.duration_s()},
              {"theta_max_rad", peak_swing},
              {"cruise_speed_mps", cruise},
              {"evaluations", evaluations},
              {"plan_time_ms", planned.plan_time_ms},
              {"legs", legs},
              {"waypoints", waypoints},
              {"travel_cable_m", route.travel_cable_m()},
              {"min_clearance_m", clearance_json(route.min_clearance_m())},
              {"clearance_m", job.floor.clearance_m},
              {"blended", route.blended()},
              {"stop_at_corners_duration_s", route.stop_at_corners_duration_s()},
              {"task", task_json}};
}

/// The report of a job between locations: one move's JSON as it is, or (--order) the moves in
/// "moves" and the order's totals (durations and plan times summed, the largest residual swing
/// and the smallest clearance of `worst` keys where the moves have them).
json job_json(const RouteJob& job, std::vector<json> moves) {
  if (moves.size() == 1) {
    moves.front().erase("step");
    return moves.front();
  }
  json j{{"feasible", true},
         {"crane_id", job.config.crane.id},
         {"order", {{"from_location", job.moves.back().from}, {"to_location", job.moves.back().to}}}};
  double duration = 0.0, plan_ms = 0.0;
  for (const json& m : moves) {
    duration += m["duration_s"].get<double>();
    plan_ms += m["plan_time_ms"].get<double>();
  }
  j["duration_s"] = duration;
  j["plan_time_ms"] = plan_ms;
  j["moves"] = std::move(moves);
  return j;
}

/// The region under the load's point (x, y): the highest top + clearance there, 0 over none [m].
double needed_height_m(const crane::plan::Floor& floor, double x_m, double y_m) {
  double needed = 0.0;
  for (const auto& r : floor.regions) {
    if (x_m >= r.x_min_m && x_m <= r.x_max_m && y_m >= r.y_min_m && y_m <= r.y_max_m) {
      needed = std::max(needed, r.top_m + floor.clearance_m);
    }
  }
  return needed;
}

/// The floor figure of a job between locations: the crane's reach, the regions and the
/// locations; the moves' load paths and heights are added by add_load().
struct FloorPlot {
  cranectl::plot::FloorFigure figure;
  const crane::plan::Floor* floor = nullptr;

  FloorPlot(const RouteJob& job, const std::string& title) : floor(&job.floor) {
    figure.title = title;
    const crane::config::CraneConfig& crane = job.config.crane;
    const auto& limits = crane.limits;
    double x_lo = limits.rail_min_m, x_hi = limits.rail_max_m;
    double y_lo = job.runway ? job.runway->runway_min_m : 0.0,
           y_hi = job.runway ? job.runway->runway_max_m : 0.0;
    // A reach without ends (a plant file that names none) is drawn around what stands on the floor.
    if (!std::isfinite(x_lo) || !std::isfinite(x_hi) || !std::isfinite(y_lo) || !std::isfinite(y_hi)) {
      double a = INFINITY, b = -INFINITY, c = INFINITY, d = -INFINITY;
      for (const auto& l : job.config.floor.locations)
        a = std::min(a, l.x_m), b = std::max(b, l.x_m), c = std::min(c, l.y_m), d = std::max(d, l.y_m);
      for (const auto& r : job.floor.regions)
        a = std::min(a, r.x_min_m), b = std::max(b, r.x_max_m), c = std::min(c, r.y_min_m),
        d = std::max(d, r.y_max_m);
      if (!std::isfinite(x_lo) || !std::isfinite(x_hi))
        x_lo = std::isfinite(a) ? a : 0.0, x_hi = std::isfinite(b) ? b : 1.0;
      if (!std::isfinite(y_lo) || !std::isfinite(y_hi))
        y_lo = std::isfinite(c) ? c : 0.0, y_hi = std::isfinite(d) ? d : 0.0;
    }
    figure.plan.reach = {"", x_lo, x_hi, y_lo, y_hi};
    // Each region as far as it lies within the reach and a margin round it (a region left
    // without y_m spans config::kAcrossRunwayM each way, across the runway).
    const double margin = 0.1 * std::max(x_hi - x_lo, y_hi - y_lo);
    for (const auto& r : job.floor.regions) {
      const cranectl::plot::Box box{r.name + " (top " + crane::text::number(r.top_m) + " m)",
                                    std::max(r.x_min_m, x_lo - margin), std::min(r.x_max_m, x_hi + margin),
                                    std::max(r.y_min_m, y_lo - margin), std::min(r.y_max_m, y_hi + margin)};
      if (box.x_min_m <= box.x_max_m && box.y_min_m <= box.y_max_m) figure.plan.regions.push_back(box);
    }
    for (const auto& l : job.config.floor.locations) figure.plan.marks.push_back({l.name, l.x_m, l.y_m});
    if (job.moves.front().from == "park") {
      figure.plan.marks.push_back(
          {"park", job.moves.front().task.start_x_m, job.moves.front().task.start_y_m});
    }
    figure.time_panel.y_label = "height above floor [m]";
  }

  /// One move's load (the load's lowest point, plan::load_point) from `samples`, its time from
  /// `t0_s`: its path on the floor (a line of its own), its height (on the line of the planned or
  /// the simulated load, the moves one after the other) and, when planned, the regions' top +
  /// clearance under it.
  void add_load(const std::string& title, const std::vector<crane::plan::PlanarSample>& samples, double t0_s,
                double load_height_m, bool planned) {
    if (samples.empty()) return;
    auto& series = figure.time_panel.series;
    if (series.empty()) {
      series = {{"load's lowest point, planned", {}, {}, true},
                {"load's lowest point, simulated", {}, {}, false},
                {"region top + clearance under the planned load", {}, {}, true}};
    }
    cranectl::plot::Path path{(planned ? "planned " : "simulated ") + title, {}, {}, planned};
    cranectl::plot::Series& height = series[planned ? 0 : 1];
    for (const auto& s : samples) {
      const crane::plan::LoadPoint p = crane::plan::load_point(s, floor->hoist_height_m, load_height_m);
      path.x_m.push_back(p.x_m);
      path.y_m.push_back(p.y_m);
      height.time_s.push_back(t0_s + s.time_s);
      height.value.push_back(p.bottom_m);
      if (planned) {
        series[2].time_s.push_back(t0_s + s.time_s);
        series[2].value.push_back(needed_height_m(*floor, p.x_m, p.y_m));
      }
    }
    figure.plan.paths.push_back(std::move(path));
  }

  /// The figure to draw: without series that have no points (a plan has no simulated load).
  const cranectl::plot::FloorFigure& done() {
    auto& series = figure.time_panel.series;
    std::erase_if(series, [](const cranectl::plot::Series& s) { return s.time_s.empty(); });
    return figure;
  }
};

std::string job_title(const std::string& command, const RouteJob& job) {
  return "cranectl " + command + ": " + (job.moves.size() > 1 ? "order " : "") + job.moves.back().from +
         " -> " + job.moves.back().to + ", crane " + job.config.crane.id;
}

/// Writes the planned moves as a CSV of a plan of coordinates on this crane, one move after the
/// other (an order's carry starts when its empty travel ends).
std::optional<crane::Error> write_route_csv(const std::string& file, const RouteJob& job,
                                            const std::vector<PlannedRoute>& planned, double rate_hz) {
  std::ofstream csv(file);
  if (!csv) return crane::Error{"io", "cannot write " + file};
  const bool bridge = job.runway.has_value();
  csv << (bridge ? "t,x,xd,xdd,L,Ld,theta,thetad,y,yd,ydd,theta_y,theta_yd\n"
                 : "t,x,xd,xdd,L,Ld,theta,thetad\n");
  double t0 = 0.0;
  for (std::size_t m = 0; m < planned.size(); ++m) {
    const auto samples = planned[m].route.samples(1.0 / rate_hz);
    // The second move's first sample is the first's last: written once.
    for (std::size_t i = m == 0 ? 0 : 1; i < samples.size(); ++i) {
      const auto& s = samples[i];
      if (bridge) {
        csv << csv_row({t0 + s.time_s, s.x_m, s.xd_mps, s.xdd_mps2, s.cable_m, s.cabled_mps, s.theta_x_rad,
                        s.theta_xd_radps, s.y_m, s.yd_mps, s.ydd_mps2, s.theta_y_rad, s.theta_yd_radps});
      } else {
        csv << csv_row({t0 + s.time_s, s.x_m, s.xd_mps, s.xdd_mps2, s.cable_m, s.cabled_mps, s.theta_x_rad,
                        s.theta_xd_radps});
      }
    }
    t0 += planned[m].route.duration_s();
  }
  return std::nullopt;
}

constexpr double kPlotPeriodS = 0.005;  // the planned routes sampled for a figure [s]

int plan_between_locations(const PlanOptions& options) {
  auto job = prepare_route(options.job, options.route);
  if (!job) return report_error(job.error(), prepare_error_code(job.error()));
  auto planned = plan_routes(*job);
  if (!planned) return report_error(planned.error(), kJobRejected);
  if (!options.csv_file.empty()) {
    if (auto error = write_route_csv(options.csv_file, *job, *planned, options.csv_rate_hz)) {
      return report_error(*error, kUsageError);
    }
  }
  std::vector<json> moves;
  FloorPlot plot(*job, job_title("plan", *job));
  double t0 = 0.0;
  for (std::size_t m = 0; m < planned->size(); ++m) {
    const RouteMove& move = job->moves[m];
    const crane::plan::RoutePlan& route = (*planned)[m].route;
    moves.push_back(route_json(*job, move, (*planned)[m]));
    if (!options.plot_file.empty()) {
      plot.add_load(move.step, route.samples(kPlotPeriodS), t0, move.task.load_height_m, true);
    }
    t0 += route.duration_s();
  }
  json j = job_json(*job, std::move(moves));
  return print_with_plot(j, plot.done(), options.plot_file);
}

int simulate_between_locations(const SimulateOptions& options) {
  for (const auto& [flag, given] : {std::pair{"--cancel-at", options.cancel_at_s.has_value()},
                                    std::pair{"--estop-at", options.estop_at_s.has_value()},
                                    std::pair{"--sensor-noise", options.crane.sensor_noise_rad > 0.0},
                                    std::pair{"--telemetry-delay", options.crane.telemetry_delay_s > 0.0}}) {
    if (given) {
      return report_error({"usage", std::string(flag) + ": not (yet) for a move between locations"},
                          kUsageError);
    }
  }
  auto job = prepare_route(options.job, options.route);
  if (!job) return report_error(job.error(), prepare_error_code(job.error()));
  auto planned = plan_routes(*job);
  if (!planned) return report_error(planned.error(), kJobRejected);
  const crane::config::PlantConfig& plant = job->config;
  auto controller = controller_for(plant, job->limits, options.controller);
  auto loop =
      controller ? loop_for(plant, options.crane, options.settle_s, options.sim_step_s) : controller.error();
  if (!controller || !loop) return report_error(controller ? loop.error() : controller.error(), kUsageError);
  if (controller->bridge && job->runway) controller->bridge->runway = *job->runway;
  const crane::sim::CraneParams load_crane = crane::config::true_crane(plant, options.crane.model_error);
  const auto bridge = crane::config::true_bridge(plant.crane, options.crane.model_error);

  // The simulated run as `simulate` writes one of coordinates on this crane, the moves one after
  // the other (an order's carry from the end of its empty travel's settle window).
  std::ofstream csv;
  if (!options.csv_file.empty()) {
    csv.open(options.csv_file);
    if (!csv) return report_error({"io", "cannot write " + options.csv_file}, kUsageError);
    csv << (job->runway ? "t,x_ref,x,xd_ref,xd,theta_ref,theta,L,force,y_ref,y,yd_ref,yd,theta_y_ref,theta_y,"
                          "bridge_force\n"
                        : "t,x_ref,x,xd_ref,xd,theta_ref,theta,L,force\n");
  }
  std::vector<json> moves;
  FloorPlot plot(*job, job_title("simulate", *job));
  double t0 = 0.0, residual = 0.0, measured_clearance = INFINITY;
  for (std::size_t m = 0; m < planned->size(); ++m) {
    const RouteMove& move = job->moves[m];
    const crane::plan::RoutePlan& route = (*planned)[m].route;
    // What swings: the load (the true crane's and the model's payload and pendulum), or the empty
    // hook (its mass and pendulum, in both).
    crane::sim::CraneParams crane = load_crane;
    crane::control::ControllerCoreSettings law = *controller;
    if (move.step == "to_pick") {
      crane.payload_mass_kg = law.pd.model.payload_mass_kg = plant.crane.hook.mass_kg;
      crane.pendulum_offset_m = law.pd.model.pendulum_offset_m = plant.crane.hook.pendulum_offset_m;
    }
    std::vector<crane::plan::PlanarSample> simulated;
    double next_plot_s = 0.0;
    const auto result = crane::control::run_route_closed_loop(
        route, law, crane, bridge, *loop, {job->floor, move.task.load_height_m},
        [&](const crane::control::PlanarClosedLoopRecord& r) {
          if (csv.is_open()) {
            if (job->runway) {
              csv << csv_row({t0 + r.time_s, r.ref.x_m, r.state.x_m, r.ref.xd_mps, r.state.xd_mps,
                              r.ref.theta_x_rad, r.state.theta_x_rad, r.state.cable_m, r.force_n, r.ref.y_m,
                              r.state.y_m, r.ref.yd_mps, r.state.yd_mps, r.ref.theta_y_rad,
                              r.state.theta_y_rad, r.bridge_force_n});
            } else {
              csv << csv_row({t0 + r.time_s, r.ref.x_m, r.state.x_m, r.ref.xd_mps, r.state.xd_mps,
                              r.ref.theta_x_rad, r.state.theta_x_rad, r.state.cable_m, r.force_n});
            }
          }
          if (options.plot_file.empty() || r.time_s < next_plot_s) return;
          next_plot_s = r.time_s + kPlotPeriodS;
          crane::plan::PlanarSample s;
          s.time_s = r.time_s;
          s.x_m = r.state.x_m;
          s.y_m = r.state.y_m;
          s.cable_m = r.state.cable_m;
          s.theta_x_rad = r.state.theta_x_rad;
          s.theta_y_rad = r.state.theta_y_rad;
          simulated.push_back(s);
        });
    json j = route_json(*job, move, (*planned)[m]);
    j["settle_s"] = loop->settle_s;
    j["payload_mass_kg"] = crane.payload_mass_kg;
    add_planar_figures(j, result);
    j["measured_min_clearance_m"] = clearance_json(result.min_clearance_m);
    j["measured_clears"] = !(result.min_clearance_m < job->floor.clearance_m);
    moves.push_back(std::move(j));
    residual = std::max(residual, result.residual_swing_deg);
    measured_clearance = std::min(measured_clearance, result.min_clearance_m);
    if (!options.plot_file.empty()) {
      plot.add_load(move.step, route.samples(kPlotPeriodS), t0, move.task.load_height_m, true);
      plot.add_load(move.step, simulated, t0, move.task.load_height_m, false);
    }
    t0 += route.duration_s() + loop->settle_s;
  }
  json j = job_json(*job, std::move(moves));
  j["controller"] = crane::control::to_string(controller->pd.mode);
  // The route's closed loop runs the tracking law alone: no core, so no swing feedback.
  j["law"] = controller->bridge ? "planar_pd" : "pd";
  j["true_crane"] = true_crane_json(options.crane);
  if (job->moves.size() > 1) {
    j["residual_swing_deg"] = residual;
    j["measured_min_clearance_m"] = clearance_json(measured_clearance);
    j["measured_clears"] = !(measured_clearance < job->floor.clearance_m);
  }
  return print_with_plot(j, plot.done(), options.plot_file);
}

}  // namespace

}  // namespace cranectl
