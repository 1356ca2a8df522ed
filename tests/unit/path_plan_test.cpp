// A move in the plane planned along a straight path (crane/plan/path_plan.h), checked against the
// exact 3-D swing equations (crane/sim/crane_dynamics_3d.h) driven by the plan's own accelerations.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "crane/plan/path_plan.h"
#include "crane/sim/crane_dynamics_3d.h"

namespace crane::plan {
namespace {

CraneLimits lab_trolley() {
  CraneLimits l;
  l.rail_min_m = 0.0;
  l.rail_max_m = 1.0;
  l.cable_min_m = 0.2;
  l.cable_max_m = 0.8;
  l.trolley_speed_max_mps = 0.3;
  l.swing_limit_rad = 0.2;
  return l;
}

RunwayLimits lab_runway() { return {0.0, 1.5, 0.2}; }

PlannerSettings settings() {
  PlannerSettings s;
  s.pso.seed = 7;
  return s;
}

struct Residual {
  double total_rad = 0.0;         ///< total swing at the end, from angle and rate
  double max_total_rad = 0.0;     ///< peak total swing during the move
  double max_across_rad = 0.0;    ///< peak swing across the path's plane
};

/// Integrates (E1)/(E2) under the plan's ẍ(t), ÿ(t), L(t) (RK4, 0.1 ms) from rest and measures
/// the swing during the move and the amplitude left at its end.
Residual exact_swing(const PathPlan& p, double g) {
  using State = std::array<double, 4>;  // θx, θ̇x, θy, θ̇y
  const auto f = [&](double t, const State& q) {
    const PlanarSample s = p.at(t);
    const bool moving = t <= p.trajectory().duration_s();
    const auto [ax, ay] = sim::swing_accelerations(q[0], q[1], q[2], q[3], moving ? s.xdd_mps2 : 0.0,
                                                   moving ? s.ydd_mps2 : 0.0,
                                                   {s.cable_m, moving ? s.cabled_mps : 0.0, 0.0}, g);
    return State{q[1], ax, q[3], ay};
  };
  State q{0.0, 0.0, 0.0, 0.0};
  Residual r;
  const double h = 1e-4, end = p.trajectory().duration_s();
  const double psi = p.heading_rad();
  for (double t = 0.0; t < end - 1e-12; t += h) {
    const double step = std::min(h, end - t);
    const State k1 = f(t, q);
    State y;
    for (int i = 0; i < 4; ++i) y[i] = q[i] + 0.5 * step * k1[i];
    const State k2 = f(t + 0.5 * step, y);
    for (int i = 0; i < 4; ++i) y[i] = q[i] + 0.5 * step * k2[i];
    const State k3 = f(t + 0.5 * step, y);
    for (int i = 0; i < 4; ++i) y[i] = q[i] + step * k3[i];
    const State k4 = f(t + step, y);
    for (int i = 0; i < 4; ++i) q[i] += step / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    r.max_total_rad = std::max(r.max_total_rad, sim::total_swing(q[0], q[2]));
    const double across = -std::sin(psi) * std::sin(q[0]) * std::cos(q[2]) + std::cos(psi) * std::sin(q[2]);
    r.max_across_rad = std::max(r.max_across_rad, std::abs(std::asin(std::clamp(across, -1.0, 1.0))));
  }
  // The swing amplitude left: angle and rate at the pendulum's frequency, per plane.
  const double omega = std::sqrt(g / p.at(end).cable_m);
  r.total_rad = std::hypot(std::hypot(q[0], q[1] / omega), std::hypot(q[2], q[3] / omega));
  return r;
}

TEST(PathPlan, ADiagonalMoveLeavesNoSwingInTheExact3DModel) {
  for (const auto& [x1, y1] : {std::pair{0.6, 1.0}, std::pair{0.9, 0.3}, std::pair{0.1, 1.4}}) {
    PlanarTask task;
    task.start_x_m = 0.05;
    task.start_y_m = 0.1;
    task.target_x_m = x1;
    task.target_y_m = y1;
    task.cable_start_m = 0.5;
    task.cable_travel_m = 0.35;
    task.cable_end_m = 0.5;
    auto p = plan_path(task, lab_trolley(), lab_runway(), settings());
    ASSERT_TRUE(p.ok()) << p.error().message;
    const Residual r = exact_swing(p.value(), lab_trolley().gravity_mps2);
    const double deg = 180.0 / std::numbers::pi;
    std::printf("[ diagonal ] to (%.2f, %.2f): %.4f s, residual total swing %.2e deg, peak %.4f rad, across %.1e rad\n",
                x1, y1, p->trajectory().duration_s(), r.total_rad * deg, r.max_total_rad, r.max_across_rad);
    EXPECT_LT(r.total_rad * deg, 0.001) << "to (" << x1 << ", " << y1 << ")";
    EXPECT_LT(r.max_across_rad, 1e-6) << "the swing stays in the path's plane";
    EXPECT_LE(r.max_total_rad, lab_trolley().swing_limit_rad * (1.0 + 1e-3));
    // Each axis keeps its own speed limit.
    double vx = 0.0, vy = 0.0;
    for (double t = 0.0; t <= p->trajectory().duration_s(); t += 0.01) {
      vx = std::max(vx, std::abs(p->at(t).xd_mps));
      vy = std::max(vy, std::abs(p->at(t).yd_mps));
    }
    EXPECT_LE(vx, 0.3 + 1e-9);
    EXPECT_LE(vy, 0.2 + 1e-9);
    EXPECT_NEAR(p->at(p->trajectory().duration_s()).x_m, x1, 1e-9);
    EXPECT_NEAR(p->at(p->trajectory().duration_s()).y_m, y1, 1e-9);
  }
}

// The boundary search (the default) against the paper's PSO on diagonal moves: the same
// objective within 0.01 % (or a better one), found without falling back to the PSO.
TEST(PathPlan, TheBoundarySearchReachesThePsosObjectiveOnDiagonalMoves) {
  struct Move {
    double x0, y0, x1, y1, cable_start, cable_travel, cable_end;
  };
  for (const Move& m : {Move{0.05, 0.1, 0.6, 1.0, 0.4, 0.4, 0.4}, Move{0.05, 0.1, 0.9, 0.3, 0.5, 0.35, 0.5},
                        Move{0.05, 0.1, 0.1, 1.4, 0.5, 0.35, 0.5}, Move{0.0, 0.0, 0.3, 0.3, 0.5, 0.5, 0.5},
                        Move{0.9, 1.2, 0.2, 0.2, 0.6, 0.3, 0.45}}) {
    PlanarTask task;
    task.start_x_m = m.x0;
    task.start_y_m = m.y0;
    task.target_x_m = m.x1;
    task.target_y_m = m.y1;
    task.cable_start_m = m.cable_start;
    task.cable_travel_m = m.cable_travel;
    task.cable_end_m = m.cable_end;
    PlannerSettings boundary = settings(), pso = settings();
    boundary.method = PlannerMethod::kBoundary;
    pso.method = PlannerMethod::kPso;
    auto b = plan_path(task, lab_trolley(), lab_runway(), boundary);
    auto p = plan_path(task, lab_trolley(), lab_runway(), pso);
    ASSERT_TRUE(b.ok() && p.ok()) << "to (" << m.x1 << ", " << m.y1 << ")";
    EXPECT_LE(b->plan().objective, p->plan().objective * (1.0 + 1e-4))
        << "to (" << m.x1 << ", " << m.y1 << "): boundary F = " << b->plan().objective
        << ", PSO F = " << p->plan().objective;
    EXPECT_EQ(b->plan().method, PlannerMethod::kBoundary) << "to (" << m.x1 << ", " << m.y1 << ")";
    EXPECT_LT(b->plan().evaluations, p->plan().evaluations);
  }
}

TEST(PathPlan, AMoveAlongTheRailIsTheOneAxisPlan) {
  PlanarTask task;
  task.start_x_m = 0.1;
  task.target_x_m = 0.7;
  task.start_y_m = task.target_y_m = 0.4;
  task.cable_start_m = task.cable_travel_m = task.cable_end_m = 0.5;
  auto p = plan_path(task, lab_trolley(), lab_runway(), settings());
  ASSERT_TRUE(p.ok()) << p.error().message;
  Task one;
  one.start_m = 0.1;
  one.target_m = 0.7;
  one.cable_start_m = one.cable_travel_m = one.cable_end_m = 0.5;
  auto q = plan_move(one, lab_trolley(), settings());
  ASSERT_TRUE(q.ok());
  EXPECT_DOUBLE_EQ(p->plan().objective, q->objective);
  EXPECT_DOUBLE_EQ(p->plan().duration_s, q->duration_s);
  EXPECT_EQ(p->speed_limit_mps(), 0.3);
  EXPECT_EQ(p->at(1.0).theta_y_rad, 0.0);
}

TEST(PathPlan, TheSlowerAxisSetsThePathsSpeedLimit) {
  PlanarTask task;
  task.target_x_m = 0.3;
  task.target_y_m = 0.3;  // 45°: Vx/cos = 0.42, Vy/sin = 0.28
  task.cable_start_m = task.cable_travel_m = task.cable_end_m = 0.5;
  auto p = plan_path(task, lab_trolley(), lab_runway(), settings());
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_NEAR(p->speed_limit_mps(), 0.2 * std::sqrt(2.0), 1e-12);
  task.target_y_m = 2.0;
  auto beyond = plan_path(task, lab_trolley(), lab_runway(), settings());
  ASSERT_FALSE(beyond.ok());
  EXPECT_EQ(beyond.error().code, "beyond_runway");
}

}  // namespace
}  // namespace crane::plan
