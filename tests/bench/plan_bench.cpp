// Plan time of the paper's two tasks, an asymmetric job and a diagonal move (the default
// boundary search; target: median < 0.3 ms per symmetric plan, < 2 ms per asymmetric one, at the
// PSO's objective; the _Pso cases run the paper's PSO and finishing step for comparison), a route
// round a blocked region in the lab hall (stop at corners, and blended; target < 50 ms), plus
// the pieces a plan is made of and the offline closed loop.

#include <benchmark/benchmark.h>

#include <cmath>

#include "crane/control/closed_loop.h"
#include "crane/control/controller_core.h"
#include "crane/plan/stop_ramp.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/planner.h"
#include "crane/plan/route.h"
#include "paper_tasks.h"

namespace {

using namespace crane;

using Job = test::PaperTask;
Job experiment() { return test::experiment(); }
Job simulation() { return test::simulation(); }

Job asymmetric() {
  Job j = simulation();
  j.task.cable_end_m = 2.2;
  return j;
}

void run_plan(benchmark::State& state, const Job& job) {
  double objective = 0.0, evaluations = 0.0;
  for (auto _ : state) {
    auto plan = plan::plan_move(job.task, job.limits, job.settings);
    if (!plan) {
      state.SkipWithError(plan.error().message.c_str());
      return;
    }
    objective = plan->objective;
    evaluations = plan->evaluations;
    benchmark::DoNotOptimize(plan);
  }
  state.counters["objective"] = objective;
  state.counters["evaluations"] = evaluations;
}

void BM_PlanExperiment(benchmark::State& state) { run_plan(state, experiment()); }
void BM_PlanSimulation(benchmark::State& state) { run_plan(state, simulation()); }
void BM_PlanAsymmetric(benchmark::State& state) { run_plan(state, asymmetric()); }

Job with_pso(Job job) {
  job.settings.method = plan::PlannerMethod::kPso;
  return job;
}
void BM_PlanExperiment_Pso(benchmark::State& state) { run_plan(state, with_pso(experiment())); }
void BM_PlanAsymmetric_Pso(benchmark::State& state) { run_plan(state, with_pso(asymmetric())); }

/// The lab crane on a bridge (runway 0-1.5 m, 0.2 m/s): a diagonal move along the straight path.
void BM_PlanDiagonal(benchmark::State& state) {
  const Job lab = experiment();
  plan::PlanarTask task;
  task.start_x_m = 0.05;
  task.start_y_m = 0.1;
  task.target_x_m = 0.6;
  task.target_y_m = 1.0;
  task.cable_start_m = lab.task.cable_start_m;
  task.cable_travel_m = lab.task.cable_travel_m;
  task.cable_end_m = lab.task.cable_end_m;
  plan::CraneLimits trolley = lab.limits;
  trolley.rail_min_m = 0.0;
  trolley.rail_max_m = 1.0;
  const plan::RunwayLimits runway{0.0, 1.5, 0.2};
  double objective = 0.0, evaluations = 0.0;
  for (auto _ : state) {
    auto plan = plan::plan_path(task, trolley, runway, lab.settings);
    if (!plan) {
      state.SkipWithError(plan.error().message.c_str());
      return;
    }
    objective = plan->plan().objective;
    evaluations = plan->plan().evaluations;
    benchmark::DoNotOptimize(plan);
  }
  state.counters["objective"] = objective;
  state.counters["evaluations"] = evaluations;
}

void BM_RampSummary(benchmark::State& state) {
  const plan::RampShape shape{1.0, 4.2237, 1.0, 0.4, 0.4, 9.81};
  for (auto _ : state) benchmark::DoNotOptimize(plan::summarize_ramp(shape));
}

void BM_SignMargin(benchmark::State& state) {
  const plan::RampShape shape{1.0, 4.2237, 1.0, 0.4, 0.4, 9.81};
  for (auto _ : state) benchmark::DoNotOptimize(plan::sign_margin(shape));
}

void BM_ClosedLoopExperiment(benchmark::State& state) {
  const Job job = experiment();
  const auto plan = plan::plan_move(job.task, job.limits, job.settings);
  const auto trajectory = plan::make_trajectory(job.task, plan.value());
  control::ControllerSettings cs;
  cs.mode = control::ControlMode::kPdFf;
  const control::PdController controller(cs);
  control::ClosedLoopSettings loop;
  loop.settle_s = 3.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(control::run_closed_loop(trajectory, controller, cs.model, loop));
  }
  state.counters["sim_seconds_per_second"] =
      benchmark::Counter((trajectory.duration_s() + loop.settle_s) * state.iterations(), benchmark::Counter::kIsRate);
}

// The stop ramp of a cancel in the middle of the experiment's stage 1 (planned inside one control
// tick of the controller), and one control tick of the controller core while it tracks.
void BM_StopRampMidStageOne(benchmark::State& state) {
  const Job job = experiment();
  const auto plan = plan::plan_move(job.task, job.limits, job.settings);
  const auto trajectory = plan::make_trajectory(job.task, plan.value());
  const plan::StopStart start = plan::stop_start(trajectory.at(0.5 * trajectory.tf1_s()));
  for (auto _ : state) benchmark::DoNotOptimize(plan::StopRamp::plan(start, job.limits));
}

void BM_ControllerCoreStep(benchmark::State& state) {
  const Job job = experiment();
  const auto plan = plan::plan_move(job.task, job.limits, job.settings);
  const auto trajectory = plan::make_trajectory(job.task, plan.value());
  control::ControllerCoreSettings settings;
  settings.pd.mode = control::ControlMode::kPdFf;
  settings.limits = job.limits;
  control::ControllerCore core(settings);
  core.execute({"bench", trajectory});
  control::Measurement m;
  m.cable_m = 0.4;
  double now = 0.0;
  for (auto _ : state) {
    m.crane_time_s = m.received_s = now;
    benchmark::DoNotOptimize(core.step(now, m));
    now = std::fmod(now + 1e-3, 1.0);  // stays inside the move's stage 1 and cruise
  }
}

/// The lab hall (configs/lab-hall.yaml): the crane of configs/lab-crane-3d.yaml (rail 0-1 m,
/// runway 0-1.5 m, cable 0.2-0.8 m, trolley 0.3 m/s, bridge 0.2 m/s, hoist 0.3 m/s, swing limit
/// 0.2 rad), its hoist 1.2 m above the floor, the carry of a load 0.1 m high from bay-a (0.2, 0.2,
/// cable 0.8 m) to bay-b (0.2, 1.3, cable 0.7 m) round the machine (too tall, top 1.0 m) and over
/// or beside the pallets (top 0.3 m). Target: < 50 ms a route.
void run_route(benchmark::State& state, bool blend) {
  plan::CraneLimits trolley;
  trolley.rail_min_m = 0.0;
  trolley.rail_max_m = 1.0;
  trolley.cable_min_m = 0.2;
  trolley.cable_max_m = 0.8;
  trolley.trolley_speed_max_mps = 0.3;
  trolley.hoist_speed_max_mps = 0.3;
  trolley.swing_limit_rad = 0.2;
  const plan::RunwayLimits runway{0.0, 1.5, 0.2};
  plan::Floor floor;
  floor.hoist_height_m = 1.2;
  floor.clearance_m = 0.05;
  floor.regions = {{"pallets", 0.4, 0.6, 0.1, 0.4, 0.3}, {"machine", 0.0, 0.6, 0.6, 0.9, 1.0}};
  plan::RouteTask task;
  task.start_x_m = 0.2;
  task.start_y_m = 0.2;
  task.start_cable_m = 0.8;
  task.target_x_m = 0.2;
  task.target_y_m = 1.3;
  task.target_cable_m = 0.7;
  task.load_height_m = 0.1;
  plan::PlannerSettings planner;
  planner.alpha = 5.0;
  plan::RouteSettings settings;
  settings.blend_corners = blend;
  double duration = 0.0, stop_duration = 0.0, legs = 0.0, travel_cable = 0.0;
  for (auto _ : state) {
    auto route = plan::plan_route(task, floor, trolley, runway, planner, settings);
    if (!route) {
      state.SkipWithError(route.error().message.c_str());
      return;
    }
    duration = route->duration_s();
    stop_duration = route->stop_at_corners_duration_s();
    legs = static_cast<double>(route->legs().size());
    travel_cable = route->travel_cable_m();
    benchmark::DoNotOptimize(route);
  }
  state.counters["duration_s"] = duration;
  state.counters["stop_at_corners_s"] = stop_duration;
  state.counters["legs"] = legs;
  state.counters["travel_cable_m"] = travel_cable;
}
void BM_PlanRouteAroundRegion(benchmark::State& state) { run_route(state, false); }
void BM_PlanRouteAroundRegion_Blended(benchmark::State& state) { run_route(state, true); }

BENCHMARK(BM_PlanExperiment)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StopRampMidStageOne)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ControllerCoreStep)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlanSimulation)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanAsymmetric)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanDiagonal)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanExperiment_Pso)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanAsymmetric_Pso)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RampSummary)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SignMargin)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ClosedLoopExperiment)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanRouteAroundRegion)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanRouteAroundRegion_Blended)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
