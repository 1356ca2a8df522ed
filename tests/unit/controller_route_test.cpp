// The controller core executing a route (a MoveOrder of several legs) and checking plans against
// the floor (ControllerCoreSettings::floor), in closed loop on the crane the simulator service
// drives (sim::CraneDrive, the exact 3-D model) as controller_bridge_test.cpp does: a two-leg
// route stopping at its corner, legs overlapping (a corner passed without stopping), the plans it
// refuses (a leg that does not join, legs too fast together, a load that does not clear a region),
// the move's own pendulum (MoveOrder::pendulum_offset_m), and a cancel and an emergency stop in a
// route. The legs are planned with plan_path directly, each from rest to rest.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "crane/control/controller_core.h"
#include "crane/plan/floor.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/planner.h"
#include "crane/sim/crane_drive.h"
#include "crane/sim/crane_dynamics.h"
#include "crane/sim/crane_dynamics_3d.h"
#include "lab_crane.h"

namespace crane::control {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

using test::lab_bridge;
using test::lab_rail;
using test::lab_runway;

/// lab-crane.yaml's controller (700 / 200, pd-ff-swing, 1 kHz, swing offset 0.2 m), settle 3 s,
/// on the bridge.
ControllerCoreSettings bridge_controller() {
  ControllerCoreSettings s;
  s.pd.gains = {700.0, 200.0};
  s.pd.mode = ControlMode::kPdFfSwing;
  s.pd.swing.max_offset_m = 0.2;
  s.pd.model = sim::CraneParams{};
  s.limits = lab_rail();
  s.rate_hz = 1000.0;
  s.settle_s = 3.0;
  s.bridge = BridgeAxisSettings{lab_runway(), lab_bridge(), 1.0};
  return s;
}

/// A hall 1.2 m high with one region, 'press', on the floor; the load keeps 5 cm above it.
plan::Floor hall(double x_min, double x_max, double y_min, double y_max, double top_m) {
  return test::lab_hall({{"press", x_min, x_max, y_min, y_max, top_m}});
}

/// One leg from (x0, y0) to (x1, y1), cables start → travel → end, planned with plan_path and the
/// default planner; the pendulum is the cable + `offset`.
plan::PathPlan path(double x0, double y0, double x1, double y1, double cable0, double cable_travel, double cable1,
                    double offset = 0.0) {
  const plan::PlanarTask task{x0, y0, x1, y1, cable0, cable_travel, cable1, offset};
  auto planned = plan::plan_path(task, lab_rail(), lab_runway(), plan::PlannerSettings{});
  EXPECT_TRUE(planned.ok()) << (planned.ok() ? "" : planned.error().message);
  return std::move(planned).value();
}

MoveLeg leg(const plan::PathPlan& p, double start_s) { return MoveLeg{p.trajectory(), p.frame(), start_s}; }

/// The L-shaped route of the tests: along the rail (0.2, 0.2) → (0.8, 0.2), lifting 0.6 → 0.4 m,
/// then along the runway to (0.8, 1.2), lowering to 0.6 m; the second leg starts `pause_s` after
/// the first ends (negative: before, the legs overlap).
struct LRoute {
  plan::PathPlan first = path(0.2, 0.2, 0.8, 0.2, 0.6, 0.4, 0.4);
  plan::PathPlan second = path(0.8, 0.2, 0.8, 1.2, 0.4, 0.4, 0.6);
  double corner_s(double pause_s) const { return first.trajectory().duration_s() + pause_s; }
  MoveOrder order(double pause_s, const std::string& job = "route") const {
    return MoveOrder{job, {leg(first, 0.0), leg(second, corner_s(pause_s))}};
  }
};

/// What a closed loop of a route measured.
struct RouteRun {
  std::string refusal;                    ///< code: text, "" when accepted
  Reported final_state = Reported::kIdle;
  MoveEnd last_job_end = MoveEnd::kNone;
  double planned_end_s = 0.0;             ///< the order's duration
  double max_swing_deg = 0.0;             ///< largest total swing of the run
  double residual_swing_deg = 0.0;        ///< after the planned end (after a stop: after its rest)
  std::optional<double> stop_time_s;      ///< a stop: from its command until reported at rest
  sim::CraneState3D final_crane;
  std::vector<std::pair<double, double>> swing_deg;  ///< (time, total swing) each tick
  std::string log;                        ///< the core's log lines
  /// Largest swing between t0 and t1.
  double swing_between(double t0, double t1) const {
    double worst = 0.0;
    for (const auto& [t, s] : swing_deg) {
      if (t >= t0 && t <= t1) worst = std::max(worst, s);
    }
    return worst;
  }
};

struct Events {
  std::optional<double> cancel_at_s, estop_at_s;
};

/// The core tracking `order` on the simulated crane (starting at rest where the first leg starts;
/// a one-axis crane when `settings` has no bridge), each command reaching the crane at once, until
/// settle_s after the planned end (and the core done settling) or after a stop's rest.
RouteRun run_route(const MoveOrder& order, const ControllerCoreSettings& settings, const Events& events = {},
                   const sim::CraneParams& crane = sim::CraneParams{}, double settle_s = 3.0) {
  const MoveLeg& first = order.legs.front();
  const plan::TrajectorySample along = first.trajectory.at(0.0);
  const plan::PlanarSample start = first.path ? first.path->map(along) : plan::PlanarSample{};
  sim::CraneState3D initial;
  initial.x_m = first.path ? start.x_m : along.x_m;
  initial.y_m = start.y_m;
  initial.cable_m = along.cable_m;
  sim::CraneDrive drive =
      settings.bridge
          ? sim::CraneDrive(crane, lab_bridge(), initial,
                            sim::drive_settings(crane, lab_bridge(), settings.limits, settings.bridge->runway, 0.02,
                                                0.02, 0.1, 2.5e-4))
          : sim::CraneDrive(crane, sim::CraneState{initial.x_m, 0.0, 0.0, 0.0, initial.cable_m},
                            sim::drive_settings(crane, settings.limits, 0.02, 0.1, 2.5e-4));
  std::optional<sim::ReceivedCommand> accepted;
  sim::DriveStep drive_step;
  drive_step.braked = true;
  ControllerCore core(settings);
  core.execute(order);
  RouteRun run;
  run.planned_end_s = order.duration_s();
  const double period = 1e-3;
  std::optional<double> stop_command_s, rest_s;
  double run_until = run.planned_end_s + settle_s;
  const long max_ticks = std::lround((run.planned_end_s + 2.0 * settle_s + 60.0) / period);
  for (long i = 0; i < max_ticks; ++i) {
    const double t = i * period;
    if (t > run_until && (stop_command_s || core.mode() != Mode::kSettling)) break;
    if (!stop_command_s && events.estop_at_s && t >= *events.estop_at_s) {
      core.emergency_stop();
      stop_command_s = t;
    } else if (!stop_command_s && events.cancel_at_s && t >= *events.cancel_at_s) {
      core.cancel("");
      stop_command_s = t;
    }
    const sim::CraneState3D s = drive.state3d();
    Measurement m;
    m.crane_time_s = drive.time_s();
    m.x_m = s.x_m;
    m.xd_mps = s.xd_mps;
    m.y_m = s.y_m;
    m.yd_mps = s.yd_mps;
    m.cable_m = s.cable_m;
    m.cabled_mps = s.cabled_mps;
    m.theta_rad = s.theta_x_rad;
    m.thetad_radps = s.theta_xd_radps;
    m.theta_y_rad = s.theta_y_rad;
    m.theta_yd_radps = s.theta_yd_radps;
    m.braked = drive_step.braked;
    m.received_s = t;
    const StepOutput out = core.step(t, m);
    for (const LogEntry& line : out.log) run.log += line.text + "\n";
    for (const Status& st : out.reports) {
      if (st.refusals > 0 && run.refusal.empty()) run.refusal = st.refusal_code + ": " + st.refusal_text;
      const bool at_rest =
          st.state == Reported::kStopped || (st.state == Reported::kEmergencyStop && st.trolley_at_rest);
      if (stop_command_s && !rest_s && at_rest) {
        rest_s = t;
        run_until = t + settle_s;
      }
    }
    if (!run.refusal.empty()) break;
    const Command c = out.command.value_or(Command{0.0, s.cable_m, 0.0, 0.0, true});
    const sim::DriveCommand command{c.force_n, {c.cable_m, c.cabled_mps, c.cabledd_mps2}, c.brake, c.bridge_force_n};
    if (!drive.problem(command)) accepted = sim::ReceivedCommand{command, drive.time_s(), t};
    drive_step = drive.advance(accepted, period, t);
    const sim::CraneState3D next = drive.state3d();
    const double swing = sim::total_swing(next.theta_x_rad, next.theta_y_rad) * kDeg;
    run.swing_deg.emplace_back(t + period, swing);
    run.max_swing_deg = std::max(run.max_swing_deg, swing);
    const bool after = stop_command_s ? rest_s.has_value() : t + period >= run.planned_end_s;
    if (after) run.residual_swing_deg = std::max(run.residual_swing_deg, swing);
  }
  run.final_crane = drive.state3d();
  if (stop_command_s) run.stop_time_s = rest_s ? *rest_s - *stop_command_s : std::numeric_limits<double>::quiet_NaN();
  run.final_state = core.status().state;
  run.last_job_end = core.status().last_job_end;
  return run;
}

/// The status after handing `order` to a core that sees the crane at (x, y) with `cable`.
Status after_order(const ControllerCoreSettings& settings, MoveOrder order, double x, double y, double cable) {
  ControllerCore core(settings);
  Measurement m;
  m.x_m = x;
  m.y_m = y;
  m.cable_m = cable;
  core.step(0.0, m);
  core.execute(std::move(order));
  m.crane_time_s = m.received_s = 0.001;
  core.step(0.001, m);
  return core.status();
}

// --------------------------------------------------------------------------------- routes

TEST(ControllerRoute, ATwoLegRouteStopsAtItsCornerAndEndsOnTargetWithoutSwing) {
  const LRoute route;
  const MoveOrder order = route.order(0.0);
  const RouteRun r = run_route(order, bridge_controller());
  const double corner = route.corner_s(0.0);
  std::printf(
      "two-leg route (0.2, 0.2) -> (0.8, 0.2) -> (0.8, 1.2): %.2f s (legs %.2f + %.2f s), swing at the corner "
      "%.3g deg, max %.3g deg, residual %.3g deg, final error %.3g mm\n",
      r.planned_end_s, route.first.trajectory().duration_s(), route.second.trajectory().duration_s(),
      r.swing_between(corner - 0.005, corner + 0.005), r.max_swing_deg, r.residual_swing_deg,
      1e3 * std::hypot(r.final_crane.x_m - 0.8, r.final_crane.y_m - 1.2));
  EXPECT_EQ(r.refusal, "");
  EXPECT_NE(r.log.find("route of 2 legs (0.2, 0.2) m -> (0.8, 1.2) m"), std::string::npos) << r.log;
  EXPECT_EQ(r.final_state, Reported::kIdle);
  EXPECT_EQ(r.last_job_end, MoveEnd::kCompleted);
  EXPECT_DOUBLE_EQ(r.planned_end_s, route.first.trajectory().duration_s() + route.second.trajectory().duration_s());
  EXPECT_LT(r.residual_swing_deg, 0.01);
  EXPECT_LT(std::hypot(r.final_crane.x_m - 0.8, r.final_crane.y_m - 1.2), 1e-3);
  EXPECT_NEAR(r.final_crane.cable_m, 0.6, 1e-6);
}

TEST(ControllerRoute, AOneAxisRouteRunsItsLegsAlongTheRail) {
  // A crane without a bridge: lift while travelling 0.1 -> 0.5 m, then on to 0.9 m lowering.
  ControllerCoreSettings settings = bridge_controller();
  settings.bridge.reset();
  const plan::Task a{0.1, 0.5, 0.6, 0.4, 0.4}, b{0.5, 0.9, 0.4, 0.4, 0.6};
  auto pa = plan::plan_move(a, lab_rail(), plan::PlannerSettings{});
  auto pb = plan::plan_move(b, lab_rail(), plan::PlannerSettings{});
  ASSERT_TRUE(pa.ok() && pb.ok());
  const plan::Trajectory ta = plan::make_trajectory(a, pa.value()), tb = plan::make_trajectory(b, pb.value());
  const RouteRun r = run_route(MoveOrder{"rail", {MoveLeg{ta, std::nullopt, 0.0}, MoveLeg{tb, std::nullopt, ta.duration_s()}}},
                               settings);
  std::printf("one-axis route 0.1 -> 0.5 -> 0.9 m: %.2f s, residual %.3g deg, final error %.3g mm\n", r.planned_end_s,
              r.residual_swing_deg, 1e3 * std::abs(r.final_crane.x_m - 0.9));
  EXPECT_EQ(r.refusal, "");
  EXPECT_EQ(r.last_job_end, MoveEnd::kCompleted);
  EXPECT_LT(r.residual_swing_deg, 0.01);
  EXPECT_LT(std::abs(r.final_crane.x_m - 0.9), 1e-3);
  // The second leg from elsewhere on the rail is refused.
  const plan::Task c{0.55, 0.9, 0.4, 0.4, 0.6};
  auto pc = plan::plan_move(c, lab_rail(), plan::PlannerSettings{});
  ASSERT_TRUE(pc.ok());
  const Status s = after_order(settings,
                               MoveOrder{"off", {MoveLeg{ta, std::nullopt, 0.0},
                                                 MoveLeg{plan::make_trajectory(c, pc.value()), std::nullopt, 9.0}}},
                               0.1, 0.0, 0.6);
  EXPECT_NE(s.refusal_text.find("leg 2 of 2: the plan starts at 0.55 m, the legs before it end at 0.5 m"),
            std::string::npos)
      << s.refusal_text;
}

TEST(ControllerRoute, ARouteReportsItsWholeDuration) {
  const LRoute route;
  const Status s = after_order(bridge_controller(), route.order(0.5), 0.2, 0.2, 0.6);
  EXPECT_EQ(s.refusals, 0u) << s.refusal_text;
  EXPECT_EQ(s.state, Reported::kTracking);
  EXPECT_DOUBLE_EQ(s.move_duration_s, route.corner_s(0.5) + route.second.trajectory().duration_s());
}

TEST(ControllerRoute, LegsOverlappingPassTheCornerWithoutStoppingAndWithoutSwing) {
  // The second leg starts 1 s before the first ends: the two superpose (each axis its own leg).
  const LRoute route;
  const RouteRun stop = run_route(route.order(0.0), bridge_controller());
  const RouteRun blend = run_route(route.order(-1.0), bridge_controller());
  std::printf("corner passed 1 s early: %.2f s (stop at the corner %.2f s), max swing %.3g deg, residual %.3g deg, "
              "final error %.3g mm\n",
              blend.planned_end_s, stop.planned_end_s, blend.max_swing_deg, blend.residual_swing_deg,
              1e3 * std::hypot(blend.final_crane.x_m - 0.8, blend.final_crane.y_m - 1.2));
  EXPECT_EQ(blend.refusal, "");
  EXPECT_EQ(blend.last_job_end, MoveEnd::kCompleted);
  EXPECT_NEAR(blend.planned_end_s, stop.planned_end_s - 1.0, 1e-12);
  EXPECT_LT(blend.residual_swing_deg, 0.01);
  EXPECT_LT(std::hypot(blend.final_crane.x_m - 0.8, blend.final_crane.y_m - 1.2), 1e-3);
}

// ------------------------------------------------------------------------- refused routes

TEST(ControllerRoute, ARouteWhoseSecondLegDoesNotStartWhereTheFirstEndsIsRefused) {
  const LRoute route;
  const plan::PathPlan off = path(0.8, 0.25, 0.8, 1.2, 0.4, 0.4, 0.6);
  const MoveOrder order{"j", {leg(route.first, 0.0), leg(off, route.corner_s(0.0))}};
  const Status s = after_order(bridge_controller(), order, 0.2, 0.2, 0.6);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_EQ(s.refusal_code, "plan_rejected_by_controller");
  EXPECT_NE(s.refusal_text.find("leg 2 of 2: the plan starts at (0.8, 0.25) m, the legs before it end at (0.8, 0.2) m"),
            std::string::npos)
      << s.refusal_text;
  EXPECT_EQ(s.state, Reported::kIdle);
  // At another cable than the first leg ends with.
  const plan::PathPlan lower = path(0.8, 0.2, 0.8, 1.2, 0.5, 0.5, 0.6);
  const Status c = after_order(bridge_controller(), MoveOrder{"j", {leg(route.first, 0.0), leg(lower, 10.0)}}, 0.2,
                               0.2, 0.6);
  EXPECT_NE(c.refusal_text.find("leg 2 of 2: the plan starts with a 0.5 m cable, the leg before it ends with a 0.4 m "
                                "cable"),
            std::string::npos)
      << c.refusal_text;
  // A leg that starts before the one before it.
  const Status early = after_order(bridge_controller(),
                                   MoveOrder{"j", {leg(route.first, 0.0), leg(route.second, 2.0), leg(route.second, 1.0)}},
                                   0.2, 0.2, 0.6);
  EXPECT_NE(early.refusal_text.find("leg 3 starts at 1 s, before the leg before it (2 s)"), std::string::npos)
      << early.refusal_text;
  const Status none = after_order(bridge_controller(), MoveOrder{"j", std::vector<MoveLeg>{}}, 0.2, 0.2, 0.6);
  EXPECT_EQ(none.refusal_text, "the plan has no leg");
}

TEST(ControllerRoute, OverlappingLegsFasterTogetherThanAnAxisIsRefused) {
  // Two legs along the rail, the second starting as the first reaches its cruise: together the
  // trolley would be faster than its 0.3 m/s.
  const plan::PathPlan a = path(0.05, 0.5, 0.6, 0.5, 0.4, 0.4, 0.4);
  const plan::PathPlan b = path(0.6, 0.5, 0.95, 0.5, 0.4, 0.4, 0.4);
  ASSERT_GT(a.trajectory().tf2_s(), a.trajectory().tf1_s());  // it cruises, at 0.3 m/s
  const MoveOrder order{"j", {leg(a, 0.0), leg(b, a.trajectory().tf1_s())}};
  const Status s = after_order(bridge_controller(), order, 0.05, 0.5, 0.4);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_NE(s.refusal_text.find("the trolley's speed"), std::string::npos) << s.refusal_text;
  EXPECT_NE(s.refusal_text.find("beyond its limit 0.3 m/s"), std::string::npos) << s.refusal_text;
  EXPECT_NE(s.refusal_text.find("where legs overlap"), std::string::npos) << s.refusal_text;
}

// ---------------------------------------------------------------------------------- floor

TEST(ControllerRoute, APlanThroughABlockedRegionIsRefusedAndOneHighEnoughOverItIsAccepted) {
  // The press stands 0.55 m high across the path y = 0.5; the load hangs 0.1 m below the hook, so
  // it clears the press (by 5 cm) at a cable of 0.45 m or shorter.
  ControllerCoreSettings settings = bridge_controller();
  settings.floor = hall(0.45, 0.55, 0.4, 0.6, 0.55);
  const plan::PathPlan low = path(0.1, 0.5, 0.9, 0.5, 0.6, 0.6, 0.6);
  const plan::PathPlan high = path(0.1, 0.5, 0.9, 0.5, 0.6, 0.35, 0.6);
  MoveOrder low_order{"low", low.trajectory(), 0.0, low.frame()};
  low_order.load_height_m = 0.1;
  MoveOrder high_order{"high", high.trajectory(), 0.0, high.frame()};
  high_order.load_height_m = 0.1;
  const Status refused = after_order(settings, low_order, 0.1, 0.5, 0.6);
  std::printf("through the press: %s\n", refused.refusal_text.c_str());
  EXPECT_EQ(refused.refusals, 1u);
  EXPECT_EQ(refused.refusal_code, "plan_rejected_by_controller");
  EXPECT_NE(refused.refusal_text.find("the load does not clear the floor: load 0.500 m above floor over region 'press' "
                                      "(needs 0.600 m)"),
            std::string::npos)
      << refused.refusal_text;
  const Status accepted = after_order(settings, high_order, 0.1, 0.5, 0.6);
  EXPECT_EQ(accepted.refusals, 0u) << accepted.refusal_text;
  EXPECT_EQ(accepted.state, Reported::kTracking);
  // The floor bites: without it the low plan is accepted.
  const Status without = after_order(bridge_controller(), low_order, 0.1, 0.5, 0.6);
  EXPECT_EQ(without.refusals, 0u) << without.refusal_text;
  // And it runs: the high plan over the press to the end, without swing.
  const RouteRun r = run_route(high_order, settings);
  EXPECT_EQ(r.last_job_end, MoveEnd::kCompleted) << r.refusal;
  EXPECT_LT(r.residual_swing_deg, 0.01);
}

TEST(ControllerRoute, TheCheckOfARouteOverAFloorIsQuick) {
  // What a plan's arrival costs the control loop: the check of the two-leg route with a region on
  // the floor (printed, not asserted: the machine's speed varies).
  ControllerCoreSettings settings = bridge_controller();
  settings.floor = hall(0.3, 0.5, 0.6, 0.9, 0.3);
  const LRoute route;
  ControllerCore core(settings);
  Measurement m;
  m.x_m = m.y_m = 0.2;
  m.cable_m = 0.6;
  core.step(0.0, m);
  core.execute(route.order(0.0));
  m.crane_time_s = m.received_s = 0.001;
  const auto t0 = std::chrono::steady_clock::now();
  core.step(0.001, m);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("check of the two-leg route (%.2f s) with a floor: %.2f ms\n", route.order(0.0).duration_s(), ms);
  EXPECT_EQ(core.status().refusals, 0u) << core.status().refusal_text;
  EXPECT_EQ(core.mode(), Mode::kTracking);
}

TEST(ControllerRoute, AHeavierLoadHangingLowerIsRefusedOverTheSameRegion) {
  // The same high plan: a load 0.3 m tall reaches below the press's clearance.
  ControllerCoreSettings settings = bridge_controller();
  settings.floor = hall(0.45, 0.55, 0.4, 0.6, 0.55);
  const plan::PathPlan high = path(0.1, 0.5, 0.9, 0.5, 0.6, 0.35, 0.6);
  MoveOrder order{"tall", high.trajectory(), 0.0, high.frame()};
  order.load_height_m = 0.3;
  const Status s = after_order(settings, order, 0.1, 0.5, 0.6);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_NE(s.refusal_text.find("region 'press'"), std::string::npos) << s.refusal_text;
}

TEST(ControllerRoute, AOneAxisJobOverARegionIsRefused) {
  // A crane without a bridge stands at y = 0: a region across it blocks a plain job of the trolley.
  ControllerCoreSettings settings = bridge_controller();
  settings.bridge.reset();
  settings.floor = hall(0.45, 0.55, -0.1, 0.1, 0.55);
  const plan::Task task{0.1, 0.9, 0.6, 0.6, 0.6};
  auto planned = plan::plan_move(task, lab_rail(), plan::PlannerSettings{});
  ASSERT_TRUE(planned.ok());
  MoveOrder order{"j", plan::make_trajectory(task, planned.value())};
  order.load_height_m = 0.1;
  const Status s = after_order(settings, order, 0.1, 0.0, 0.6);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_NE(s.refusal_text.find("over region 'press'"), std::string::npos) << s.refusal_text;
  settings.floor.regions.front().y_min_m = 0.2;  // beside the rail: nothing in the way
  settings.floor.regions.front().y_max_m = 0.4;
  EXPECT_EQ(after_order(settings, order, 0.1, 0.0, 0.6).refusals, 0u);
}

// ------------------------------------------------------------------------ the move's pendulum

TEST(ControllerRoute, TheMovesOwnPendulumStopsItWithLessSwing) {
  // The empty hook: its pendulum is the cable + 0.25 m (the load's is the model's, the cable + 0),
  // and it weighs 0.3 kg. The plan is designed for the hook's pendulum; it is cancelled half-way
  // (a stop ramp, planned for the pendulum the controller believes in). Told the move's pendulum
  // (pendulum_offset_m), the controller stops it with less swing than one that assumes the load's.
  sim::CraneParams hook;
  hook.payload_mass_kg = 0.3;
  hook.pendulum_offset_m = 0.25;
  const plan::PathPlan p = path(0.1, 0.1, 0.9, 1.3, 0.6, 0.4, 0.6, 0.25);
  MoveOrder told{"told", p.trajectory(), 0.3, p.frame()};
  told.pendulum_offset_m = 0.25;
  const MoveOrder untold{"untold", p.trajectory(), 0.3, p.frame()};
  Events cancel;
  cancel.cancel_at_s = 0.5 * p.trajectory().duration_s();
  for (const ControlMode mode : {ControlMode::kPdFf, ControlMode::kPdFfSwing}) {
    ControllerCoreSettings settings = bridge_controller();
    settings.pd.mode = mode;
    const RouteRun with = run_route(told, settings, {}, hook);
    const RouteRun without = run_route(untold, settings, {}, hook);
    const RouteRun stop_with = run_route(told, settings, cancel, hook);
    const RouteRun stop_without = run_route(untold, settings, cancel, hook);
    std::printf("hook pendulum cable + 0.25 m, mode %s: residual %.3g deg told, %.3g deg untold; cancelled half-way: "
                "%.3g deg told, %.3g deg untold\n",
                mode == ControlMode::kPdFf ? "pd-ff" : "pd-ff-swing", with.residual_swing_deg,
                without.residual_swing_deg, stop_with.residual_swing_deg, stop_without.residual_swing_deg);
    EXPECT_EQ(with.last_job_end, MoveEnd::kCompleted) << with.refusal;
    EXPECT_LT(with.residual_swing_deg, 0.01);
    EXPECT_EQ(stop_with.last_job_end, MoveEnd::kStopped) << stop_with.refusal;
    EXPECT_LT(stop_with.residual_swing_deg, 0.01);
    EXPECT_LT(stop_with.residual_swing_deg, stop_without.residual_swing_deg);
  }
}

TEST(ControllerRoute, APlanDesignedForAnotherPendulumThanTheMovesIsRefused) {
  const plan::PathPlan p = path(0.1, 0.1, 0.9, 1.3, 0.6, 0.4, 0.6, 0.0);
  MoveOrder order{"j", p.trajectory(), 0.3, p.frame()};
  order.pendulum_offset_m = 0.25;
  const Status s = after_order(bridge_controller(), order, 0.1, 0.1, 0.6);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_NE(s.refusal_text.find("designed for a pendulum of the cable + 0 m, the move's pendulum is the cable + 0.25 m"),
            std::string::npos)
      << s.refusal_text;
}

// ---------------------------------------------------------------------------------- stops

TEST(ControllerRoute, ACancelAtACornerHoldsThereAndStopsAtOnce) {
  // A route that pauses 1 s at its corner, cancelled half-way into the pause.
  const LRoute route;
  Events events;
  events.cancel_at_s = route.corner_s(0.5);
  const RouteRun r = run_route(route.order(1.0), bridge_controller(), events);
  ASSERT_TRUE(r.stop_time_s.has_value());
  std::printf("cancel at the corner: at rest after %.3f s, %.3g mm from the corner, residual %.3g deg\n",
              *r.stop_time_s, 1e3 * std::hypot(r.final_crane.x_m - 0.8, r.final_crane.y_m - 0.2),
              r.residual_swing_deg);
  EXPECT_NE(r.log.find("cancel: swing-free stop, at rest in 0 s where it is, at a corner of its route"),
            std::string::npos)
      << r.log;
  EXPECT_LT(*r.stop_time_s, 0.01);
  EXPECT_EQ(r.last_job_end, MoveEnd::kStopped);
  EXPECT_EQ(r.final_state, Reported::kIdle);
  EXPECT_LT(std::hypot(r.final_crane.x_m - 0.8, r.final_crane.y_m - 0.2), 1e-3);
  EXPECT_LT(r.residual_swing_deg, 0.01);
}

TEST(ControllerRoute, ACancelInTheSecondLegStopsAlongItsPathWithoutSwing) {
  const LRoute route;
  Events events;
  events.cancel_at_s = route.corner_s(0.0) + 0.4 * route.second.trajectory().duration_s();
  const RouteRun r = run_route(route.order(0.0), bridge_controller(), events);
  ASSERT_TRUE(r.stop_time_s.has_value());
  const plan::PathFrame frame = route.second.frame();
  std::printf("cancel in the second leg: at rest after %.3f s, at (%.4f, %.4f) m, %.3g mm off its path, residual "
              "%.3g deg\n",
              *r.stop_time_s, r.final_crane.x_m, r.final_crane.y_m,
              1e3 * std::abs(frame.across_m(r.final_crane.x_m, r.final_crane.y_m)), r.residual_swing_deg);
  EXPECT_NE(r.log.find("along the path"), std::string::npos) << r.log;
  EXPECT_EQ(r.last_job_end, MoveEnd::kStopped);
  EXPECT_EQ(r.final_state, Reported::kIdle);
  EXPECT_LT(std::abs(frame.across_m(r.final_crane.x_m, r.final_crane.y_m)), 1e-3);
  EXPECT_GT(frame.along_m(r.final_crane.x_m, r.final_crane.y_m), 0.05);
  EXPECT_LT(frame.along_m(r.final_crane.x_m, r.final_crane.y_m), route.second.length_m() - 0.05);
  EXPECT_LT(r.residual_swing_deg, 0.01);
}

TEST(ControllerRoute, ACancelInTheFirstLegStartsNoFurtherLeg) {
  const LRoute route;
  Events events;
  events.cancel_at_s = 0.5 * route.first.trajectory().duration_s();
  const RouteRun r = run_route(route.order(0.0), bridge_controller(), events);
  ASSERT_TRUE(r.stop_time_s.has_value());
  EXPECT_EQ(r.last_job_end, MoveEnd::kStopped);
  EXPECT_LT(std::abs(r.final_crane.y_m - 0.2), 1e-3);  // still on the first leg's line
  EXPECT_LT(r.final_crane.x_m, 0.8);
  EXPECT_LT(r.residual_swing_deg, 0.01);
}

TEST(ControllerRoute, ACancelWhereLegsOverlapStopsEachAxisWithoutSwing) {
  const LRoute route;
  Events events;
  events.cancel_at_s = route.corner_s(-1.0) + 0.5;  // both legs running
  const RouteRun r = run_route(route.order(-1.0), bridge_controller(), events);
  ASSERT_TRUE(r.stop_time_s.has_value());
  std::printf("cancel where the legs overlap: at rest after %.3f s at (%.4f, %.4f) m, residual %.3g deg\n",
              *r.stop_time_s, r.final_crane.x_m, r.final_crane.y_m, r.residual_swing_deg);
  EXPECT_NE(r.log.find("each axis stops on its own"), std::string::npos) << r.log;
  EXPECT_EQ(r.last_job_end, MoveEnd::kStopped);
  EXPECT_EQ(r.final_state, Reported::kIdle);
  EXPECT_LT(r.final_crane.y_m, 1.2);
  EXPECT_LT(r.residual_swing_deg, 0.01);
}

TEST(ControllerRoute, AStopRampThatWouldNotClearTheFloorGivesWayToThePlansOwnEnd) {
  // Lowering 0.3 -> 0.6 m while accelerating, cancelled at 0.94 s: the stop ramp's hoist coasts on
  // to 0.66 m, the load 0.44 m above the floor where the trolley comes to rest (x 0.31 m); the
  // plan itself never lowers it below 0.5 m. Over a stack 0.42 m high there (clearance 5 cm) the
  // ramp does not clear: the plan's own deceleration is the stop, to its end.
  const plan::PathPlan p = path(0.1, 0.5, 0.9, 0.5, 0.3, 0.6, 0.6);
  MoveOrder order{"j", p.trajectory(), 0.0, p.frame()};
  order.load_height_m = 0.1;
  Events cancel;
  cancel.cancel_at_s = 0.5 * p.trajectory().tf1_s();
  const RouteRun free = run_route(order, bridge_controller(), cancel);
  ControllerCoreSettings settings = bridge_controller();
  settings.floor = hall(0.28, 0.34, 0.4, 0.6, 0.42);
  const RouteRun stacked = run_route(order, settings, cancel);
  std::printf("cancel lowering at %.2f s: nothing on the floor, at rest at x %.4f m with a %.4f m cable; over the "
              "stack at x %.4f m with %.4f m\n",
              *cancel.cancel_at_s, free.final_crane.x_m, free.final_crane.cable_m, stacked.final_crane.x_m,
              stacked.final_crane.cable_m);
  EXPECT_NE(free.log.find("along the path"), std::string::npos) << free.log;
  EXPECT_GT(free.final_crane.cable_m, 0.62);
  EXPECT_LT(free.final_crane.x_m, 0.34);
  EXPECT_EQ(stacked.refusal, "");
  EXPECT_NE(stacked.log.find("(the plan's own deceleration)"), std::string::npos) << stacked.log;
  EXPECT_EQ(stacked.last_job_end, MoveEnd::kStopped);
  EXPECT_NEAR(stacked.final_crane.x_m, 0.9, 1e-3);
  EXPECT_LT(stacked.residual_swing_deg, 0.01);
}

TEST(ControllerRoute, AnEmergencyStopInTheSecondLegBrakesAndLatches) {
  const LRoute route;
  Events events;
  events.estop_at_s = route.corner_s(0.0) + 0.5 * route.second.trajectory().duration_s();
  const RouteRun r = run_route(route.order(0.0), bridge_controller(), events);
  ASSERT_TRUE(r.stop_time_s.has_value());
  std::printf("emergency stop in the second leg: at rest after %.3f s at (%.4f, %.4f) m, max swing %.3g deg\n",
              *r.stop_time_s, r.final_crane.x_m, r.final_crane.y_m, r.max_swing_deg);
  EXPECT_LT(*r.stop_time_s, 1.0);
  EXPECT_EQ(r.final_state, Reported::kEmergencyStop);
  EXPECT_NE(r.log.find("latched until reset"), std::string::npos) << r.log;
  EXPECT_LT(std::abs(r.final_crane.xd_mps), 0.005);
  EXPECT_LT(std::abs(r.final_crane.yd_mps), 0.005);
}

}  // namespace
}  // namespace crane::control
