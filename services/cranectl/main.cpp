// cranectl: plan and simulate crane moves offline, and (with the DDS services running) submit,
// watch, query and cancel jobs.

#include <CLI/CLI.hpp>

#include "offline.h"
#if CRANECTL_WITH_DDS
#include "dds_commands.h"
#endif

int main(int argc, char** argv) {
  CLI::App app{"cranectl — swing-free overhead crane moves: plan, simulate, submit, watch"};
  app.require_subcommand(1);

  cranectl::PlanOptions plan;
  auto* plan_cmd = app.add_subcommand("plan", "Plan a move offline and print the plan as JSON");
  cranectl::add_job_flags(*plan_cmd, plan.job);
  plan_cmd->add_option("--csv", plan.csv_file, "Write the sampled trajectory to this CSV file");
  plan_cmd->add_option("--csv-rate", plan.csv_rate_hz, "CSV sample rate [Hz]")
      ->check(CLI::Range(1.0, 100000.0));

  cranectl::SimulateOptions sim;
  auto* sim_cmd = app.add_subcommand(
      "simulate", "Plan a move and track it with the controller on the simulated crane (offline)");
  cranectl::add_job_flags(*sim_cmd, sim.job);
  sim_cmd->add_option("--controller", sim.controller, "pd (PD only) or pd-ff (PD + feedforward); default: the plant's setting")
      ->check(CLI::IsMember({"pd", "pd-ff"}));
  sim_cmd->add_option("--settle", sim.settle_s, "Time simulated after the planned end [s]")
      ->check(CLI::Range(0.0, 3600.0));
  sim_cmd->add_option("--sim-step", sim.sim_step_s, "Integrator step [s]")->check(CLI::Range(1e-6, 0.01));
  sim_cmd->add_option("--csv", sim.csv_file, "Write the simulated run to this CSV file");

#if CRANECTL_WITH_DDS
  const auto run_dds = cranectl::add_dds_commands(app);
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // help text or the parse error, for people
    if (code == 0) return 0;
    cranectl::print_usage_error(e.what());
    return cranectl::kUsageError;
  }
  if (*plan_cmd) return cranectl::run_plan(plan);
  if (*sim_cmd) return cranectl::run_simulate(sim);
#if CRANECTL_WITH_DDS
  if (const int code = run_dds(); code >= 0) return code;
#endif
  return cranectl::kUsageError;
}
