// The planner: the paper's two tasks, optimality against a brute-force grid, degenerate jobs,
// invalid and infeasible jobs.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "crane/plan/planner.h"
#include "paper_tasks.h"

namespace crane::plan {
namespace {

Plan plan_ok(const test::PaperTask& p) {
  auto plan = plan_move(p.task, p.limits, p.settings);
  EXPECT_TRUE(plan.ok()) << (plan.ok() ? "" : plan.error().code + ": " + plan.error().message);
  return plan.ok() ? plan.value() : Plan{};
}

TEST(Planner, PaperExperimentIsReproducedWithAStrictlyFeasiblePlan) {
  const auto p = test::experiment();
  const Plan plan = plan_ok(p);
  const Trajectory trj = make_trajectory(p.task, plan);
  // Reported: ttot = 2.960 s, θmax = 0.068 rad (that solution breaks Vmax by ~2 %, see below).
  EXPECT_NEAR(plan.duration_s, 2.99, 0.01);
  EXPECT_NEAR(plan.peak_swing_rad, 0.068, 0.001);
  EXPECT_NEAR(trj.tf1_s(), 1.005, 0.03);
  EXPECT_LE(plan.cruise_speed_mps, 0.3);
  EXPECT_TRUE(check_trajectory(trj, p.limits).empty());
  // The optimum sits on two constraints at once: the speed limit and the sign condition.
  EXPECT_NEAR(plan.cruise_speed_mps, 0.3, 1e-5);
  EXPECT_NEAR(sign_margin(plan.accel), 0.0, 1e-4);
}

TEST(Planner, PaperSimulationIsReproducedWithAStrictlyFeasiblePlan) {
  const auto p = test::simulation();
  const Plan plan = plan_ok(p);
  // Reported: F = 12.31, ttot = 9.57 s, θmax = 0.11 rad (with k0 = 0.0084, not the printed
  // 0.084). That point runs ~1 % over Vmax; the strictly feasible optimum is a little above.
  EXPECT_GE(plan.objective, 12.31);
  EXPECT_LT(plan.objective, 12.31 * 1.01);
  EXPECT_NEAR(plan.duration_s, 9.57, 0.02 * 9.57);
  EXPECT_NEAR(plan.peak_swing_rad, 0.11, 0.1 * 0.11);
  EXPECT_NEAR(plan.cruise_speed_mps, 1.5, 1e-5);  // speed limit active
  EXPECT_TRUE(check_trajectory(make_trajectory(p.task, plan), p.limits).empty());
}

TEST(Planner, ThePapersReportedSolutionsBreakTheSpeedLimit) {
  const auto e = test::experiment();
  const Candidate exp = evaluate_candidate(e.task, e.limits, 5.0, 0.0, 1.005, 4.2237, std::nullopt, true);
  EXPECT_FALSE(exp.feasible);
  EXPECT_EQ(exp.violated, "speed_limit");
  EXPECT_GT(exp.cruise_speed_mps, 0.3 * 1.01);
  const auto s = test::simulation();
  const Candidate sim = evaluate_candidate(s.task, s.limits, 25.0, 0.0, 3.07, 0.0084, std::nullopt, true);
  EXPECT_FALSE(sim.feasible);
  EXPECT_EQ(sim.violated, "speed_limit");
  EXPECT_LT(sim.cruise_speed_mps, 1.5 * 1.02);
  EXPECT_NEAR(sim.objective, 12.31, 0.06);  // close to the reported F (the paper drops 2·L̇·θ̇)
}

// Brute force: a two-level grid over (T, k0) with the planner's own feasibility verdict.
double grid_optimum(const test::PaperTask& p) {
  const double g = p.limits.gravity_mps2;
  const double l_max = std::max({p.task.cable_start_m, p.task.cable_travel_m, p.task.cable_end_m});
  const double t_sign = std::sqrt(24.0 * l_max / g);
  const auto f = [&](double t, double k) {
    const Candidate c = evaluate_candidate(p.task, p.limits, p.settings.alpha, p.settings.strict_margin,
                                           t, k, std::nullopt, true);
    return c.feasible ? c.objective : INFINITY;
  };
  // k0 is gridded relative to the small-angle k that reaches Vmax, so every T gets resolution.
  const auto k_rel = [&](double t, double r) {
    return r * 140.0 * p.limits.trolley_speed_max_mps / (g * std::pow(t, 7));
  };
  double best = INFINITY, best_t = 0, best_r = 0;
  const double t_lo = 0.3 * t_sign, t_hi = 5.0 * t_sign;
  const int n = 150;
  for (int i = 0; i <= n; ++i) {
    const double t = t_lo + (t_hi - t_lo) * i / n;
    for (int j = 1; j <= n; ++j) {
      const double r = std::pow(10.0, -3.0 + 3.1 * j / n);  // 1e-3 … 1.26
      const double v = f(t, k_rel(t, r));
      if (v < best) { best = v; best_t = t; best_r = r; }
    }
  }
  // Two zooms, each ±2 cells around the best so far on a 100² grid: the optimum sits on the
  // speed limit, where F changes fast with k0, so the last zoom resolves k0 to ~1e-5.
  double dt = 2.0 * (t_hi - t_lo) / n;
  double dr = std::pow(10.0, 2.0 * 3.1 / n);
  for (int level = 0; level < 2; ++level) {
    const double t0 = best_t, r0 = best_r;
    for (int i = 0; i <= 100; ++i) {
      const double t = t0 - dt + 2.0 * dt * i / 100;
      for (int j = 0; j <= 100; ++j) {
        const double r = r0 / dr * std::pow(dr * dr, j / 100.0);
        const double v = f(t, k_rel(t, r));
        if (v < best) { best = v; best_t = t; best_r = r; }
      }
    }
    dt = 4.0 * dt / 100;
    dr = std::pow(dr, 4.0 / 100);
  }
  return best;
}

TEST(Planner, PsoWithFinishIsWithinATenthOfAPercentOfTheGridOptimum) {
  test::PaperTask shortmove = test::experiment();
  shortmove.task.target_m = 0.15;  // too short to reach Vmax: the cruise constraint binds
  test::PaperTask lowering = test::experiment();
  lowering.task = {0.9, 0.1, 0.3, 0.55, 0.3};  // backwards, paying out cable while travelling
  test::PaperTask low_alpha = test::simulation();
  low_alpha.settings.alpha = 2.0;
  for (const auto& p : {test::experiment(), test::simulation(), shortmove, lowering, low_alpha}) {
    const Plan plan = plan_ok(p);
    const double grid = grid_optimum(p);
    EXPECT_LT(std::abs(plan.objective - grid) / grid, 1e-3)
        << "task to " << p.task.target_m << ": plan F = " << plan.objective << ", grid F = " << grid;
  }
}

// A travel below a nanometre (a subnormal number from a trolley held at 1e-310 m, found by
// fuzz_job to keep the optimiser busy for seconds) is planned as no travel: hoist only.
TEST(Planner, SubnormalTravelIsPlannedAsHoistOnly) {
  CraneLimits limits;
  limits.trolley_speed_max_mps = 1.5;
  Task task{0.0, 3.5e-310, 2.0, 3.0, 1.5};
  EXPECT_FALSE(task.travels());
  const auto plan = plan_move(task, limits, PlannerSettings{});
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  EXPECT_EQ(plan->accel.k, 0.0) << "no swing: nothing travels";
  const Trajectory trajectory = make_trajectory(task, plan.value());
  EXPECT_EQ(trajectory.at(trajectory.duration_s()).x_m, 0.0);
  EXPECT_TRUE(check_trajectory(trajectory, limits).empty());
}

// A speed limit so small that the travel alone outlasts any move (fuzz_job: 1e-306 m/s) is
// refused before the search, which would otherwise crawl through durations of 1e306 s.
TEST(Planner, ATravelLongerThanTheLongestMoveIsRefusedAtOnce) {
  CraneLimits limits;
  limits.trolley_speed_max_mps = 2.8e-306;
  PlannerSettings settings;
  settings.alpha = 1e-307;
  const auto plan = plan_move(Task{0.0, 10.0, 3.0, 1.5, 2.2}, limits, settings);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, "move_too_long") << plan.error().message;
  settings.max_duration_s = 10.0;
  limits.trolley_speed_max_mps = 0.3;
  EXPECT_EQ(plan_move(Task{0.0, 10.0, 1.0, 1.0, 1.0}, limits, settings).error().code, "move_too_long")
      << "10 m at 0.3 m/s take at least 33 s";
}

TEST(Planner, IsReproducibleForASeed) {
  const auto p = test::simulation();
  EXPECT_EQ(plan_ok(p).objective, plan_ok(p).objective);
  auto other = p;
  other.settings.pso.seed = 12345;
  EXPECT_NEAR(plan_ok(other).objective, plan_ok(p).objective, 1e-4 * plan_ok(p).objective);
}

TEST(Planner, FinishingStepImprovesOnPsoAlone) {
  auto p = test::experiment();
  p.settings.method = PlannerMethod::kPso;  // the finishing step belongs to the PSO search
  const Plan finished = plan_ok(p);
  p.settings.finish = false;
  const Plan raw = plan_ok(p);
  EXPECT_LT(finished.objective, raw.objective);
  EXPECT_DOUBLE_EQ(finished.pso_objective, raw.pso_objective);
}

// ---- the boundary search against the paper's PSO ----

Plan plan_with(test::PaperTask p, PlannerMethod method) {
  p.settings.method = method;
  return plan_ok(p);
}

TEST(Planner, TheMethodSettingChoosesTheSearch) {
  const auto p = test::experiment();
  const Plan boundary = plan_with(p, PlannerMethod::kBoundary);
  const Plan pso = plan_with(p, PlannerMethod::kPso);
  EXPECT_EQ(boundary.method, PlannerMethod::kBoundary);
  EXPECT_EQ(pso.method, PlannerMethod::kPso);
  EXPECT_LT(boundary.evaluations * 4, pso.evaluations) << boundary.evaluations << " vs " << pso.evaluations;
  EXPECT_EQ(boundary.pso_objective, boundary.objective) << "no PSO ran";
  EXPECT_NE(pso.pso_objective, pso.objective) << "the finishing step improved on the swarm";
  EXPECT_EQ(PlannerSettings{}.method, PlannerMethod::kBoundary) << "the default";
}

// Every job of these tests, and more: the boundary search reaches the PSO's objective (or a
// better one) within 0.01 %, itself, without falling back to the PSO.
TEST(Planner, TheBoundarySearchReachesThePsosObjective) {
  std::vector<std::pair<std::string, test::PaperTask>> jobs;
  const auto add = [&](const std::string& name, const test::PaperTask& p) { jobs.emplace_back(name, p); };
  add("experiment (speed limit and sign condition)", test::experiment());
  add("simulation (speed limit)", test::simulation());
  auto p = test::simulation();
  p.task.cable_end_m = 2.2;
  add("asymmetric simulation, drop at 2.2 m", p);
  p = test::simulation();
  p.task = {0.0, 10.0, 1.5, 3.0, 1.5};
  add("lowering while travelling", p);
  p = test::simulation();
  p.task = {0.0, 10.0, 3.0, 1.5, 1.5};
  add("asymmetric, hoist in stage 1 only", p);
  p = test::experiment();
  p.task = {0.0, 0.6, 0.5, 0.35, 0.3};
  add("asymmetric lab job", p);
  p = test::experiment();
  p.task = {0.9, 0.1, 0.3, 0.55, 0.3};
  add("backwards, paying out cable", p);
  for (double target : {0.15, 0.05, 1e-6}) {
    p = test::experiment();
    p.task.target_m = target;
    add("short move to " + std::to_string(target) + " m (no cruise)", p);
  }
  p = test::experiment();
  p.task.start_m = 0.6;
  p.task.target_m = 0.0;
  add("experiment backwards", p);
  p = test::experiment();
  p.task.target_m = 1e5;
  add("a hundred kilometres (speed limit)", p);
  p = test::experiment();
  p.task = {0.0, 0.6, 50.0, 50.0, 50.0};
  add("50 m cable", p);
  p = test::simulation();
  p.settings.alpha = 2.0;
  add("simulation, alpha 2", p);
  p = test::simulation();
  p.limits.hoist_speed_max_mps = 0.5;
  add("simulation, slow hoist", p);
  p = test::simulation();
  p.limits.swing_limit_rad = 0.05;
  add("simulation, swing limit 0.05 rad", p);
  p = test::experiment();
  p.limits.swing_limit_rad = 0.03;
  add("experiment, swing limit 0.03 rad", p);
  for (double vmax : {0.1, 1.0, 10.0, 1e9}) {
    p = test::experiment();
    p.limits.trolley_speed_max_mps = vmax;
    add("experiment, Vmax " + std::to_string(vmax), p);
  }
  p = test::experiment();
  p.settings.alpha = 100.0;
  add("experiment, alpha 100", p);
  for (const auto& [name, job] : jobs) {
    const Plan boundary = plan_with(job, PlannerMethod::kBoundary);
    const Plan pso = plan_with(job, PlannerMethod::kPso);
    EXPECT_LE(boundary.objective, pso.objective * (1.0 + 1e-4))
        << name << ": boundary F = " << boundary.objective << ", PSO F = " << pso.objective;
    EXPECT_EQ(boundary.method, PlannerMethod::kBoundary) << name << ": fell back to the PSO";
    EXPECT_TRUE(check_trajectory(make_trajectory(job.task, boundary), job.limits).empty()) << name;
    std::printf("[ boundary ] %-48s F %.9g (PSO %.9g), %d evaluations (PSO %d)\n", name.c_str(),
                boundary.objective, pso.objective, boundary.evaluations, pso.evaluations);
  }
}

// ---- degenerate jobs ----

TEST(Planner, ZeroTravelIsAHoistOnlyMoveWithoutSwing) {
  auto p = test::experiment();
  p.task = {0.3, 0.3, 0.6, 0.25, 0.45};
  p.limits.hoist_speed_max_mps = 0.3;
  const Plan plan = plan_ok(p);
  const Trajectory trj = make_trajectory(p.task, plan);
  EXPECT_NEAR(trj.duration_s(), 1.875 * 0.15 / 0.3, 1e-5);
  for (double t = 0.0; t <= trj.duration_s(); t += 0.01) {
    const auto s = trj.at(t);
    EXPECT_EQ(s.x_m, 0.3);
    EXPECT_EQ(s.theta_rad, 0.0);
    EXPECT_EQ(s.xd_mps, 0.0);
  }
  EXPECT_NEAR(trj.at(trj.duration_s()).cable_m, 0.45, 1e-12);
  EXPECT_TRUE(check_trajectory(trj, p.limits).empty());

  p.task = {0.3, 0.3, 0.4, 0.4, 0.4};  // nothing to do at all
  EXPECT_EQ(plan_ok(p).duration_s, 0.0);
}

TEST(Planner, MoveTooShortForCruiseStaysBelowVmax) {
  auto p = test::experiment();
  p.task.target_m = 0.05;
  const Plan plan = plan_ok(p);
  const Trajectory trj = make_trajectory(p.task, plan);
  EXPECT_LT(plan.cruise_speed_mps, 0.3 * 0.9);
  EXPECT_NEAR(trj.tf2_s() - trj.tf1_s(), 0.0, 1e-3);  // (almost) no cruise: it is not worth it
  EXPECT_TRUE(check_trajectory(trj, p.limits).empty());
  EXPECT_NEAR(trj.at(trj.duration_s()).x_m, 0.05, 1e-9);
}

TEST(Planner, NegativeDirectionMirrorsThePositiveOne) {
  auto forward = test::experiment();
  auto backward = forward;
  backward.task.start_m = 0.6;
  backward.task.target_m = 0.0;
  const Plan f = plan_ok(forward), b = plan_ok(backward);
  EXPECT_NEAR(b.duration_s, f.duration_s, 1e-6);
  EXPECT_NEAR(b.peak_swing_rad, f.peak_swing_rad, 1e-6);
  const Trajectory trj = make_trajectory(backward.task, b);
  EXPECT_GT(trj.at(0.5).theta_rad, 0.0);  // payload trails on the +x side
  EXPECT_LT(trj.at(1.5).xd_mps, 0.0);
  EXPECT_TRUE(check_trajectory(trj, backward.limits).empty());
}

TEST(Planner, LoweringWhileTravelling) {
  auto p = test::simulation();
  p.task = {0.0, 10.0, 1.5, 3.0, 1.5};  // pay out to 3 m while accelerating, hoist back to set down
  const Plan plan = plan_ok(p);
  const Trajectory trj = make_trajectory(p.task, plan);
  EXPECT_TRUE(check_trajectory(trj, p.limits).empty());
  EXPECT_NEAR(trj.at(trj.tf1_s()).cable_m, 3.0, 1e-12);
  EXPECT_GT(trj.at(0.5 * trj.tf1_s()).cabled_mps, 0.0);
}

TEST(Planner, AHigherSpeedLimitNeverGivesAWorsePlan) {
  auto p = test::experiment();
  double previous = INFINITY;
  for (double vmax : {0.1, 0.3, 1.0, 10.0, 1e9}) {
    p.limits.trolley_speed_max_mps = vmax;
    const Plan plan = plan_ok(p);
    EXPECT_LE(plan.objective, previous * (1.0 + 1e-6)) << "Vmax = " << vmax;
    previous = plan.objective;
  }
}

TEST(Planner, TinyAndHugeJobsStillPlan) {
  auto p = test::experiment();
  p.task.target_m = 1e-6;  // a micrometre: the cruise constraint keeps k0 tiny
  EXPECT_NEAR(make_trajectory(p.task, plan_ok(p)).at(1e9).x_m, 1e-6, 1e-15);
  p.task.target_m = 1e5;   // a hundred kilometres at 0.3 m/s
  EXPECT_NEAR(plan_ok(p).duration_s, 1e5 / 0.3, 10.0);
  p.task = {0.0, 0.6, 50.0, 50.0, 50.0};  // a 50 m cable: T ≥ sqrt(24 L / g) ≈ 11 s
  EXPECT_GT(plan_ok(p).accel.duration_s, std::sqrt(24.0 * 50.0 / 9.81));
}

TEST(Planner, RespectsTheHoistSpeedLimit) {
  auto p = test::simulation();
  p.limits.hoist_speed_max_mps = 0.5;  // 1.5 m of lift needs T ≥ 5.6 s
  const Plan plan = plan_ok(p);
  EXPECT_GE(plan.accel.duration_s, 1.875 * 1.5 / 0.5);
  EXPECT_LE(plan.accel.peak_hoist_speed_mps(), 0.5);
}

// ---- invalid and infeasible jobs ----

TEST(Planner, InvalidJobsAreRejectedWithTheirReason) {
  const auto base = test::experiment();
  const auto code_of = [](test::PaperTask p) {
    auto plan = plan_move(p.task, p.limits, p.settings);
    return plan.ok() ? std::string("ok") : plan.error().code;
  };
  auto p = base;
  p.task.target_m = NAN;
  EXPECT_EQ(code_of(p), "not_finite");
  p = base;
  p.task.cable_travel_m = INFINITY;
  EXPECT_EQ(code_of(p), "not_finite");
  p = base;
  p.limits.rail_max_m = 0.5;
  EXPECT_EQ(code_of(p), "beyond_rail");
  p = base;
  p.task.cable_start_m = -0.1;
  EXPECT_EQ(code_of(p), "cable_out_of_range");
  p = base;
  p.limits.cable_max_m = 0.3;
  EXPECT_EQ(code_of(p), "cable_out_of_range");
  p = base;
  p.limits.trolley_speed_max_mps = 0.0;
  EXPECT_EQ(code_of(p), "bad_speed_limit");
  p = base;
  p.settings.alpha = -1.0;
  EXPECT_EQ(code_of(p), "bad_alpha");
}

TEST(Planner, InfeasibleJobSaysWhichConstraintCannotBeMet) {
  auto p = test::experiment();
  p.settings.tf1_max_s = 0.6;  // the sign condition needs T ≳ sqrt(24 L / g) ≈ 0.99 s
  p.settings.tf1_min_s = 0.3;
  auto plan = plan_move(p.task, p.limits, p.settings);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, "infeasible");
  EXPECT_NE(plan.error().message.find("sign_condition"), std::string::npos) << plan.error().message;
}

TEST(Planner, OverridesAreCheckedAgainstTheCrane) {
  CraneLimits limits;
  limits.trolley_speed_max_mps = 0.3;
  PlannerSettings settings;
  JobOverrides too_fast;
  too_fast.vmax_mps = 0.5;
  auto error = apply_overrides(too_fast, limits, settings, true);
  ASSERT_TRUE(error);
  EXPECT_EQ(error->code, "bad_speed_limit");
  EXPECT_FALSE(apply_overrides(too_fast, limits, settings, false));
  EXPECT_EQ(limits.trolley_speed_max_mps, 0.5);
  JobOverrides bad_alpha;
  bad_alpha.alpha = NAN;
  EXPECT_EQ(apply_overrides(bad_alpha, limits, settings, true)->code, "bad_alpha");
}

}  // namespace
}  // namespace crane::plan
