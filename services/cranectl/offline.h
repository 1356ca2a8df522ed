#pragma once
// The offline subcommands of cranectl: `plan` and `simulate` run the core in this process,
// with no DDS. Both print one JSON object on stdout.
//
// A move between two named locations of the plant file (--from-location A --to-location B, the
// plant's floor: plan/route.h) is planned with plan::plan_route around and over the blocked
// regions; --order plans the whole transport order from the crane's park position: the empty
// travel to A (the hook's pendulum and height) and the carry A -> B (the load's). `simulate`
// tracks each move's route on the simulated crane (control::run_route_closed_loop) and reports
// the residual swing and the load's clearance measured on the simulated state; `--plot` draws
// the floor plan with the regions, the locations and the load's paths, and the load's lowest
// point against the regions' tops.

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "crane/config/plant_config.h"
#include "crane/util/exit_code.h"

namespace cranectl {

/// Job flags shared by plan, simulate and submit.
struct JobFlags {
  std::string config_file;               ///< empty: built-in defaults
  std::optional<double> from_m, to_m;    ///< x0, xtot
  /// y0, y1 on a crane with a bridge (default: the bridge's park position, and no bridge travel).
  std::optional<double> from_y_m, to_y_m;
  std::optional<double> cable_start_m, cable_travel_m, cable_end_m;
  std::optional<double> vmax_mps, alpha;
  std::optional<long long> seed;
};

void add_job_flags(CLI::App& cmd, JobFlags& flags);

/// A move between two locations of the plant file (plan and simulate), instead of --from/--to.
struct RouteFlags {
  std::string from_location, to_location;  ///< names in the plant file's `locations:`
  std::string crane_id;                    ///< the crane that moves (default: the plant's first)
  std::optional<double> load_height_m;     ///< default: the crane's load_height_m
  /// The whole transport order: the empty travel from the crane's park position to the pick
  /// location, then the carry.
  bool order = false;
  /// Stop at every corner of a route (default: the plant's planner.blend_corners).
  bool stop_at_corners = false;
  bool given() const { return !from_location.empty() || !to_location.empty(); }
};

void add_route_flags(CLI::App& cmd, RouteFlags& flags);

struct PlanOptions {
  JobFlags job;
  RouteFlags route;
  std::string csv_file;
  double csv_rate_hz = 1000.0;
  std::string plot_file;  ///< a move between locations: the floor plan and the load's height (gnuplot)
};
int run_plan(const PlanOptions& options);

/// The simulated crane against the controller's model (crane::config::true_crane), and what the
/// controller sees of it.
struct TrueCraneFlags {
  crane::config::ModelError model_error;
  double initial_swing_deg = 0.0;   ///< swing at the start of the move
  double sensor_noise_rad = 0.0;    ///< σ of white noise on the measured swing
  long long noise_seed = 1;
  double telemetry_delay_s = 0.0;   ///< age of the telemetry the controller sees
};

void add_true_crane_flags(CLI::App& cmd, TrueCraneFlags& flags);

struct SimulateOptions {
  JobFlags job;
  RouteFlags route;
  TrueCraneFlags crane;
  std::string controller;  ///< "pd", "pd-ff" or "pd-ff-swing"; empty: the plant's controller.mode
  std::string plot_file;   ///< draw the run (.png or .svg) with gnuplot
  std::optional<double> settle_s;
  std::optional<double> sim_step_s;
  std::optional<double> cancel_at_s;  ///< cancel the move this long after its start
  std::optional<double> estop_at_s;   ///< emergency-stop the crane this long after the move's start
  std::string csv_file;
};
int run_simulate(const SimulateOptions& options);

struct CompareOptions {
  JobFlags job;
  TrueCraneFlags crane;
  std::string controller;  ///< as for simulate
  std::string plot_file;
  std::optional<double> settle_s;
};
/// `cranectl compare`: the same job through the same simulator and controller as the direct
/// swing-constraint plan, a trapezoid and the ZV, ZVD and EI shapers of it.
int run_compare(const CompareOptions& options);

/// Prints a command-line error as the JSON error object every subcommand uses.
void print_usage_error(const std::string& message);

/// Exit codes of cranectl: crane::ExitCode (crane/util/exit_code.h), shared with crane_client.
using crane::ExitCode;
using enum crane::ExitCode;

}  // namespace cranectl
