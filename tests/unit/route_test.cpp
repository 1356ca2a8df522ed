// plan_route (plan/route.h) and the floor check (plan/floor.h) on the lab crane with a bridge
// (configs/lab-crane-3d.yaml: rail 0-1 m, runway 0-1.5 m, cable 0.2-0.8 m) in a hall whose hoist
// sits 1.2 m above the floor.

#include "crane/plan/route.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "crane/model/kinematics.h"
#include "crane/plan/floor.h"
#include "crane/sim/crane_dynamics_3d.h"
#include "lab_crane.h"

namespace {

using namespace crane;
using plan::BlockedRegion;
using plan::Floor;
using plan::RoutePlan;
using plan::RouteSettings;
using plan::RouteTask;

plan::CraneLimits lab_trolley() { return test::lab_rail(); }
const plan::RunwayLimits kRunway = test::lab_runway();
plan::PlannerSettings planner() { return plan::PlannerSettings{}; }

constexpr double kLoadHeightM = 0.1;

Floor hall(std::vector<BlockedRegion> regions) { return test::lab_hall(std::move(regions)); }

/// Too tall at the shortest cable: 1.2 − 0.2 − 0.1 = 0.9 m < 0.9 + 0.05.
BlockedRegion press() { return {"press", 0.3, 0.7, 0.6, 0.9, 0.9}; }

RouteTask move(double x0, double y0, double x1, double y1, double cable = 0.7) {
  RouteTask t;
  t.start_x_m = x0;
  t.start_y_m = y0;
  t.target_x_m = x1;
  t.target_y_m = y1;
  t.start_cable_m = t.target_cable_m = cable;
  t.load_height_m = kLoadHeightM;
  return t;
}

/// The exact 3-D swing integrated (RK4, 1 ms) under the route's axis accelerations and cable,
/// from rest; returns the amplitude of the swing left at the end.
double exact_residual(const RoutePlan& route, double gravity = 9.81) {
  struct S {
    double tx, txd, ty, tyd;
  };
  const auto rate = [&](const S& s, double t) {
    const plan::PlanarSample k = route.at(t);
    const auto [a, b] = sim::swing_accelerations(s.tx, s.txd, s.ty, s.tyd, k.xdd_mps2, k.ydd_mps2,
                                                 {k.cable_m, k.cabled_mps, k.cabledd_mps2}, gravity);
    return S{s.txd, a, s.tyd, b};
  };
  const auto add = [](const S& s, const S& k, double h) {
    return S{s.tx + h * k.tx, s.txd + h * k.txd, s.ty + h * k.ty, s.tyd + h * k.tyd};
  };
  S s{0, 0, 0, 0};
  const int n = static_cast<int>(std::ceil(route.duration_s() / 1e-3));
  const double h = route.duration_s() / n;
  for (int i = 0; i < n; ++i) {
    const double t = i * h;
    const S k1 = rate(s, t), k2 = rate(add(s, k1, h / 2), t + h / 2), k3 = rate(add(s, k2, h / 2), t + h / 2),
            k4 = rate(add(s, k3, h), t + h);
    s = S{s.tx + h / 6 * (k1.tx + 2 * k2.tx + 2 * k3.tx + k4.tx),
          s.txd + h / 6 * (k1.txd + 2 * k2.txd + 2 * k3.txd + k4.txd),
          s.ty + h / 6 * (k1.ty + 2 * k2.ty + 2 * k3.ty + k4.ty),
          s.tyd + h / 6 * (k1.tyd + 2 * k2.tyd + 2 * k3.tyd + k4.tyd)};
  }
  const double w = std::sqrt(gravity / route.at(route.duration_s()).cable_m);
  return std::hypot(std::hypot(s.tx, s.txd / w), std::hypot(s.ty, s.tyd / w));
}

void expect_clears(const RoutePlan& route, const Floor& floor) {
  const auto v = plan::check_clearance(floor, route.samples(0.002), kLoadHeightM);
  EXPECT_FALSE(v.has_value()) << v->text();
  EXPECT_GE(route.min_clearance_m(), floor.clearance_m);
}

TEST(Floor, LoadPointHangsBelowTheHookWithTheSwing) {
  plan::PlanarSample s;
  s.x_m = 0.5;
  s.y_m = 0.2;
  s.cable_m = 0.6;
  s.theta_x_rad = 0.1;
  s.theta_y_rad = -0.05;
  const plan::LoadPoint p = plan::load_point(s, 1.2, 0.1);
  EXPECT_NEAR(p.x_m, 0.5 + 0.6 * std::sin(0.1) * std::cos(0.05), 1e-12);
  EXPECT_NEAR(p.y_m, 0.2 - 0.6 * std::sin(0.05), 1e-12);
  EXPECT_NEAR(p.bottom_m, 1.2 - 0.6 * std::cos(0.1) * std::cos(0.05) - 0.1, 1e-12);
}

TEST(Floor, CheckClearanceCatchesARegionPassedBetweenSamples) {
  const Floor floor = hall({{"post", 0.49, 0.51, 0.0, 1.0, 0.5}});
  plan::PlanarSample a, b;
  a.cable_m = b.cable_m = 0.6;  // bottom 0.5 m: needs 0.55
  a.x_m = 0.4;
  b.x_m = 0.6;
  b.time_s = 1.0;
  const auto v = plan::check_clearance(floor, {a, b}, 0.1);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->region, "post");
  EXPECT_NEAR(v->needed_m, 0.55, 1e-12);
  EXPECT_NE(v->text().find("region 'post'"), std::string::npos) << v->text();
  a.cable_m = b.cable_m = 0.5;
  EXPECT_FALSE(plan::check_clearance(floor, {a, b}, 0.1).has_value());
}

TEST(Route, EmptyFloorIsOneLegEqualToPlanPath) {
  const RouteTask task = move(0.1, 0.2, 0.8, 1.2);
  auto route = plan::plan_route(task, hall({}), lab_trolley(), kRunway, planner());
  ASSERT_TRUE(route) << route.error().message;
  ASSERT_EQ(route->legs().size(), 1u);
  auto direct = plan::plan_path({0.1, 0.2, 0.8, 1.2, 0.7, 0.7, 0.7, 0.0}, lab_trolley(), kRunway, planner());
  ASSERT_TRUE(direct);
  EXPECT_DOUBLE_EQ(route->duration_s(), direct->trajectory().duration_s());
  EXPECT_DOUBLE_EQ(route->legs()[0].plan.objective, direct->plan().objective);
  for (double t = 0.0; t <= route->duration_s(); t += 0.1) {
    EXPECT_NEAR(route->at(t).x_m, direct->at(t).x_m, 1e-12);
    EXPECT_NEAR(route->at(t).y_m, direct->at(t).y_m, 1e-12);
    EXPECT_NEAR(route->at(t).theta_y_rad, direct->at(t).theta_y_rad, 1e-12);
  }
  EXPECT_EQ(route->min_clearance_m(), std::numeric_limits<double>::infinity());
}

TEST(Route, ARegionLowEnoughIsClearedByLifting) {
  // Needs 0.45 m, planned with the 5 mm height margin: the load clears it at cable
  // ≤ 1.2 − 0.1 − 0.455 = 0.645 m (the ends are at 0.7 m).
  const Floor floor = hall({{"stack", 0.4, 0.6, 0.1, 0.3, 0.4}});
  auto route = plan::plan_route(move(0.05, 0.2, 0.95, 0.2), floor, lab_trolley(), kRunway, planner());
  ASSERT_TRUE(route) << route.error().message;
  EXPECT_NEAR(route->travel_cable_m(), 0.645, 1e-5);
  EXPECT_LE(route->travel_cable_m(), 0.645);
  // A longer cable would not keep the margin: 1.2 − (Lf + 1 mm) − 0.1 < 0.455.
  EXPECT_LT(1.2 - (route->travel_cable_m() + 1e-3) - kLoadHeightM, 0.455);
  expect_clears(*route, floor);
  // It does pass over the stack, the clearance and the margin above it.
  EXPECT_GE(route->min_clearance_m(), 0.055 - 1e-6);
  EXPECT_LT(route->min_clearance_m(), 0.055 + 1e-3);
  // Without the margin it lifts exactly as far as the clearance asks.
  RouteSettings no_margin;
  no_margin.height_margin_m = 0.0;
  const auto exact = plan::plan_route(move(0.05, 0.2, 0.95, 0.2), floor, lab_trolley(), kRunway, planner(), no_margin);
  ASSERT_TRUE(exact) << exact.error().message;
  EXPECT_NEAR(exact->travel_cable_m(), 0.65, 1e-5);
  EXPECT_EQ(route->waypoints().size(), 2u);
  // Asked to travel at 0.7 m, the stack is too tall there: the route goes round it instead.
  RouteTask at_end_cable = move(0.05, 0.2, 0.95, 0.2);
  at_end_cable.travel_cable_m = 0.7;
  auto around = plan::plan_route(at_end_cable, floor, lab_trolley(), kRunway, planner());
  ASSERT_TRUE(around) << around.error().message;
  EXPECT_GE(around->legs().size(), 2u);
  expect_clears(*around, floor);
}

TEST(Route, ARegionTooTallIsGoneRound) {
  const Floor floor = hall({press()});
  auto route = plan::plan_route(move(0.5, 0.2, 0.5, 1.3), floor, lab_trolley(), kRunway, planner());
  ASSERT_TRUE(route) << route.error().message;
  EXPECT_GE(route->legs().size(), 2u);
  EXPECT_FALSE(route->blended());
  expect_clears(*route, floor);
  for (const plan::RouteLeg& leg : route->legs()) {
    const plan::PlanarSample end = leg.frame.map(leg.trajectory.at(leg.duration_s()));
    EXPECT_NEAR(end.xd_mps, 0.0, 1e-9);
    EXPECT_NEAR(end.yd_mps, 0.0, 1e-9);
    EXPECT_NEAR(end.swing_rad, 0.0, 1e-9);
    EXPECT_NEAR(end.swing_rate_radps, 0.0, 1e-9);
    EXPECT_NEAR(end.x_m, leg.task.target_x_m, 1e-9);
    EXPECT_NEAR(end.y_m, leg.task.target_y_m, 1e-9);
  }
  EXPECT_EQ(route->stop_at_corners_duration_s(), route->duration_s());
  // Each leg swing-free in the exact 3-D model: nothing left at the end.
  EXPECT_LT(exact_residual(*route), 1e-4);
  const auto w = route->waypoints();
  EXPECT_EQ(w.front(), std::make_pair(0.5, 0.2));
  EXPECT_EQ(w.back(), std::make_pair(0.5, 1.3));
}

TEST(Route, ALocationBesideATallRegionIsReached) {
  // bay-b 3 cm beyond the press's far side: within the press's widening for the swing.
  const Floor floor = hall({press()});
  for (bool blend : {false, true}) {
    RouteSettings settings;
    settings.blend_corners = blend;
    auto route =
        plan::plan_route(move(0.5, 0.2, 0.5, 0.93), floor, lab_trolley(), kRunway, planner(), settings);
    ASSERT_TRUE(route) << route.error().message;
    EXPECT_GE(route->legs().size(), 2u);
    expect_clears(*route, floor);
    EXPECT_NEAR(route->at(route->duration_s()).y_m, 0.93, 1e-9);
  }
  // A target on the press itself has no route.
  auto on_it = plan::plan_route(move(0.5, 0.2, 0.5, 0.8), floor, lab_trolley(), kRunway, planner());
  ASSERT_FALSE(on_it);
  EXPECT_EQ(on_it.error().code, "no_route");
  EXPECT_NE(on_it.error().message.find("'press'"), std::string::npos) << on_it.error().message;
}

TEST(Route, NoRouteWhenTheRegionSpansTheHall) {
  BlockedRegion wall = press();
  wall.name = "wall";
  wall.x_min_m = -0.5;
  wall.x_max_m = 1.5;
  auto route = plan::plan_route(move(0.5, 0.2, 0.5, 1.3), hall({wall}), lab_trolley(), kRunway, planner());
  ASSERT_FALSE(route);
  EXPECT_EQ(route.error().code, "no_route");
  EXPECT_NE(route.error().message.find("'wall'"), std::string::npos) << route.error().message;
}

TEST(Route, OneAxisCraneCannotGoRound) {
  const Floor floor = hall({{"press", 0.4, 0.6, -0.1, 0.1, 0.9}});
  auto route = plan::plan_route(move(0.1, 0.0, 0.9, 0.0), floor, lab_trolley(), std::nullopt, planner());
  ASSERT_FALSE(route);
  EXPECT_EQ(route.error().code, "no_route");
  EXPECT_NE(route.error().message.find("'press'"), std::string::npos) << route.error().message;
  // The same crane clears a low one on y = 0 by lifting, the plan exactly plan_move's.
  const Floor low = hall({{"stack", 0.4, 0.6, -0.1, 0.1, 0.4}});
  auto lifted = plan::plan_route(move(0.1, 0.0, 0.9, 0.0), low, lab_trolley(), std::nullopt, planner());
  ASSERT_TRUE(lifted) << lifted.error().message;
  expect_clears(*lifted, low);
  for (const auto& s : lifted->samples(0.05)) EXPECT_EQ(s.y_m, 0.0);
  ASSERT_EQ(lifted->legs().size(), 1u);
  const double Lf = lifted->travel_cable_m();
  auto along = plan::plan_move({0.1, 0.9, 0.7, Lf, 0.7}, lab_trolley(), planner());
  ASSERT_TRUE(along);
  EXPECT_NEAR(lifted->duration_s(), along->duration_s, 1e-9);  // planned along s in [0, 0.8]
  const plan::Trajectory x = plan::make_trajectory({0.1, 0.9, 0.7, Lf, 0.7}, along.value());
  for (double t = 0.0; t <= lifted->duration_s(); t += 0.1) {
    EXPECT_NEAR(lifted->at(t).x_m, x.at(t).x_m, 1e-9);
    EXPECT_NEAR(lifted->at(t).theta_x_rad, x.at(t).theta_rad, 1e-9);
    EXPECT_NEAR(lifted->at(t).cable_m, x.at(t).cable_m, 1e-9);
  }
  // A y off the rail's line is refused.
  auto off = plan::plan_route(move(0.1, 0.3, 0.9, 0.0), low, lab_trolley(), std::nullopt, planner());
  ASSERT_FALSE(off);
  EXPECT_EQ(off.error().code, "beyond_runway");
}

TEST(Route, BlendedCornersAreFasterAndStayExact) {
  const Floor floor = hall({press()});
  RouteSettings blend;
  blend.blend_corners = true;
  auto route = plan::plan_route(move(0.5, 0.2, 0.5, 1.3), floor, lab_trolley(), kRunway, planner(), blend);
  ASSERT_TRUE(route) << route.error().message;
  ASSERT_TRUE(route->blended());
  EXPECT_LT(route->duration_s(), route->stop_at_corners_duration_s());
  expect_clears(*route, floor);
  EXPECT_LT(exact_residual(*route), plan::kBlendResidualRad);
  // The route keeps each axis's speed limit.
  for (const auto& s : route->samples(0.002)) {
    EXPECT_LE(std::abs(s.xd_mps), 0.3 * (1 + 1e-9));
    EXPECT_LE(std::abs(s.yd_mps), 0.2 * (1 + 1e-9));
  }
}

TEST(Route, TheLabHallsOrdersRouteRoundTheMachine) {
  // configs/lab-hall.yaml: pallets (low) and a machine (too tall) between the bays.
  const Floor floor = hall({{"pallets", 0.4, 0.6, 0.1, 0.4, 0.3}, {"machine", 0.0, 0.6, 0.6, 0.9, 1.0}});
  RouteTask carry = move(0.2, 0.2, 0.2, 1.3);
  carry.start_cable_m = 0.8;   // bay-a
  carry.target_cable_m = 0.7;  // bay-b
  RouteTask back = move(0.8, 1.3, 0.2, 0.2);
  back.start_cable_m = 0.6;   // press-feed
  back.target_cable_m = 0.8;  // bay-a
  for (const RouteTask& task : {carry, back}) {
    auto stop = plan::plan_route(task, floor, lab_trolley(), kRunway, planner());
    ASSERT_TRUE(stop) << stop.error().message;
    RouteSettings blend;
    blend.blend_corners = true;
    auto blended = plan::plan_route(task, floor, lab_trolley(), kRunway, planner(), blend);
    ASSERT_TRUE(blended) << blended.error().message;
    EXPECT_GE(stop->legs().size(), 2u);
    EXPECT_LT(exact_residual(*stop), 1e-4);
    ASSERT_TRUE(blended->blended());
    EXPECT_LT(blended->duration_s(), stop->duration_s());
    EXPECT_DOUBLE_EQ(blended->stop_at_corners_duration_s(), stop->duration_s());
    EXPECT_LT(exact_residual(*blended), plan::kBlendResidualRad);
    expect_clears(*stop, floor);
    expect_clears(*blended, floor);
  }
}

TEST(Route, ALiftThatWouldClipANeighbourIsHoistOnly) {
  // Picked at 0.8 m (load bottom 0.3 m), next to a stack of 0.4 m: lifting while travelling would
  // carry the load into it.
  const Floor floor = hall({{"stack", 0.15, 0.3, 0.1, 0.3, 0.4}});
  auto route = plan::plan_route(move(0.1, 0.2, 0.9, 0.2, 0.8), floor, lab_trolley(), kRunway, planner());
  ASSERT_TRUE(route) << route.error().message;
  ASSERT_GE(route->legs().size(), 2u);
  const plan::RouteLeg& first = route->legs().front();
  EXPECT_FALSE(first.trajectory.task().travels());
  EXPECT_DOUBLE_EQ(first.task.cable_start_m, 0.8);
  EXPECT_NEAR(first.task.cable_end_m, route->travel_cable_m(), 1e-12);
  // The set-down far from the stack lowers while travelling.
  EXPECT_TRUE(route->legs().back().trajectory.task().travels());
  expect_clears(*route, floor);
}

TEST(Route, EndsOffTheCraneAreRefused) {
  auto x = plan::plan_route(move(0.1, 0.2, 1.1, 0.2), hall({}), lab_trolley(), kRunway, planner());
  ASSERT_FALSE(x);
  EXPECT_EQ(x.error().code, "beyond_rail");
  auto y = plan::plan_route(move(0.1, 0.2, 0.5, 1.6), hall({}), lab_trolley(), kRunway, planner());
  ASSERT_FALSE(y);
  EXPECT_EQ(y.error().code, "beyond_runway");
  auto cable = plan::plan_route(move(0.1, 0.2, 0.5, 1.0, 0.9), hall({}), lab_trolley(), kRunway, planner());
  ASSERT_FALSE(cable);
  EXPECT_EQ(cable.error().code, "cable_out_of_range");
}

}  // namespace
