// cranectl: plan and simulate crane moves offline, read the job history from the dispatcher's
// store, and (with the DDS services running) submit, watch, query and cancel jobs.

#include <CLI/CLI.hpp>

#include "history.h"
#include "locations.h"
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
  cranectl::add_route_flags(*plan_cmd, plan.route);
  plan_cmd->add_option("--csv", plan.csv_file, "Write the sampled trajectory to this CSV file");
  plan_cmd->add_option(
      "--plot", plan.plot_file,
      "A move between locations: draw the floor plan with the load's path, and its height, to this "
      ".png or .svg (gnuplot)");
  plan_cmd->add_option("--csv-rate", plan.csv_rate_hz, "CSV sample rate [Hz]")
      ->check(CLI::Range(1.0, 100000.0));

  cranectl::SimulateOptions sim;
  auto* sim_cmd = app.add_subcommand(
      "simulate", "Plan a move and track it with the controller on the simulated crane (offline)");
  cranectl::add_job_flags(*sim_cmd, sim.job);
  cranectl::add_route_flags(*sim_cmd, sim.route);
  sim_cmd->add_option("--controller", sim.controller,
                      "pd (PD only), pd-ff (PD + model feedforward) or pd-ff-swing (plus swing feedback); "
                      "default: the plant's controller.mode")
      ->check(CLI::IsMember({"pd", "pd-ff", "pd-ff-swing"}));
  cranectl::add_true_crane_flags(*sim_cmd, sim.crane);
  sim_cmd->add_option("--plot", sim.plot_file,
                      "Draw position, speed, swing and cable against time to this .png or .svg (gnuplot); a "
                      "move between locations: the floor plan with the load's paths, and its height");
  sim_cmd->add_option("--settle", sim.settle_s, "Time simulated after the planned end [s]")
      ->check(CLI::Range(0.0, 3600.0));
  sim_cmd->add_option("--sim-step", sim.sim_step_s, "Integrator step [s]")->check(CLI::Range(1e-6, 0.01));
  sim_cmd->add_option("--csv", sim.csv_file, "Write the simulated run to this CSV file");
  auto* cancel_at = sim_cmd->add_option("--cancel-at", sim.cancel_at_s,
                                        "Cancel the move this long after its start [s]: a swing-free stop")
                        ->check(CLI::Range(0.0, 86400.0));
  sim_cmd->add_option("--estop-at", sim.estop_at_s, "Emergency-stop the crane this long after the move's start [s]")
      ->check(CLI::Range(0.0, 86400.0))
      ->excludes(cancel_at);

  cranectl::CompareOptions cmp;
  auto* cmp_cmd = app.add_subcommand(
      "compare", "Run the job as direct-swing, trapezoid, zv, zvd and ei through the same simulated crane and controller");
  cranectl::add_job_flags(*cmp_cmd, cmp.job);
  cmp_cmd->add_option("--controller", cmp.controller, "pd, pd-ff or pd-ff-swing; default: the plant's controller.mode")
      ->check(CLI::IsMember({"pd", "pd-ff", "pd-ff-swing"}));
  cranectl::add_true_crane_flags(*cmp_cmd, cmp.crane);
  cmp_cmd->add_option("--settle", cmp.settle_s, "Time simulated after each method's planned end [s]")
      ->check(CLI::Range(0.0, 3600.0));
  cmp_cmd->add_option("--plot", cmp.plot_file, "Draw every method's swing and trolley speed to this .png or .svg");

  cranectl::HistoryOptions history;
  CLI::App* history_cmd = nullptr;
  cranectl::add_history_command(app, history, &history_cmd);
  const auto run_locations = cranectl::add_locations_command(app);

#if CRANECTL_WITH_DDS
  const auto run_dds = cranectl::add_dds_commands(app);
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // help text or the parse error, for people
    if (code == 0) return 0;
    cranectl::print_usage_error(e.what());
    return crane::kUsageError;
  }
  if (*plan_cmd) return cranectl::run_plan(plan);
  if (*sim_cmd) return cranectl::run_simulate(sim);
  if (*cmp_cmd) return cranectl::run_compare(cmp);
  if (*history_cmd) return cranectl::run_history(history);
  if (const int code = run_locations(); code >= 0) return code;
#if CRANECTL_WITH_DDS
  if (const int code = run_dds(); code >= 0) return code;
#endif
  return crane::kUsageError;
}
