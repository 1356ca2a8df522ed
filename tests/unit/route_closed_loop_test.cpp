// The offline closed loop of a route (control::run_route_closed_loop): routes of plan::plan_route
// over and around blocked regions, tracked by the planar PD law on the simulated crane
// (sim::CraneDrive), swing-free and clear of the floor as measured on the simulated state.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>

#include "crane/control/closed_loop.h"
#include "crane/plan/floor.h"
#include "crane/plan/route.h"
#include "crane/sim/crane_dynamics.h"
#include "crane/sim/crane_dynamics_3d.h"
#include "lab_crane.h"

namespace crane::control {
namespace {

// configs/lab-hall.yaml's crane (tests/support/lab_crane.h).
using test::lab_bridge;
using test::lab_rail;
using test::lab_runway;

/// Its hall: the hoist 1.2 m up, 0.05 m clearance, the pallets (top 0.3 m: cleared by lifting)
/// and the machine (top 1.0 m: too tall, go round).
plan::Floor hall() {
  return test::lab_hall({{"pallets", 0.4, 0.6, 0.1, 0.4, 0.3}, {"machine", 0.0, 0.6, 0.6, 0.9, 1.0}});
}

/// press-feed (0.8, 1.3), cable 0.6 m, to bay-a (0.2, 0.2), cable 0.8 m, a load 0.1 m high.
plan::RouteTask press_feed_to_bay_a() {
  plan::RouteTask task;
  task.start_x_m = 0.8;
  task.start_y_m = 1.3;
  task.start_cable_m = 0.6;
  task.target_x_m = 0.2;
  task.target_y_m = 0.2;
  task.target_cable_m = 0.8;
  task.load_height_m = 0.1;
  return task;
}

/// The lab controller's law (700 / 200, feedforward) on the crane with its bridge.
ControllerCoreSettings law(bool bridge = true) {
  ControllerCoreSettings s;
  s.pd.gains = {700.0, 200.0};
  s.pd.mode = ControlMode::kPdFf;
  s.pd.model = sim::CraneParams{};
  s.limits = lab_rail();
  if (bridge) s.bridge = BridgeAxisSettings{lab_runway(), lab_bridge(), 1.0};
  return s;
}

ClosedLoopSettings loop_settings() {
  ClosedLoopSettings loop;
  loop.settle_s = 3.0;
  return loop;
}

plan::RoutePlan route(const plan::RouteTask& task, const plan::Floor& floor, bool blend,
                      const std::optional<plan::RunwayLimits>& runway = lab_runway()) {
  plan::RouteSettings settings;
  settings.blend_corners = blend;
  auto planned = plan::plan_route(task, floor, lab_rail(), runway, plan::PlannerSettings{}, settings);
  EXPECT_TRUE(planned.ok()) << (planned.ok() ? "" : planned.error().message);
  return std::move(planned).value();
}

TEST(RouteClosedLoop, RoundTheMachineIsSwingFreeAndClearsTheFloor) {
  for (bool blend : {false, true}) {
    SCOPED_TRACE(blend ? "blended corners" : "stop at every corner");
    const plan::RoutePlan r = route(press_feed_to_bay_a(), hall(), blend);
    ASSERT_GE(r.legs().size(), 2u);
    const RouteClosedLoopResult result =
        run_route_closed_loop(r, law(), sim::CraneParams{}, lab_bridge(), loop_settings(), {hall(), 0.1});
    EXPECT_LT(result.residual_swing_deg, 0.01);
    EXPECT_LT(result.final_position_error_mm, 1.0);
    EXPECT_NEAR(result.final_crane.cable_m, 0.8, 1e-3);
    EXPECT_NEAR(result.duration_s, r.duration_s(), 1e-12);
    // The load passes over the pallets' corner, as planned, and keeps the clearance there.
    ASSERT_TRUE(std::isfinite(result.min_clearance_m));
    EXPECT_GE(result.min_clearance_m, hall().clearance_m - 1e-5);
    EXPECT_NEAR(result.min_clearance_m, r.min_clearance_m(), 2e-3);
  }
}

TEST(RouteClosedLoop, TheMeasuredClearanceIsThatOfTheSimulatedLoad) {
  const plan::RoutePlan r = route(press_feed_to_bay_a(), hall(), true);
  const auto measure = [&](double load_height_m) {
    return run_route_closed_loop(r, law(), sim::CraneParams{}, lab_bridge(), loop_settings(),
                                 {hall(), load_height_m})
        .min_clearance_m;
  };
  // A load 2 cm taller than planned comes 2 cm closer: below the clearance.
  EXPECT_NEAR(measure(0.12), measure(0.1) - 0.02, 1e-9);
  EXPECT_LT(measure(0.12), hall().clearance_m);
  // An empty floor measures nothing.
  EXPECT_EQ(
      run_route_closed_loop(r, law(), sim::CraneParams{}, lab_bridge(), loop_settings()).min_clearance_m,
      std::numeric_limits<double>::infinity());
}

TEST(RouteClosedLoop, TheEmptyHookSwingsItsOwnPendulum) {
  // The hook alone: 0.1 kg and a pendulum 5 cm longer than the cable, in the truth and the model.
  plan::RouteTask task = press_feed_to_bay_a();
  task.pendulum_offset_m = 0.05;
  task.load_height_m = 0.05;
  const plan::RoutePlan r = route(task, hall(), true);
  sim::CraneParams hook;
  hook.payload_mass_kg = 0.1;
  hook.pendulum_offset_m = 0.05;
  ControllerCoreSettings empty = law();
  empty.pd.model = hook;
  const RouteClosedLoopResult matched =
      run_route_closed_loop(r, empty, hook, lab_bridge(), loop_settings(), {hall(), 0.05});
  EXPECT_LT(matched.residual_swing_deg, 0.01);
  EXPECT_GE(matched.min_clearance_m, hall().clearance_m - 1e-5);
  // The same plan on the loaded crane's pendulum (offset 0) swings after it: the offset bites.
  const RouteClosedLoopResult mismatched =
      run_route_closed_loop(r, law(), sim::CraneParams{}, lab_bridge(), loop_settings(), {hall(), 0.05});
  EXPECT_GT(mismatched.residual_swing_deg, 10.0 * matched.residual_swing_deg);
}

TEST(RouteClosedLoop, ACraneWithoutABridgeTracksItsRouteOnItsRail) {
  plan::RouteTask task;
  task.start_x_m = 0.05;
  task.start_cable_m = 0.4;
  task.target_x_m = 0.9;
  task.target_cable_m = 0.6;
  task.load_height_m = 0.1;
  plan::Floor floor = hall();
  floor.regions = {{"stand", 0.4, 0.5, -0.1, 0.1, 0.3}};  // on the rail's line, cleared by lifting
  const plan::RoutePlan r = route(task, floor, false, std::nullopt);
  const RouteClosedLoopResult result =
      run_route_closed_loop(r, law(false), sim::CraneParams{}, std::nullopt, loop_settings(), {floor, 0.1});
  EXPECT_LT(result.residual_swing_deg, 0.01);
  EXPECT_LT(result.final_position_error_mm, 1.0);
  EXPECT_EQ(result.final_crane.y_m, 0.0);
  EXPECT_EQ(result.max_bridge_force_n, 0.0);
  EXPECT_GE(result.min_clearance_m, floor.clearance_m - 1e-5);
}

}  // namespace
}  // namespace crane::control
