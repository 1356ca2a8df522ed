#pragma once
// The offline subcommands of cranectl: `plan` and `simulate` run the core in this process,
// with no DDS. Both print one JSON object on stdout.

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace cranectl {

/// Job flags shared by plan, simulate and submit.
struct JobFlags {
  std::string config_file;               ///< empty: built-in defaults
  std::optional<double> from_m, to_m;    ///< x0, xtot
  std::optional<double> cable_start_m, cable_travel_m, cable_end_m;
  std::optional<double> vmax_mps, alpha;
  std::optional<long long> seed;
};

void add_job_flags(CLI::App& cmd, JobFlags& flags);

struct PlanOptions {
  JobFlags job;
  std::string csv_file;
  double csv_rate_hz = 1000.0;
};
int run_plan(const PlanOptions& options);

struct SimulateOptions {
  JobFlags job;
  std::string controller;  ///< "pd" or "pd-ff"; empty: as the plant's controller.feedforward says
  std::optional<double> settle_s;
  std::optional<double> sim_step_s;
  std::string csv_file;
};
int run_simulate(const SimulateOptions& options);

/// Prints a command-line error as the JSON error object every subcommand uses.
void print_usage_error(const std::string& message);

/// Exit codes of cranectl.
enum ExitCode : int {
  kOk = 0,
  kJobFailed = 1,     ///< the job ran and did not succeed (submit --wait)
  kJobRejected = 2,   ///< invalid or infeasible job
  kConfigError = 3,   ///< the plant configuration could not be loaded
  kUsageError = 4,
  kNoSystem = 5,      ///< DDS: the services could not be reached in time
};

}  // namespace cranectl
