// The swing-free stop ramp: boundary conditions, the exact model along the ramp, the sign
// condition (no reversal), the speed limit, the paper's two tasks cancelled at various times,
// degenerate starts, and a closed loop in which the simulated payload must actually stop
// without swing.

#include "crane/plan/stop_ramp.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <numbers>
#include <random>

#include "crane/control/pd_controller.h"
#include "crane/model/kinematics.h"
#include "crane/plan/planner.h"
#include "crane/sim/crane_dynamics.h"
#include "paper_tasks.h"

namespace crane::plan {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

double pendulum_period_s(double cable_m, double g = 9.81) {
  return 2.0 * std::numbers::pi * std::sqrt(cable_m / g);
}

struct PlannedTask {
  test::PaperTask paper;
  Trajectory trajectory;
};

PlannedTask planned(const test::PaperTask& p) {
  auto plan = plan_move(p.task, p.limits, p.settings);
  EXPECT_TRUE(plan.ok()) << (plan.ok() ? "" : plan.error().code + ": " + plan.error().message);
  return {p, make_trajectory(p.task, plan.value())};
}

const PlannedTask& lab() {
  static const PlannedTask t = planned(test::experiment());
  return t;
}

const PlannedTask& hoisting() {
  static const PlannedTask t = planned(test::simulation());
  return t;
}

StopRamp stop_ok(const StopStart& start, const CraneLimits& limits) {
  auto stop = StopRamp::plan(start, limits);
  EXPECT_TRUE(stop.ok()) << (stop.ok() ? "" : stop.error().code + ": " + stop.error().message);
  return stop.ok() ? stop.value() : StopRamp{};
}

/// Every property a stop ramp promises, checked by dense evaluation.
void expect_valid_stop(const StopRamp& stop, const StopStart& s, const CraneLimits& limits) {
  const double ts = stop.duration_s();
  ASSERT_GT(ts, 0.0);
  const double g = limits.gravity_mps2;
  // Boundary conditions at 0: the running reference continues.
  const auto first = stop.at(0.0);
  EXPECT_EQ(first.time_s, 0.0);
  EXPECT_NEAR(first.x_m, s.x_m, 1e-9);
  EXPECT_NEAR(first.xd_mps, s.xd_mps, 1e-9);
  EXPECT_NEAR(first.theta_rad, s.theta_rad, 1e-9);
  EXPECT_NEAR(first.thetad_radps, s.thetad_radps, 1e-9);
  EXPECT_NEAR(first.thetadd_radps2, s.thetadd_radps2, 1e-8);
  EXPECT_NEAR(first.cable_m, s.cable_m, 1e-9);
  EXPECT_NEAR(first.cabled_mps, s.cabled_mps, 1e-9);
  EXPECT_NEAR(first.cabledd_mps2, s.cabledd_mps2, 1e-8);
  EXPECT_NEAR(first.xdd_mps2,
              model::trolley_acceleration({s.theta_rad, s.thetad_radps, s.thetadd_radps2},
                                          {s.cable_m, s.cabled_mps, s.cabledd_mps2}, g),
              1e-8);
  // At Ts: at rest, no swing.
  const auto last = stop.at(ts);
  EXPECT_EQ(last.time_s, ts);
  EXPECT_NEAR(last.xd_mps, 0.0, 1e-6);
  EXPECT_NEAR(last.xd_mps, 0.0, 1e-9);  // the solve is much better than the brief asks
  EXPECT_NEAR(last.xdd_mps2, 0.0, 1e-6);
  EXPECT_NEAR(last.theta_rad, 0.0, 1e-6);
  EXPECT_NEAR(last.thetad_radps, 0.0, 1e-6);
  EXPECT_NEAR(last.thetadd_radps2, 0.0, 1e-6);
  EXPECT_NEAR(last.cabled_mps, 0.0, 1e-6);
  EXPECT_NEAR(last.cabledd_mps2, 0.0, 1e-6);
  EXPECT_DOUBLE_EQ(last.x_m, stop.stop_position_m());
  EXPECT_DOUBLE_EQ(last.cable_m, stop.end_cable_m());
  // Clamped beyond the ends.
  EXPECT_EQ(stop.at(ts + 5.0).x_m, last.x_m);
  EXPECT_EQ(stop.at(-1.0).x_m, first.x_m);

  // Along the ramp: the exact model, derivatives consistent, the sign condition, the limits.
  const double d = stop.direction();
  const int n = 2000;
  double max_accel = 0.0;
  for (int i = 0; i <= n; ++i) max_accel = std::max(max_accel, std::abs(stop.at(ts * i / n).xdd_mps2));
  bool decelerating = false;
  double worst_late_push = 0.0, worst_backward = 0.0, max_speed = 0.0, max_swing = 0.0, max_hoist = 0.0;
  double max_residual = 0.0, max_fd_speed = 0.0, max_fd_accel = 0.0;
  const double h = 1e-5;
  for (int i = 0; i <= n; ++i) {
    const double tau = ts * i / n;
    const auto r = stop.at(tau);
    max_residual = std::max(max_residual, std::abs(model::kinematic_residual(
                                              r.xdd_mps2, {r.theta_rad, r.thetad_radps, r.thetadd_radps2},
                                              {r.cable_m, r.cabled_mps, r.cabledd_mps2}, g)));
    if (i > 0 && i < n && i % 10 == 0) {
      const auto lo = stop.at(tau - h), hi = stop.at(tau + h);
      max_fd_speed = std::max(max_fd_speed, std::abs((hi.x_m - lo.x_m) / (2 * h) - r.xd_mps));
      max_fd_accel = std::max(max_fd_accel, std::abs((hi.xd_mps - lo.xd_mps) / (2 * h) - r.xdd_mps2));
    }
    // A dip below zero of less than 1e-6 of the peak is not a sign change (see stop_ramp.cpp).
    if (d * r.xdd_mps2 < -2e-6 * max_accel) decelerating = true;
    if (decelerating) worst_late_push = std::max(worst_late_push, d * r.xdd_mps2);
    worst_backward = std::min(worst_backward, d * r.xd_mps);
    max_speed = std::max(max_speed, std::abs(r.xd_mps));
    max_swing = std::max(max_swing, std::abs(r.theta_rad));
    max_hoist = std::max(max_hoist, std::abs(r.cabled_mps));
  }
  EXPECT_LT(max_residual, 1e-9);
  EXPECT_LT(max_fd_speed, 1e-7);
  EXPECT_LT(max_fd_accel, 1e-6);
  EXPECT_TRUE(decelerating);
  EXPECT_LE(worst_late_push, 1e-9 * max_accel) << "ẍ turns back along the travel after decelerating";
  EXPECT_GE(worst_backward, -1e-9) << "the trolley reverses";
  EXPECT_LE(max_speed, stop.peak_speed_mps() + 1e-9);
  EXPECT_LE(max_swing, stop.peak_swing_rad() + 1e-10);
  EXPECT_LE(max_hoist, stop.peak_hoist_speed_mps() + 1e-9);
  if (stop.fit() == StopFit::kStrict) {
    EXPECT_LE(max_speed, limits.trolley_speed_max_mps);
    EXPECT_LE(max_swing, limits.swing_limit_rad);
    EXPECT_LE(max_hoist, limits.hoist_speed_max_mps);
    EXPECT_LE(stop.bound_excess(), 1.0);
  }
  EXPECT_GE(d * (stop.stop_position_m() - s.x_m), 0.0);
}

// ---- Closed loop ---------------------------------------------------------------------------------

struct StopOutcome {
  double residual_swing_deg = 0.0;  ///< max |θ| over [tc + Ts, tc + Ts + 2 P]
  double max_speed_late_mps = 0.0;  ///< max |ẋ| over [tc + Ts + P, tc + Ts + 2 P]
  double max_swing_deg = 0.0;       ///< max |θ| over the whole run
  double stop_error_mm = 0.0;       ///< |x − x(Ts)| at the end
};

/// PD 700/200 with feedforward on the simulated crane: the plan up to `cancel_s`, then the stop.
StopOutcome run_cancelled(const Trajectory& trj, double cancel_s, const StopRamp& stop,
                          const sim::CraneParams& crane) {
  control::ControllerSettings cs;
  cs.gains = {700.0, 200.0};
  cs.mode = control::ControlMode::kPdFf;
  cs.model = crane;
  const control::PdController controller(cs);
  sim::CraneState initial;
  initial.x_m = trj.task().start_m;
  initial.cable_m = trj.task().cable_start_m;
  sim::CraneSimulator simulator(crane, initial);
  const double period = 1e-3;
  const double p = pendulum_period_s(stop.end_cable_m(), crane.gravity_mps2);
  const double end_of_stop = cancel_s + stop.duration_s();
  StopOutcome out;
  const long ticks = std::lround((end_of_stop + 2.0 * p) / period);
  for (long i = 0; i <= ticks; ++i) {
    const double t = i * period;
    const TrajectorySample ref = t < cancel_s ? trj.at(t) : stop.at(t - cancel_s);
    const auto& s = simulator.state();
    const double swing_deg = std::abs(s.theta_rad) * kDeg;
    out.max_swing_deg = std::max(out.max_swing_deg, swing_deg);
    if (t >= end_of_stop) out.residual_swing_deg = std::max(out.residual_swing_deg, swing_deg);
    if (t >= end_of_stop + p) out.max_speed_late_mps = std::max(out.max_speed_late_mps, std::abs(s.xd_mps));
    simulator.advance(controller.update(ref, s.x_m, s.xd_mps),
                      {ref.cable_m, ref.cabled_mps, ref.cabledd_mps2}, period, 2.5e-4);
  }
  out.stop_error_mm = std::abs(simulator.state().x_m - stop.stop_position_m()) * 1e3;
  return out;
}

// ---- Tests ---------------------------------------------------------------------------------------

TEST(StopRamp, CancelsOfTheLabCraneStopWithinTheDecelerationTimePlusOnePeriod) {
  const auto& [paper, trj] = lab();
  const double t3 = trj.duration_s() - trj.tf2_s();
  const double period = pendulum_period_s(0.4);
  const double cancels[] = {0.25 * trj.tf1_s(), 0.5 * trj.tf1_s(), 0.75 * trj.tf1_s(),
                            0.5 * (trj.tf1_s() + trj.tf2_s())};
  for (double tc : cancels) {
    SCOPED_TRACE("cancel at " + std::to_string(tc) + " s");
    const StopStart start = stop_start(trj.at(tc));
    const StopRamp stop = stop_ok(start, paper.limits);
    expect_valid_stop(stop, start, paper.limits);
    EXPECT_EQ(stop.fit(), StopFit::kStrict);
    EXPECT_EQ(stop.direction(), 1.0);
    EXPECT_LE(stop.duration_s(), t3 + period);
    // Stops short of where the plan would have gone.
    EXPECT_LT(stop.stop_position_m(), paper.task.target_m);
    std::printf(
        "[ lab cancel ] tc = %.4f s (tf1 %.4f): Ts = %.4f s (stage 3 %.4f s), stop at %.4f m, "
        "peak speed %.4f m/s, peak swing %.4f rad, %d trials\n",
        tc, trj.tf1_s(), stop.duration_s(), t3, stop.stop_position_m(), stop.peak_speed_mps(),
        stop.peak_swing_rad(), stop.evaluations());
  }
}

TEST(StopRamp, ACruiseStartGivesTheMirroredStageThreeRamp) {
  const auto& [paper, trj] = lab();
  const double tc = 0.5 * (trj.tf1_s() + trj.tf2_s());
  const StopRamp stop = stop_ok(stop_start(trj.at(tc)), paper.limits);
  // The shortest cruise stop sits on the sign condition, g T² = 24 L (small angle), like the
  // plan's own stage 3 (whose duration is a little longer because its T is set by F).
  EXPECT_NEAR(stop.duration_s(), std::sqrt(24.0 * 0.4 / 9.81), 0.01);
  EXPECT_LE(stop.duration_s(), trj.duration_s() - trj.tf2_s() + 1e-9);
  // A pure bump: θs = C u³(1 − u)³ with C > 0 for forward travel; peak at Ts/2.
  const auto mid = stop.at(0.5 * stop.duration_s());
  EXPECT_GT(mid.theta_rad, 0.0);
  EXPECT_NEAR(stop.peak_swing_rad(), mid.theta_rad, 1e-9);
  EXPECT_NEAR(stop.peak_speed_mps(), std::abs(trj.cruise_speed_mps()), 1e-12);
  // The speed falls monotonically from the first instant.
  double prev = stop.at(0.0).xd_mps;
  for (int i = 1; i <= 200; ++i) {
    const double v = stop.at(stop.duration_s() * i / 200).xd_mps;
    EXPECT_LE(v, prev + 1e-12);
    prev = v;
  }
}

TEST(StopRamp, AStageOneCancelRisesBrieflyThenFallsWithinTheSpeedLimit) {
  const auto& [paper, trj] = lab();
  const StopStart start = stop_start(trj.at(0.5 * trj.tf1_s()));
  ASSERT_GT(trj.at(0.5 * trj.tf1_s()).xdd_mps2, 0.0);  // still accelerating when the cancel comes
  const StopRamp stop = stop_ok(start, paper.limits);
  EXPECT_GT(stop.peak_speed_mps(), start.xd_mps);
  EXPECT_LE(stop.peak_speed_mps(), paper.limits.trolley_speed_max_mps);
  EXPECT_GT(stop.at(0.05).xdd_mps2, 0.0);
  EXPECT_LT(stop.at(0.9 * stop.duration_s()).xdd_mps2, 0.0);
}

TEST(StopRamp, LateStageOneCancelsStillFitUnderTheSpeedLimit) {
  const auto& [paper, trj] = lab();
  // Near tf1 the reference is at almost Vmax and still accelerating (ẍ > 0, continuous), so the
  // speed must rise a little before it can fall. The plan's own margin below Vmax leaves room,
  // but only in a narrow window of durations (the sign condition wants Ts above a value, the speed
  // bound below one a few per cent larger, less as tc → tf1): the search must not step over it.
  for (double f : {0.9, 0.99, 0.999, 0.9999}) {
    SCOPED_TRACE("cancel at " + std::to_string(f) + " tf1");
    const StopStart start = stop_start(trj.at(f * trj.tf1_s()));
    const StopRamp stop = stop_ok(start, paper.limits);
    expect_valid_stop(stop, start, paper.limits);
    EXPECT_EQ(stop.fit(), StopFit::kStrict);
    EXPECT_GT(stop.peak_speed_mps(), start.xd_mps);
    EXPECT_LE(stop.peak_speed_mps(), paper.limits.trolley_speed_max_mps);
    EXPECT_LE(stop.duration_s(), trj.duration_s() - trj.tf2_s() + pendulum_period_s(0.4));
    std::printf("[ late cancel ] tc = %.4f tf1: Ts = %.4f s, peak speed %.7f m/s (start %.7f), %d trials\n",
                f, stop.duration_s(), stop.peak_speed_mps(), start.xd_mps, stop.evaluations());
  }
}

TEST(StopRamp, AStartAtFullSpeedStillAcceleratingRelaxesTheSpeedBoundMinimally) {
  const auto& [paper, trj] = lab();
  // The swing of mid stage 1 at Vmax: ẍ(0) > 0 and continuous, so any stop must overshoot Vmax.
  StopStart start = stop_start(trj.at(0.75 * trj.tf1_s()));
  start.xd_mps = paper.limits.trolley_speed_max_mps;
  const StopRamp stop = stop_ok(start, paper.limits);
  expect_valid_stop(stop, start, paper.limits);
  EXPECT_EQ(stop.fit(), StopFit::kRelaxedBounds);
  EXPECT_GT(stop.peak_speed_mps(), paper.limits.trolley_speed_max_mps);
  EXPECT_NEAR(stop.bound_excess(), stop.peak_speed_mps() / paper.limits.trolley_speed_max_mps, 1e-12);
  // The overshoot is small: about what the speed gains while ẍ(0) > 0 is turned round.
  EXPECT_LT(stop.bound_excess(), 1.05);
  std::printf(
      "[ relaxed ] start at Vmax with the swing of 0.75 tf1: Ts = %.4f s, peak speed %.6f m/s "
      "(bound excess %.3g), %d trials\n",
      stop.duration_s(), stop.peak_speed_mps(), stop.bound_excess() - 1.0, stop.evaluations());
}

TEST(StopRamp, HoistingCancelMidStageOneBringsTrolleyAndHoistToRestTogether) {
  const auto& [paper, trj] = hoisting();
  const double tc = 0.5 * trj.tf1_s();
  const StopStart start = stop_start(trj.at(tc));
  ASSERT_LT(start.cabled_mps, -0.5);  // lifting fast
  const StopRamp stop = stop_ok(start, paper.limits);
  expect_valid_stop(stop, start, paper.limits);
  EXPECT_EQ(stop.fit(), StopFit::kStrict);
  // The hoist coasts on upwards and stops within the cable range.
  EXPECT_LT(stop.end_cable_m(), start.cable_m);
  EXPECT_GT(stop.end_cable_m(), 0.25 * start.cable_m);
  EXPECT_LE(stop.peak_hoist_speed_mps(), paper.limits.hoist_speed_max_mps);
  EXPECT_LE(stop.duration_s(), trj.duration_s() - trj.tf2_s() + pendulum_period_s(start.cable_m));
  std::printf(
      "[ hoisting cancel ] tc = %.4f s: Ts = %.4f s (stage 3 %.4f s), cable %.4f -> %.4f m, "
      "peak swing %.4f rad, peak hoist %.4f m/s\n",
      tc, stop.duration_s(), trj.duration_s() - trj.tf2_s(), start.cable_m, stop.end_cable_m(),
      stop.peak_swing_rad(), stop.peak_hoist_speed_mps());
}

TEST(StopRamp, StageThreeCancelsStopNoLaterThanThePlan) {
  // Already decelerating: the rest of the plan is itself a stop ramp (its swing is the degree-6
  // polynomial with the same end conditions), so the stop takes at most the time left.
  for (const PlannedTask* planned_task : {&lab(), &hoisting()}) {
    const auto& [paper, trj] = *planned_task;
    const double t3 = trj.duration_s() - trj.tf2_s();
    for (double f : {0.1, 0.5, 0.9}) {
      SCOPED_TRACE("cancel at " + std::to_string(f) + " of stage 3, task to " +
                   std::to_string(paper.task.target_m));
      const double tc = trj.tf2_s() + f * t3;
      const StopStart start = stop_start(trj.at(tc));
      const StopRamp stop = stop_ok(start, paper.limits);
      expect_valid_stop(stop, start, paper.limits);
      EXPECT_EQ(stop.fit(), StopFit::kStrict);
      EXPECT_LE(stop.duration_s(), trj.duration_s() - tc + 1e-9);
      EXPECT_LE(stop.stop_position_m(), paper.task.target_m + 1e-9);
      // A lowering hoist goes on to the plan's set-down cable.
      EXPECT_NEAR(stop.end_cable_m(), paper.task.cable_end_m, 1e-9);
      std::printf("[ stage-3 cancel ] %.1f of stage 3: Ts = %.4f s, time left in the plan %.4f s\n", f,
                  stop.duration_s(), trj.duration_s() - tc);
    }
  }
}

TEST(StopRamp, AnAcceleratingHoistIsStoppedEarlyRatherThanOverrunItsSpeedLimit) {
  // The paper's simulation task with a hoist limit just above the plan's peak hoist speed: a
  // cancel early in stage 1, the hoist still speeding up, cannot coast for the whole stop.
  test::PaperTask p = test::simulation();
  p.limits.hoist_speed_max_mps = 1.0;
  const PlannedTask planned_task = planned(p);
  const auto& trj = planned_task.trajectory;
  const StopStart start = stop_start(trj.at(0.3 * trj.tf1_s()));
  ASSERT_GT(start.cabled_mps * start.cabledd_mps2, 1e-3);  // |L̇| still rising
  const StopRamp stop = stop_ok(start, p.limits);
  expect_valid_stop(stop, start, p.limits);
  EXPECT_EQ(stop.fit(), StopFit::kStrict);
  EXPECT_LE(stop.peak_hoist_speed_mps(), p.limits.hoist_speed_max_mps);
  EXPECT_LT(stop.hoist_stop_s(), stop.duration_s());
  EXPECT_EQ(stop.at(0.5 * (stop.hoist_stop_s() + stop.duration_s())).cabled_mps, 0.0);
  std::printf("[ hoist stopped early ] Ts = %.4f s, hoist at rest after %.4f s, peak hoist %.4f m/s\n",
              stop.duration_s(), stop.hoist_stop_s(), stop.peak_hoist_speed_mps());
}

TEST(StopRamp, RandomPlannedMovesCancelledAnywhereGetAStrictStop) {
  std::mt19937_64 rng(20140411);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int cancels = 0;
  for (int job = 0; job < 6; ++job) {
    test::PaperTask p;
    p.task.start_m = 1.0;
    p.task.target_m = 1.0 + (job % 2 ? -1.0 : 1.0) * (0.3 + 8.0 * u(rng));
    p.task.cable_start_m = 0.4 + 3.0 * u(rng);
    p.task.cable_travel_m = job % 3 == 0 ? p.task.cable_start_m : 0.4 + 3.0 * u(rng);
    p.task.cable_end_m = job % 3 == 1 ? p.task.cable_start_m : 0.4 + 3.0 * u(rng);
    p.limits.trolley_speed_max_mps = 0.3 + 1.5 * u(rng);
    p.limits.hoist_speed_max_mps = 1.0;
    p.limits.swing_limit_rad = 0.3;
    p.settings.alpha = 5.0 + 20.0 * u(rng);
    const PlannedTask planned_task = planned(p);
    const auto& trj = planned_task.trajectory;
    for (int k = 0; k < 12; ++k) {
      const double tc = trj.duration_s() * u(rng);
      SCOPED_TRACE("job " + std::to_string(job) + ", cancel at " + std::to_string(tc) + " s of " +
                   std::to_string(trj.duration_s()));
      const StopStart start = stop_start(trj.at(tc));
      const StopRamp stop = stop_ok(start, p.limits);
      expect_valid_stop(stop, start, p.limits);
      EXPECT_EQ(stop.fit(), StopFit::kStrict);
      const double period = pendulum_period_s(std::max(start.cable_m, stop.end_cable_m()));
      EXPECT_LE(stop.duration_s(), trj.duration_s() - trj.tf2_s() + period);
      EXPECT_LE(trj.task().direction() * (stop.stop_position_m() - p.task.target_m), 1e-9);
      ++cancels;
    }
  }
  EXPECT_EQ(cancels, 72);
}

TEST(StopRamp, NegativeDirectionMirrorsThePositiveOne) {
  test::PaperTask back = test::experiment();
  back.task.start_m = 0.6;
  back.task.target_m = 0.0;
  const PlannedTask planned_back = planned(back);
  const double tc = 0.5 * planned_back.trajectory.tf1_s();
  const StopStart start = stop_start(planned_back.trajectory.at(tc));
  ASSERT_LT(start.xd_mps, 0.0);
  const StopRamp stop = stop_ok(start, back.limits);
  expect_valid_stop(stop, start, back.limits);
  EXPECT_EQ(stop.direction(), -1.0);
  EXPECT_LT(stop.stop_position_m(), start.x_m);
  // Same as the forward cancel, mirrored.
  const auto& fwd = lab().trajectory;
  const StopRamp forward = stop_ok(stop_start(fwd.at(0.5 * fwd.tf1_s())), lab().paper.limits);
  EXPECT_NEAR(stop.duration_s(), forward.duration_s(), 1e-6 * forward.duration_s());
  EXPECT_NEAR(start.x_m - stop.stop_position_m(), forward.stop_position_m() - fwd.at(0.5 * fwd.tf1_s()).x_m,
              1e-6);
  for (double f : {0.2, 0.5, 0.8}) {
    EXPECT_NEAR(stop.at(f * stop.duration_s()).theta_rad, -forward.at(f * forward.duration_s()).theta_rad,
                1e-6);
  }
}

TEST(StopRamp, AStartAtRestStaysPut) {
  CraneLimits limits;
  StopStart rest;
  rest.x_m = 1.25;
  rest.cable_m = 0.7;
  const StopRamp stop = stop_ok(rest, limits);
  EXPECT_EQ(stop.fit(), StopFit::kAtRest);
  EXPECT_EQ(stop.duration_s(), 0.0);
  EXPECT_EQ(stop.stop_position_m(), 1.25);
  for (double tau : {0.0, 0.5, 3.0}) {
    const auto r = stop.at(tau);
    EXPECT_EQ(r.x_m, 1.25);
    EXPECT_EQ(r.xd_mps, 0.0);
    EXPECT_EQ(r.xdd_mps2, 0.0);
    EXPECT_EQ(r.theta_rad, 0.0);
    EXPECT_EQ(r.cable_m, 0.7);
    EXPECT_EQ(r.cabled_mps, 0.0);
  }
}

TEST(StopRamp, OnlyTheHoistMovingStopsTheHoistAndKeepsTheTrolleyStill) {
  CraneLimits limits;
  StopStart s;
  s.x_m = 2.0;
  s.cable_m = 2.0;
  s.cabled_mps = 0.4;  // lowering
  const StopRamp stop = stop_ok(s, limits);
  EXPECT_GT(stop.duration_s(), 0.0);
  EXPECT_GT(stop.end_cable_m(), 2.0);
  const auto last = stop.at(stop.duration_s());
  EXPECT_EQ(last.x_m, 2.0);
  EXPECT_EQ(last.xd_mps, 0.0);
  EXPECT_NEAR(last.cabled_mps, 0.0, 1e-12);
  EXPECT_NEAR(stop.at(0.0).cabled_mps, 0.4, 1e-12);
  EXPECT_LE(stop.peak_hoist_speed_mps(), 0.4 + 1e-12);
}

TEST(StopRamp, AFreelySwingingPayloadUnderAStillTrolleyIsCaught) {
  // Not a planned state, but plan() must still return a stop: trolley at rest, payload out at 3°.
  CraneLimits limits;
  StopStart s;
  s.cable_m = 0.4;
  s.theta_rad = 3.0 / kDeg;
  s.thetadd_radps2 = -9.81 / 0.4 * std::sin(s.theta_rad);  // a free pendulum at its turning point
  const StopRamp stop = stop_ok(s, limits);
  EXPECT_NE(stop.fit(), StopFit::kAtRest);
  expect_valid_stop(stop, s, limits);
  std::printf("[ free swing ] Ts = %.4f s, direction %+.0f, moves %.4f m, fit %d\n", stop.duration_s(),
              stop.direction(), stop.stop_position_m(), static_cast<int>(stop.fit()));
}

TEST(StopRamp, NonFiniteOrImpossibleStartsAreRefused) {
  CraneLimits limits;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  StopStart bad;
  bad.xd_mps = nan;
  EXPECT_EQ(StopRamp::plan(bad, limits).error().code, "bad_stop_start");
  bad = {};
  bad.thetadd_radps2 = inf;
  EXPECT_EQ(StopRamp::plan(bad, limits).error().code, "bad_stop_start");
  bad = {};
  bad.cable_m = 0.0;
  EXPECT_EQ(StopRamp::plan(bad, limits).error().code, "bad_stop_start");
  bad = {};
  bad.theta_rad = std::numbers::pi / 2.0;
  EXPECT_EQ(StopRamp::plan(bad, limits).error().code, "bad_stop_start");
  // A swing beyond the swing limit (but below π/2) still gets a ramp.
  StopStart wide;
  wide.xd_mps = 0.2;
  wide.theta_rad = 0.6;
  wide.cable_m = 0.5;
  const auto stop = StopRamp::plan(wide, limits);
  ASSERT_TRUE(stop.ok());
  EXPECT_NE(stop->fit(), StopFit::kStrict);
  EXPECT_NEAR(stop->at(stop->duration_s()).xd_mps, 0.0, 1e-9);
}

TEST(StopRamp, ClosedLoopPayloadStopsSwingFree) {
  const auto& [paper, trj] = lab();
  const sim::CraneParams crane;  // the lab crane
  const double period = pendulum_period_s(0.4);
  const double cancels[] = {0.25 * trj.tf1_s(), 0.5 * trj.tf1_s(), 0.75 * trj.tf1_s(),
                            0.5 * (trj.tf1_s() + trj.tf2_s())};
  for (double tc : cancels) {
    SCOPED_TRACE("cancel at " + std::to_string(tc) + " s");
    const StopRamp stop = stop_ok(stop_start(trj.at(tc)), paper.limits);
    const StopOutcome r = run_cancelled(trj, tc, stop, crane);
    EXPECT_LT(r.residual_swing_deg, 0.5);
    EXPECT_LT(r.max_speed_late_mps, 0.005);
    EXPECT_LT(r.stop_error_mm, 1.0);
    std::printf(
        "[ closed loop ] tc = %.4f s: Ts = %.4f s, residual swing %.5f deg (max %.3f deg), "
        "speed after Ts + P %.2e m/s, stop error %.4f mm (period %.3f s)\n",
        tc, stop.duration_s(), r.residual_swing_deg, r.max_swing_deg, r.max_speed_late_mps, r.stop_error_mm,
        period);
  }
}

TEST(StopRamp, ClosedLoopHoistingCancelStopsSwingFree) {
  const auto& [paper, trj] = hoisting();
  const double tc = 0.5 * trj.tf1_s();
  const StopRamp stop = stop_ok(stop_start(trj.at(tc)), paper.limits);
  const StopOutcome r = run_cancelled(trj, tc, stop, sim::CraneParams{});
  EXPECT_LT(r.residual_swing_deg, 0.5);
  EXPECT_LT(r.max_speed_late_mps, 0.005);
  std::printf(
      "[ closed loop, hoisting ] residual swing %.5f deg (max %.3f deg), speed after Ts + P %.2e m/s\n",
      r.residual_swing_deg, r.max_swing_deg, r.max_speed_late_mps);
}

TEST(StopRamp, PlanningFitsInAControlTick) {
  const auto& [paper, trj] = lab();
  const StopStart starts[] = {stop_start(trj.at(0.25 * trj.tf1_s())), stop_start(trj.at(0.5 * trj.tf1_s())),
                              stop_start(trj.at(0.75 * trj.tf1_s())),
                              stop_start(trj.at(0.5 * (trj.tf1_s() + trj.tf2_s())))};
  const int rounds = 50;
  double worst_s = 0.0;
  const std::clock_t begin = std::clock();
  for (int i = 0; i < rounds; ++i) {
    for (const auto& s : starts) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto stop = StopRamp::plan(s, paper.limits);
      worst_s =
          std::max(worst_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      ASSERT_TRUE(stop.ok());
    }
  }
  const double cpu_per_call_s = double(std::clock() - begin) / CLOCKS_PER_SEC / (rounds * 4);
  std::printf("[ timing ] StopRamp::plan: %.1f us CPU per call on average, worst wall %.1f us\n",
              cpu_per_call_s * 1e6, worst_s * 1e6);
#ifdef NDEBUG
  EXPECT_LT(cpu_per_call_s, 1e-3);
#else
  EXPECT_LT(cpu_per_call_s, 2e-2);  // unoptimised build
#endif
}

}  // namespace
}  // namespace crane::plan
