// The three-stage trajectory: boundary conditions, the exact model, the sign condition, the
// asymmetric (pick ≠ drop) construction, and the dense constraint checker.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "crane/model/kinematics.h"
#include "crane/plan/constraints.h"
#include "crane/plan/planner.h"
#include "paper_tasks.h"

namespace crane::plan {
namespace {

Trajectory planned(const test::PaperTask& p) {
  auto plan = plan_move(p.task, p.limits, p.settings);
  EXPECT_TRUE(plan.ok()) << (plan.ok() ? "" : plan.error().message);
  return make_trajectory(p.task, plan.value());
}

test::PaperTask asymmetric() {
  test::PaperTask p = test::simulation();
  p.task.cable_end_m = 2.2;  // pick at 3 m, travel at 1.5 m, set down at 2.2 m
  return p;
}

test::PaperTask lowering_backwards() {
  test::PaperTask p = test::experiment();
  p.task = {0.8, 0.1, 0.3, 0.5, 0.6};  // towards −x, paying out cable while travelling
  return p;
}

std::vector<test::PaperTask> all_tasks() {
  return {test::experiment(), test::simulation(), asymmetric(), lowering_backwards()};
}

double model_residual(const TrajectorySample& s, double g) {
  return model::kinematic_residual(s.xdd_mps2, {s.theta_rad, s.thetad_radps, s.thetadd_radps2},
                                   {s.cable_m, s.cabled_mps, s.cabledd_mps2}, g);
}

TEST(Trajectory, BoundaryConditionsHoldTightly) {
  for (const auto& p : all_tasks()) {
    const Trajectory trj = planned(p);
    const auto start = trj.at(0.0), end = trj.at(trj.duration_s());
    // (6): positions and speeds at both ends.
    EXPECT_NEAR(start.x_m, p.task.start_m, 1e-12);
    EXPECT_NEAR(end.x_m, p.task.target_m, 1e-9);
    EXPECT_NEAR(start.xd_mps, 0.0, 1e-15);
    EXPECT_NEAR(end.xd_mps, 0.0, 1e-12);
    // (8), (10)–(12) at every joint; (7) across the cruise.
    for (double t : {0.0, trj.tf1_s(), trj.tf2_s(), trj.duration_s()}) {
      const auto s = trj.at(t);
      EXPECT_NEAR(s.xdd_mps2, 0.0, 1e-12) << "t = " << t;
      EXPECT_NEAR(s.theta_rad, 0.0, 1e-15);
      EXPECT_NEAR(s.thetad_radps, 0.0, 1e-15);
      EXPECT_NEAR(s.thetadd_radps2, 0.0, 1e-12);
    }
    EXPECT_NEAR(trj.at(trj.tf1_s()).xd_mps, trj.at(trj.tf2_s()).xd_mps, 1e-12);
    EXPECT_NEAR(end.cable_m, p.task.cable_end_m, 1e-12);
    EXPECT_TRUE(check_trajectory(trj, p.limits).empty());
  }
}

TEST(Trajectory, SatisfiesTheExactModelAtRandomTimes) {
  std::mt19937 rng(42);
  for (const auto& p : all_tasks()) {
    const Trajectory trj = planned(p);
    std::uniform_real_distribution<double> when(0.0, trj.duration_s());
    for (int i = 0; i < 200; ++i) {
      const auto s = trj.at(when(rng));
      EXPECT_NEAR(model_residual(s, p.limits.gravity_mps2), 0.0, 1e-10) << "t = " << s.time_s;
    }
  }
}

TEST(Trajectory, ThetaAndXAreConsistentDerivatives) {
  const Trajectory trj = planned(asymmetric());
  const double h = 1e-6;
  for (double t = 0.05; t < trj.duration_s() - 0.05; t += 0.37) {
    const auto a = trj.at(t - h), b = trj.at(t + h), s = trj.at(t);
    EXPECT_NEAR(s.xd_mps, (b.x_m - a.x_m) / (2 * h), 1e-7);
    EXPECT_NEAR(s.xdd_mps2, (b.xd_mps - a.xd_mps) / (2 * h), 1e-6);
    EXPECT_NEAR(s.thetad_radps, (b.theta_rad - a.theta_rad) / (2 * h), 1e-7);
    EXPECT_NEAR(s.cabled_mps, (b.cable_m - a.cable_m) / (2 * h), 1e-7);
  }
}

TEST(Trajectory, SignConditionHoldsInBothRamps) {
  for (const auto& p : all_tasks()) {
    const Trajectory trj = planned(p);
    const double d = p.task.direction();
    for (int i = 1; i < 1000; ++i) {
      const double f = i / 1000.0;
      EXPECT_GT(d * trj.at(f * trj.tf1_s()).xdd_mps2, 0.0);
      EXPECT_LT(d * trj.at(trj.tf2_s() + f * (trj.duration_s() - trj.tf2_s())).xdd_mps2, 0.0);
      EXPECT_GE(d * trj.at(f * trj.duration_s()).xd_mps, 0.0);  // never moves backwards
    }
  }
}

TEST(Trajectory, MirrorCaseIsThePapersConstruction) {
  // Drop = pick: x3(t) = x1(tf1) + x2(tf2) − x1(tf1 + tf2 − t), θ3 = −θ1(·), L3 = L1(·).
  const Trajectory trj = planned(test::simulation());
  const double tf1 = trj.tf1_s(), tf2 = trj.tf2_s();
  for (double t = tf2; t <= trj.duration_s(); t += 0.1) {
    const auto s3 = trj.at(t), s1 = trj.at(tf1 + tf2 - t);
    EXPECT_NEAR(s3.x_m, trj.at(tf1).x_m + trj.at(tf2).x_m - s1.x_m, 1e-9);
    EXPECT_NEAR(s3.xd_mps, s1.xd_mps, 1e-12);
    EXPECT_NEAR(s3.theta_rad, -s1.theta_rad, 1e-15);
    EXPECT_NEAR(s3.cable_m, s1.cable_m, 1e-12);
  }
}

TEST(Trajectory, AsymmetricCaseIsContinuousAndReachesTheDropCable) {
  const auto p = asymmetric();
  const Trajectory trj = planned(p);
  EXPECT_NE(trj.accel_ramp().duration_s(), trj.decel_ramp().duration_s());
  EXPECT_NEAR(trj.accel_ramp().end_speed_mps(), trj.decel_ramp().end_speed_mps(), 1e-12);
  for (double t : {trj.tf1_s(), trj.tf2_s()}) {
    const auto a = trj.at(t - 1e-9), b = trj.at(t + 1e-9);
    EXPECT_NEAR(a.x_m, b.x_m, 1e-8);
    EXPECT_NEAR(a.xd_mps, b.xd_mps, 1e-8);
    EXPECT_NEAR(a.xdd_mps2, b.xdd_mps2, 1e-6);
    EXPECT_NEAR(a.theta_rad, b.theta_rad, 1e-12);
    EXPECT_NEAR(a.cable_m, b.cable_m, 1e-8);
  }
  EXPECT_NEAR(trj.at(trj.duration_s()).cable_m, 2.2, 1e-12);
  EXPECT_NEAR(trj.at(trj.duration_s()).x_m, 10.0, 1e-9);
}

TEST(Constraints, CheckerNamesEachViolation) {
  const auto p = test::experiment();
  const Trajectory trj = planned(p);
  CraneLimits tight = p.limits;
  tight.trolley_speed_max_mps = 0.25;
  tight.swing_limit_rad = 0.05;
  tight.rail_max_m = 0.5;
  tight.cable_max_m = 0.35;
  const auto violations = check_trajectory(trj, tight);
  std::set<std::string> names;
  for (const auto& v : violations) names.insert(v.name);
  EXPECT_TRUE(names.count("speed_limit"));
  EXPECT_TRUE(names.count("swing_limit"));
  EXPECT_TRUE(names.count("beyond_rail_max"));
  EXPECT_TRUE(names.count("cable_above_max"));
  for (const auto& v : violations) {
    if (v.name == "speed_limit") {
      EXPECT_NEAR(v.value, 0.3, 1e-5);
      EXPECT_EQ(v.limit, 0.25);
    }
  }
}

TEST(Constraints, CheckerCatchesABrokenSignCondition) {
  // T well below sqrt(24 L / g): ẍ changes sign mid-ramp.
  const Task task{0.0, 0.6, 0.4, 0.4, 0.4};
  const RampShape ramp{0.7, 1.0, 1.0, 0.4, 0.4, 9.81};
  const auto violations = check_trajectory(Trajectory(task, ramp, ramp), CraneLimits{});
  std::set<std::string> names;
  for (const auto& v : violations) names.insert(v.name);
  EXPECT_TRUE(names.count("sign_condition_stage1"));
  EXPECT_TRUE(names.count("sign_condition_stage3"));
}

}  // namespace
}  // namespace crane::plan
