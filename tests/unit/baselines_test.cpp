// Baseline references (trapezoid, ZV, ZVD, EI): boundary conditions, limits, durations, the
// model's swing response and its residual, short and hoist-only moves, bad specs; and the
// tabulated trajectory they are stored in.

#include "crane/plan/baselines.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "crane/model/kinematics.h"
#include "crane/plan/planner.h"
#include "paper_tasks.h"

namespace crane::plan {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr Baseline kAll[] = {Baseline::kTrapezoid, Baseline::kZv, Baseline::kZvd, Baseline::kEi};

/// The direct plan of one of the paper's tasks, planned once per test binary.
const Trajectory& direct_of(const test::PaperTask& p) {
  static std::deque<std::pair<Task, Trajectory>> cache;  // stable references
  for (const auto& [task, trj] : cache) {
    if (task.target_m == p.task.target_m && task.cable_travel_m == p.task.cable_travel_m) return trj;
  }
  auto plan = plan_move(p.task, p.limits, p.settings);
  EXPECT_TRUE(plan.ok()) << (plan.ok() ? "" : plan.error().message);
  cache.emplace_back(p.task, make_trajectory(p.task, plan.value()));
  return cache.back().second;
}

BaselineSpec spec_for(const test::PaperTask& p, Baseline method) {
  BaselineSpec spec;
  spec.method = method;
  spec.vmax_mps = p.limits.trolley_speed_max_mps;
  spec.accel_mps2 = peak_trolley_accel_mps2(direct_of(p));
  spec.pendulum_length_m = p.task.cable_travel_m;
  spec.gravity_mps2 = p.limits.gravity_mps2;
  return spec;
}

Trajectory baseline_ok(const Task& task, const Trajectory& direct, const BaselineSpec& spec) {
  auto trj = baseline_trajectory(task, direct, spec);
  EXPECT_TRUE(trj.ok()) << (trj.ok() ? "" : trj.error().code + ": " + trj.error().message);
  return trj.ok() ? trj.value() : direct;
}

double period_s(const BaselineSpec& spec) {
  return 2.0 * std::numbers::pi * std::sqrt(spec.pendulum_length_m / spec.gravity_mps2);
}

/// The unshaped trapezoid's duration for the spec and distance.
double trapezoid_s(double distance_m, const BaselineSpec& spec) {
  const double v = std::min(spec.vmax_mps, std::sqrt(spec.accel_mps2 * distance_m));
  return v / spec.accel_mps2 + distance_m / v;
}

TEST(Baselines, NamesRoundTrip) {
  for (Baseline m : kAll) EXPECT_EQ(baseline_from_string(to_string(m)), m);
  EXPECT_STREQ(to_string(Baseline::kZvd), "zvd");
  EXPECT_FALSE(baseline_from_string("ZV").has_value());
  EXPECT_FALSE(baseline_from_string("").has_value());
}

TEST(Baselines, ShaperAmplitudesSumToOne) {
  for (Baseline m : kAll) {
    double sum = 0.0;
    for (const auto& i : shaper_impulses(m, 1.2, 0.05)) sum += i.amplitude;
    EXPECT_NEAR(sum, 1.0, 1e-15) << to_string(m);
  }
  const auto ei = shaper_impulses(Baseline::kEi, 2.0, 0.1);
  ASSERT_EQ(ei.size(), 3u);
  EXPECT_DOUBLE_EQ(ei[0].amplitude, 0.275);
  EXPECT_DOUBLE_EQ(ei[1].amplitude, 0.45);
  EXPECT_DOUBLE_EQ(ei[2].time_s, 2.0);
}

TEST(Baselines, StartAndEndAtRestWithTheDirectPlansCable) {
  for (const auto& p : {test::experiment(), test::simulation()}) {
    const Trajectory& direct = direct_of(p);
    for (Baseline m : kAll) {
      const Trajectory trj = baseline_ok(p.task, direct, spec_for(p, m));
      SCOPED_TRACE(to_string(m));
      EXPECT_TRUE(trj.tabulated());
      const auto start = trj.at(0.0), end = trj.at(trj.duration_s());
      EXPECT_EQ(start.x_m, p.task.start_m);
      EXPECT_EQ(start.xd_mps, 0.0);
      EXPECT_EQ(start.theta_rad, 0.0);
      EXPECT_EQ(start.thetad_radps, 0.0);
      EXPECT_NEAR(end.x_m, p.task.target_m, 1e-12);
      EXPECT_NEAR(end.xd_mps, 0.0, 1e-12);  // Σ of the impulses' parts: rounding
      EXPECT_NEAR(end.xdd_mps2, 0.0, 1e-9);
      const auto direct_start = direct.at(0.0), direct_end = direct.at(direct.duration_s());
      EXPECT_NEAR(start.cable_m, direct_start.cable_m, 1e-15);
      EXPECT_NEAR(start.cabled_mps, 0.0, 1e-15);
      EXPECT_NEAR(end.cable_m, direct_end.cable_m, 1e-12);
      EXPECT_NEAR(end.cable_m, p.task.cable_end_m, 1e-12);
      EXPECT_NEAR(end.cabled_mps, 0.0, 1e-12);
      // The lowering is the direct plan's stage 3, ending with the move.
      const double lower_s = direct.duration_s() - direct.tf2_s();
      for (double back : {0.25, 0.5, 0.75}) {
        // (within the linear interpolation between 1 ms samples)
        EXPECT_NEAR(trj.at(trj.duration_s() - back * lower_s).cable_m,
                    direct.at(direct.duration_s() - back * lower_s).cable_m, 1e-6);
        EXPECT_NEAR(trj.at(back * direct.tf1_s()).cable_m, direct.at(back * direct.tf1_s()).cable_m, 1e-6);
      }
    }
  }
}

TEST(Baselines, SpeedAndAccelerationStayWithinTheSpec) {
  for (const auto& p : {test::experiment(), test::simulation()}) {
    for (Baseline m : kAll) {
      const BaselineSpec spec = spec_for(p, m);
      const Trajectory trj = baseline_ok(p.task, direct_of(p), spec);
      double peak_speed = 0.0, peak_accel = 0.0;
      for (double t = 0.0; t <= trj.duration_s(); t += 0.5e-3) {
        const auto s = trj.at(t);
        peak_speed = std::max(peak_speed, std::abs(s.xd_mps));
        peak_accel = std::max(peak_accel, std::abs(s.xdd_mps2));
        EXPECT_GE(s.xd_mps, 0.0);  // rest to rest without reversing
      }
      EXPECT_LE(peak_speed, spec.vmax_mps * (1.0 + 1e-12)) << to_string(m);
      EXPECT_GE(peak_speed, spec.vmax_mps * (1.0 - 1e-9)) << to_string(m);  // both reach vmax
      EXPECT_LE(peak_accel, spec.accel_mps2 * (1.0 + 1e-12)) << to_string(m);
      EXPECT_NEAR(trj.cruise_speed_mps(), peak_speed, 1e-12);
    }
  }
}

TEST(Baselines, ShapersLengthenTheTrapezoidByTheirImpulseSpan) {
  for (const auto& p : {test::experiment(), test::simulation()}) {
    const BaselineSpec spec = spec_for(p, Baseline::kTrapezoid);
    const double t_trap = trapezoid_s(p.task.distance_m(), spec);
    const double t = period_s(spec);
    const Trajectory& direct = direct_of(p);
    // These moves are longer than lift + lowering together: the trolley sets the duration.
    ASSERT_GT(t_trap, direct.tf1_s() + direct.duration_s() - direct.tf2_s());
    const auto duration = [&](Baseline m) {
      return baseline_ok(p.task, direct, spec_for(p, m)).duration_s();
    };
    EXPECT_NEAR(duration(Baseline::kTrapezoid), t_trap, 1e-9);
    EXPECT_NEAR(duration(Baseline::kZv), t_trap + 0.5 * t, 1e-9);
    EXPECT_NEAR(duration(Baseline::kZvd), t_trap + t, 1e-9);
    EXPECT_NEAR(duration(Baseline::kEi), t_trap + t, 1e-9);
    const Trajectory zvd = baseline_ok(p.task, direct, spec_for(p, Baseline::kZvd));
    EXPECT_NEAR(zvd.tf1_s(), spec.vmax_mps / spec.accel_mps2 + t, 1e-9);
    EXPECT_NEAR(zvd.tf2_s(), t_trap - spec.vmax_mps / spec.accel_mps2, 1e-9);
  }
}

TEST(Baselines, SwingIsTheExactModelsResponse) {
  const auto p = test::simulation();
  const Trajectory& direct = direct_of(p);
  const double g = p.limits.gravity_mps2;
  BaselineSpec spec = spec_for(p, Baseline::kZv);
  const Trajectory trj = baseline_ok(p.task, direct, spec);
  // On the samples (no interpolation): n intervals of duration / n ≤ sample_dt_s.
  const double n = std::ceil(trj.duration_s() / spec.sample_dt_s * (1.0 - 1e-12));
  for (double i = 0; i <= n; i += 7) {
    const auto s = trj.at(i * trj.duration_s() / n);
    EXPECT_NEAR(model::kinematic_residual(s.xdd_mps2, {s.theta_rad, s.thetad_radps, s.thetadd_radps2},
                                          {s.cable_m, s.cabled_mps, s.cabledd_mps2}, g),
                0.0, 1e-9);
  }
  EXPECT_GT(trj.peak_swing_rad(), 0.01);  // the trolley's accelerations do swing the payload
  // RK4 has converged: halving the step changes the end state by far less than the swing.
  spec.sample_dt_s = 0.5e-3;
  const Trajectory fine = baseline_ok(p.task, direct, spec);
  EXPECT_NEAR(fine.duration_s(), trj.duration_s(), 1e-12);
  EXPECT_NEAR(fine.at(fine.duration_s()).theta_rad, trj.at(trj.duration_s()).theta_rad, 1e-9);
  EXPECT_NEAR(fine.at(fine.duration_s()).thetad_radps, trj.at(trj.duration_s()).thetad_radps, 1e-8);
}

TEST(Baselines, ZvShaperCutsTheTrapezoidsResidualSwingTenfold) {
  const auto p = test::experiment();  // constant cable, shaper tuned to it
  const double g = p.limits.gravity_mps2;
  const auto residual = [&](Baseline m) {
    const Trajectory trj = baseline_ok(p.task, direct_of(p), spec_for(p, m));
    return swing_amplitude_rad(trj.at(trj.duration_s()), g);
  };
  const double trapezoid = residual(Baseline::kTrapezoid);
  EXPECT_GT(trapezoid, 0.005);
  EXPECT_LT(residual(Baseline::kZv), trapezoid / 10.0);
  EXPECT_LT(residual(Baseline::kZvd), trapezoid / 10.0);
  EXPECT_LT(residual(Baseline::kEi), trapezoid / 10.0);
  // The amplitude measure is a constant of the free swing: the same 0.3 s before the end.
  const Trajectory trj = baseline_ok(p.task, direct_of(p), spec_for(p, Baseline::kTrapezoid));
  const double stopped = trapezoid_s(p.task.distance_m(), spec_for(p, Baseline::kTrapezoid));
  EXPECT_NEAR(swing_amplitude_rad(trj.at(stopped + 1e-3), g), trapezoid, 1e-3 * trapezoid);
}

TEST(Baselines, ShortTravelLowersAsSoonAsTheLiftEnds) {
  auto p = test::simulation();
  const Trajectory& direct = direct_of(p);
  Task task = p.task;
  task.target_m = 0.5;  // far shorter than lift + lowering
  for (Baseline m : {Baseline::kTrapezoid, Baseline::kZv}) {
    const BaselineSpec spec = spec_for(p, m);
    const Trajectory trj = baseline_ok(task, direct, spec);
    const double lower_s = direct.duration_s() - direct.tf2_s();
    EXPECT_NEAR(trj.duration_s(), direct.tf1_s() + lower_s, 1e-9);
    EXPECT_NEAR(trj.at(direct.tf1_s()).cable_m, task.cable_travel_m, 1e-9);
    EXPECT_NEAR(trj.at(direct.tf1_s() + 0.5 * lower_s).cable_m,
                direct.at(direct.tf2_s() + 0.5 * lower_s).cable_m, 1e-9);
    const auto end = trj.at(trj.duration_s());
    EXPECT_NEAR(end.x_m, 0.5, 1e-12);
    EXPECT_NEAR(end.cable_m, task.cable_end_m, 1e-12);
    // Triangle: 0.5 m at the direct plan's peak acceleration never reaches 1.5 m/s; its peak
    // is met within a sample (ZV: the two half triangles do not even overlap).
    const double peak = std::sqrt(spec.accel_mps2 * 0.5);
    ASSERT_LT(peak, spec.vmax_mps);
    EXPECT_LE(trj.cruise_speed_mps(), peak);
    if (m == Baseline::kTrapezoid) {
      EXPECT_NEAR(trj.cruise_speed_mps(), peak, spec.accel_mps2 * 1e-3);
    }
  }
}

TEST(Baselines, NoTravelKeepsTheTrolleyAndFollowsTheHoist) {
  const Task task{2.0, 2.0, 1.0, 0.6, 0.6};  // hoist-only direct plans run start → end cable
  const Trajectory direct = Trajectory::hoist_only(task, 3.0, 9.81);
  BaselineSpec spec;
  spec.method = Baseline::kZvd;
  const Trajectory trj = baseline_ok(task, direct, spec);
  EXPECT_NEAR(trj.duration_s(), 3.0, 1e-12);
  EXPECT_EQ(trj.tf1_s(), 0.0);
  EXPECT_EQ(trj.tf2_s(), 0.0);
  for (double t : {0.0, 1.0, 1.5, 3.0}) {
    const auto s = trj.at(t);
    EXPECT_EQ(s.x_m, 2.0);
    EXPECT_EQ(s.xd_mps, 0.0);
    EXPECT_EQ(s.theta_rad, 0.0);  // hoisting alone does not swing a payload at rest
    EXPECT_NEAR(s.cable_m, direct.at(t).cable_m, 1e-12);
  }
}

TEST(Baselines, BadSpecsAreRefusedNamingTheField) {
  const auto p = test::experiment();
  const Trajectory& direct = direct_of(p);
  const auto refused = [&](BaselineSpec spec, const std::string& field) {
    auto trj = baseline_trajectory(p.task, direct, spec);
    ASSERT_FALSE(trj.ok()) << field;
    EXPECT_EQ(trj.error().code, "bad_baseline") << field;
    EXPECT_NE(trj.error().message.find(field), std::string::npos) << trj.error().message;
  };
  const BaselineSpec good;
  for (double bad : {0.0, -1.0, kNan, kInf}) {
    BaselineSpec s = good;
    s.vmax_mps = bad;
    refused(s, "vmax_mps");
    s = good;
    s.accel_mps2 = bad;
    refused(s, "accel_mps2");
    s = good;
    s.pendulum_length_m = bad;
    refused(s, "pendulum_length_m");
    s = good;
    s.gravity_mps2 = bad;
    refused(s, "gravity_mps2");
    s = good;
    s.sample_dt_s = bad;
    refused(s, "sample_dt_s");
  }
  for (double bad : {-0.01, 1.0, 2.0, kNan}) {
    BaselineSpec s = good;
    s.vibration_tolerance = bad;
    refused(s, "vibration_tolerance");
  }
  BaselineSpec ok = good;
  ok.vibration_tolerance = 0.0;
  EXPECT_TRUE(baseline_trajectory(p.task, direct, ok).ok());

  Task task = p.task;
  task.target_m = kNan;
  auto trj = baseline_trajectory(task, direct, good);
  ASSERT_FALSE(trj.ok());
  EXPECT_EQ(trj.error().code, "not_finite");

  BaselineSpec slow = good;
  slow.vmax_mps = 1e-300;  // a move of 1e300 s is refused, not tabulated
  trj = baseline_trajectory(p.task, direct, slow);
  ASSERT_FALSE(trj.ok());
  EXPECT_EQ(trj.error().code, "move_too_long");
}

TEST(TrajectoryTabulated, InterpolatesLinearlyAndClamps) {
  const Task task{1.0, 0.0, 0.5, 0.5, 0.5};  // towards −x
  std::vector<TrajectorySample> table(3);
  for (int i = 0; i < 3; ++i) {
    auto& s = table[i];
    s.time_s = 0.5 * i;
    s.x_m = 1.0 - 0.1 * i * i;
    s.xd_mps = -0.2 * i;
    s.xdd_mps2 = -1.0 + i;
    s.theta_rad = i == 1 ? 0.04 : -0.01 * i;
    s.thetad_radps = 0.3 * i;
    s.thetadd_radps2 = -0.5 * i;
    s.cable_m = 0.5 + 0.1 * i;
    s.cabled_mps = 0.2;
    s.cabledd_mps2 = 0.01 * i;
  }
  const Trajectory trj = Trajectory::tabulated(task, table, 0.4, 0.6);
  EXPECT_TRUE(trj.tabulated());
  EXPECT_DOUBLE_EQ(trj.duration_s(), 1.0);
  EXPECT_DOUBLE_EQ(trj.tf1_s(), 0.4);
  EXPECT_DOUBLE_EQ(trj.tf2_s(), 0.6);
  EXPECT_DOUBLE_EQ(trj.peak_swing_rad(), 0.04);
  EXPECT_DOUBLE_EQ(trj.cruise_speed_mps(), -0.4);  // signed by the direction of travel
  const auto mid = trj.at(0.75);                   // halfway between samples 1 and 2
  EXPECT_DOUBLE_EQ(mid.time_s, 0.75);
  EXPECT_DOUBLE_EQ(mid.x_m, 0.75);
  EXPECT_DOUBLE_EQ(mid.xd_mps, -0.3);
  EXPECT_DOUBLE_EQ(mid.xdd_mps2, 0.5);
  EXPECT_DOUBLE_EQ(mid.theta_rad, 0.01);
  EXPECT_DOUBLE_EQ(mid.thetad_radps, 0.45);
  EXPECT_DOUBLE_EQ(mid.thetadd_radps2, -0.75);
  EXPECT_DOUBLE_EQ(mid.cable_m, 0.65);
  EXPECT_DOUBLE_EQ(mid.cabled_mps, 0.2);
  EXPECT_DOUBLE_EQ(mid.cabledd_mps2, 0.015);
  EXPECT_DOUBLE_EQ(trj.at(0.1).x_m, 1.0 - 0.1 * 0.2);  // a fifth of the way to sample 1
  EXPECT_DOUBLE_EQ(trj.at(0.5).x_m, 0.9);              // on a sample
  const auto before = trj.at(-3.0), after = trj.at(7.0);
  EXPECT_EQ(before.time_s, 0.0);
  EXPECT_EQ(before.x_m, 1.0);
  EXPECT_EQ(before.xdd_mps2, -1.0);
  EXPECT_EQ(after.time_s, 1.0);
  EXPECT_DOUBLE_EQ(after.x_m, 0.6);
  EXPECT_DOUBLE_EQ(after.cable_m, 0.7);
  EXPECT_EQ(trj.at(kNan).x_m, 1.0);
  // Copies share the table and answer alike.
  const Trajectory copy = trj;
  EXPECT_EQ(copy.at(0.75).x_m, mid.x_m);
}

TEST(TrajectoryTabulated, SingleAndEmptyTables) {
  const Task task{0.3, 0.3, 0.8, 0.8, 0.8};
  TrajectorySample only;
  only.x_m = 0.3;
  only.cable_m = 0.8;
  const Trajectory one = Trajectory::tabulated(task, {only}, 0.0, 0.0);
  EXPECT_EQ(one.duration_s(), 0.0);
  EXPECT_EQ(one.at(1.0).x_m, 0.3);
  const Trajectory none = Trajectory::tabulated(task, {}, 0.0, 0.0);
  EXPECT_EQ(none.duration_s(), 0.0);
  EXPECT_EQ(none.at(0.0).x_m, 0.3);
  EXPECT_EQ(none.at(0.0).cable_m, 0.8);
  EXPECT_EQ(none.peak_swing_rad(), 0.0);
}

TEST(TrajectoryTabulated, RampBuiltTrajectoriesAreNotTabulated) {
  const auto p = test::experiment();
  EXPECT_FALSE(direct_of(p).tabulated());
  EXPECT_FALSE(Trajectory::hoist_only(p.task, 1.0, 9.81).tabulated());
}

}  // namespace
}  // namespace crane::plan
