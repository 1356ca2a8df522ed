// sim::CraneDrive: how the crane obeys a drive command (the simulator service's and the offline
// closed loop's crane).

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>

#include "crane/sim/crane_drive.h"

namespace crane::sim {
namespace {

constexpr double kStepS = 2.5e-4;
constexpr double kTickS = 0.002;

CraneDriveSettings open_drive() {
  CraneDriveSettings s;
  s.command_timeout_s = 0.1;
  s.step_s = kStepS;
  return s;
}

CraneState at(double x_m, double cable_m = 1.0) {
  CraneState s;
  s.x_m = x_m;
  s.cable_m = cable_m;
  return s;
}

/// A command arriving now, on the crane's clock and (here the same) the caller's.
ReceivedCommand received(const CraneDrive& drive, const DriveCommand& command) {
  return {command, drive.time_s(), drive.time_s()};
}

TEST(CraneDrive, StartsBrakedUntilACommandComes) {
  CraneDrive drive(CraneParams{}, at(0.5), open_drive());
  const DriveStep step = drive.advance(std::nullopt, kTickS, 0.0);
  EXPECT_TRUE(step.braked);
  EXPECT_FALSE(step.timed_out);  // no command ever came: nothing timed out
  EXPECT_DOUBLE_EQ(step.applied_force_n, 0.0);
  EXPECT_DOUBLE_EQ(drive.state().x_m, 0.5);
}

TEST(CraneDrive, AFreshCommandReleasesTheBrakeAndIsApplied) {
  CraneDrive drive(CraneParams{}, at(0.5), open_drive());
  // The same interval on a bare simulator driven by the same force.
  CraneSimulator reference(CraneParams{}, at(0.5));
  const DriveCommand push{20.0, {1.0, 0.0, 0.0}, false};
  for (int i = 0; i < 50; ++i) {
    const double since = drive.time_s();
    const DriveStep step = drive.advance(received(drive, push), kTickS, since);
    reference.advance(push.force_n, push.hoist, kTickS, kStepS);
    EXPECT_FALSE(step.braked);
    EXPECT_DOUBLE_EQ(step.applied_force_n, 20.0);
  }
  EXPECT_GT(drive.state().xd_mps, 0.0);
  EXPECT_DOUBLE_EQ(drive.state().x_m, reference.state().x_m);
  EXPECT_DOUBLE_EQ(drive.state().xd_mps, reference.state().xd_mps);
}

TEST(CraneDrive, AStaleCommandBrakesTheTrolleyAndHoldsTheHoist) {
  CraneDriveSettings settings = open_drive();
  settings.command_timeout_s = 0.101;  // between two ticks
  CraneDrive drive(CraneParams{}, at(0.5), settings);
  const ReceivedCommand push = received(drive, {20.0, {1.0, 0.1, 0.0}, false});
  int timed_out = 0;
  bool braked = false;
  double cable_when_braked = 0.0;
  // The command ages on the crane's clock: fresh for command_timeout_s, then the brake.
  for (int i = 0; i < 100; ++i) {
    const double since = drive.time_s();
    const DriveStep step = drive.advance(push, kTickS, since);
    const double age = drive.time_s() - push.received_crane_s;
    EXPECT_EQ(step.braked, age > 0.101) << "age " << age;
    if (step.timed_out) {
      ++timed_out;
      cable_when_braked = drive.state().cable_m;
      EXPECT_DOUBLE_EQ(drive.state().xd_mps, 0.0);
    }
    if (step.braked) {
      EXPECT_DOUBLE_EQ(step.applied_force_n, 0.0);
    }
    braked = step.braked;
  }
  EXPECT_TRUE(braked);
  EXPECT_EQ(timed_out, 1);  // once, when the brake came on
  EXPECT_DOUBLE_EQ(drive.state().xd_mps, 0.0);
  EXPECT_DOUBLE_EQ(drive.state().cable_m, cable_when_braked);  // the hoist held
  EXPECT_DOUBLE_EQ(drive.state().cabled_mps, 0.0);
}

TEST(CraneDrive, ABrakeCommandHoldsTrolleyAndHoistWhateverItsForce) {
  CraneDrive drive(CraneParams{}, at(0.5), open_drive());
  for (int i = 0; i < 20; ++i) {
    drive.advance(received(drive, {20.0, {1.0, 0.0, 0.0}, false}), kTickS, drive.time_s());
  }
  ASSERT_GT(drive.state().xd_mps, 0.0);
  const double x = drive.state().x_m;
  const DriveStep step = drive.advance(received(drive, {20.0, {1.5, 0.3, 0.0}, true}), kTickS, drive.time_s());
  EXPECT_TRUE(step.braked);
  EXPECT_FALSE(step.timed_out);
  EXPECT_DOUBLE_EQ(step.applied_force_n, 0.0);
  EXPECT_DOUBLE_EQ(drive.state().x_m, x);
  EXPECT_DOUBLE_EQ(drive.state().cable_m, 1.0);
  // A fresh command without brake releases it again.
  EXPECT_FALSE(drive.advance(received(drive, {20.0, {1.0, 0.0, 0.0}, false}), kTickS, drive.time_s()).braked);
}

TEST(CraneDrive, TheHoistSetPointIsExtrapolatedFromWhenTheCommandArrived) {
  CraneDrive drive(CraneParams{}, at(0.5, 1.0), open_drive());
  // Arrived at 0 on the caller's clock, asking L = 1 m, L̇ = 0.1 m/s, L̈ = 0.2 m/s²; the interval
  // starts 0.05 s later on the caller's clock and lasts kTickS.
  ReceivedCommand hoist{{0.0, {1.0, 0.1, 0.2}, false}, drive.time_s(), 0.0};
  drive.advance(hoist, kTickS, 0.05);
  const double tau = 0.05 + kTickS;
  EXPECT_NEAR(drive.state().cable_m, 1.0 + 0.1 * tau + 0.5 * 0.2 * tau * tau, 1e-12);
  EXPECT_NEAR(drive.state().cabled_mps, 0.1 + 0.2 * tau, 1e-12);
}

TEST(CraneDrive, TheHoistStopsAtTheEndOfItsRange) {
  CraneDriveSettings settings = open_drive();
  settings.limits.cable_max_m = 1.01;
  CraneDrive drive(CraneParams{}, at(0.5, 1.0), settings);
  for (int i = 0; i < 50; ++i) {
    drive.advance(received(drive, {0.0, {1.0 + i * 0.001, 0.5, 0.0}, false}), kTickS, drive.time_s());
  }
  EXPECT_DOUBLE_EQ(drive.state().cable_m, 1.01);
  EXPECT_DOUBLE_EQ(drive.state().cabled_mps, 0.0);
}

TEST(CraneDrive, AnEndStopStopsTheTrolleyCutsTheDriveAndReportsBraked) {
  plan::CraneLimits limits;
  limits.rail_min_m = 0.0;
  limits.rail_max_m = 1.0;
  const CraneDriveSettings settings = drive_settings(CraneParams{}, limits, 0.02, 0.1, kStepS);
  EXPECT_DOUBLE_EQ(settings.end_stop_min_m, -0.02);
  EXPECT_DOUBLE_EQ(settings.end_stop_max_m, 1.02);
  CraneDrive drive(CraneParams{}, at(0.9), settings);
  int arrivals = 0;
  DriveStep step;
  for (int i = 0; i < 1000; ++i) {
    step = drive.advance(received(drive, {30.0, {1.0, 0.0, 0.0}, false}), kTickS, drive.time_s());
    if (step.reached_end_stop) ++arrivals;
  }
  EXPECT_EQ(arrivals, 1);
  EXPECT_EQ(step.end_stop, 1);
  EXPECT_TRUE(step.braked);
  EXPECT_DOUBLE_EQ(step.applied_force_n, 0.0);  // the drive towards the switch is cut
  EXPECT_NEAR(drive.state().x_m, 1.02, 0.01);
  EXPECT_DOUBLE_EQ(drive.state().xd_mps, 0.0);
  // A force inward drives it back onto the rail.
  for (int i = 0; i < 200; ++i) {
    step = drive.advance(received(drive, {-30.0, {1.0, 0.0, 0.0}, false}), kTickS, drive.time_s());
  }
  EXPECT_EQ(step.end_stop, 0);
  EXPECT_FALSE(step.braked);
  EXPECT_LT(drive.state().x_m, 1.02);
}

TEST(CraneDrive, ARailWithoutEndsHasNoEndStops) {
  const CraneDriveSettings settings = drive_settings(CraneParams{}, plan::CraneLimits{}, 0.02, 0.1, kStepS);
  EXPECT_TRUE(std::isinf(settings.end_stop_min_m));
  EXPECT_TRUE(std::isinf(settings.end_stop_max_m));
}

TEST(CraneDrive, ACommandOutsideTheDriveRangeIsAProblemButABrakeNever) {
  plan::CraneLimits limits;
  limits.cable_min_m = 0.5;
  limits.cable_max_m = 2.0;
  limits.hoist_speed_max_mps = 0.5;
  const CraneDrive drive(CraneParams{}, at(0.5), drive_settings(CraneParams{}, limits, 0.02, 0.1, kStepS));
  EXPECT_FALSE(drive.problem({10.0, {1.0, 0.0, 0.0}, false}));
  EXPECT_TRUE(drive.problem({1e6, {1.0, 0.0, 0.0}, false}));
  EXPECT_TRUE(drive.problem({0.0, {3.0, 0.0, 0.0}, false}));
  EXPECT_TRUE(drive.problem({0.0, {1.0, 2.0, 0.0}, false}));
  EXPECT_FALSE(drive.problem({1e6, {3.0, 2.0, 0.0}, true}));
}

// A crane with a bridge (CraneSimulator3D under the same rules).

CraneState3D at_3d(double x_m, double y_m, double cable_m = 1.0) {
  CraneState3D s;
  s.x_m = x_m;
  s.y_m = y_m;
  s.cable_m = cable_m;
  return s;
}

DriveCommand push_both(double fx_n, double fy_n, bool brake = false) {
  DriveCommand c{fx_n, {1.0, 0.0, 0.0}, brake};
  c.bridge_force_n = fy_n;
  return c;
}

TEST(CraneDriveWithABridge, StartsBrakedAndDrivesBothAxes) {
  CraneDrive drive(CraneParams{}, BridgeParams{}, at_3d(0.5, 0.5), open_drive());
  ASSERT_TRUE(drive.has_bridge());
  DriveStep step = drive.advance(std::nullopt, kTickS, 0.0);
  EXPECT_TRUE(step.braked);
  EXPECT_EQ(drive.state3d().y_m, 0.5);
  for (int i = 0; i < 50; ++i) {
    step = drive.advance(received(drive, push_both(20.0, -30.0)), kTickS, drive.time_s());
  }
  EXPECT_FALSE(step.braked);
  EXPECT_DOUBLE_EQ(step.applied_force_n, 20.0);
  EXPECT_DOUBLE_EQ(step.applied_bridge_force_n, -30.0);
  EXPECT_GT(drive.state3d().xd_mps, 0.0);
  EXPECT_LT(drive.state3d().yd_mps, 0.0);
  EXPECT_EQ(drive.state().x_m, drive.state3d().x_m);  // state(): the trolley's view
  EXPECT_EQ(drive.state().theta_rad, drive.state3d().theta_x_rad);
}

TEST(CraneDriveWithABridge, WithoutABridgeForceTheTrolleyMovesAsOnTheOneAxisCrane) {
  CraneDrive one_axis(CraneParams{}, at(0.5), open_drive());
  CraneDrive bridge(CraneParams{}, BridgeParams{}, at_3d(0.5, 0.0), open_drive());
  EXPECT_FALSE(one_axis.has_bridge());
  for (int i = 0; i < 500; ++i) {
    const DriveCommand c{20.0 * std::sin(0.02 * i), {1.0, 0.05, 0.0}, false};
    one_axis.advance(received(one_axis, c), kTickS, one_axis.time_s());
    bridge.advance(received(bridge, c), kTickS, bridge.time_s());
  }
  EXPECT_NEAR(bridge.state().x_m, one_axis.state().x_m, 1e-12);
  EXPECT_NEAR(bridge.state().theta_rad, one_axis.state().theta_rad, 1e-12);
  EXPECT_NEAR(bridge.state().cable_m, one_axis.state().cable_m, 1e-12);
  EXPECT_EQ(bridge.state3d().y_m, 0.0);
  // A one-axis crane's 3-D state: the bridge at 0, no swing across.
  const CraneState3D flat = one_axis.state3d();
  EXPECT_EQ(flat.x_m, one_axis.state().x_m);
  EXPECT_EQ(flat.theta_x_rad, one_axis.state().theta_rad);
  EXPECT_EQ(flat.y_m, 0.0);
  EXPECT_EQ(flat.theta_y_rad, 0.0);
}

TEST(CraneDriveWithABridge, ABrakeCommandHoldsBothAxes) {
  CraneDrive drive(CraneParams{}, BridgeParams{}, at_3d(0.5, 0.5), open_drive());
  for (int i = 0; i < 20; ++i) drive.advance(received(drive, push_both(20.0, 30.0)), kTickS, drive.time_s());
  ASSERT_GT(drive.state3d().xd_mps, 0.0);
  ASSERT_GT(drive.state3d().yd_mps, 0.0);
  const CraneState3D before = drive.state3d();
  DriveStep step;
  for (int i = 0; i < 20; ++i) {
    step = drive.advance(received(drive, push_both(20.0, 30.0, true)), kTickS, drive.time_s());
  }
  EXPECT_TRUE(step.braked);
  EXPECT_EQ(step.applied_force_n, 0.0);
  EXPECT_EQ(step.applied_bridge_force_n, 0.0);
  EXPECT_EQ(drive.state3d().x_m, before.x_m);
  EXPECT_EQ(drive.state3d().y_m, before.y_m);
  EXPECT_EQ(drive.state3d().xd_mps, 0.0);
  EXPECT_EQ(drive.state3d().yd_mps, 0.0);
  EXPECT_EQ(drive.state3d().cable_m, before.cable_m);
}

TEST(CraneDriveWithABridge, AStaleCommandBrakesBothAxes) {
  CraneDriveSettings settings = open_drive();
  settings.command_timeout_s = 0.101;
  CraneDrive drive(CraneParams{}, BridgeParams{}, at_3d(0.5, 0.5), settings);
  const ReceivedCommand push = received(drive, push_both(20.0, 30.0));
  int timed_out = 0;
  DriveStep step;
  for (int i = 0; i < 100; ++i) {
    step = drive.advance(push, kTickS, drive.time_s());
    if (step.timed_out) {
      ++timed_out;
      EXPECT_EQ(drive.state3d().xd_mps, 0.0);
      EXPECT_EQ(drive.state3d().yd_mps, 0.0);
    }
  }
  EXPECT_EQ(timed_out, 1);
  EXPECT_TRUE(step.braked);
  EXPECT_EQ(step.applied_bridge_force_n, 0.0);
  EXPECT_EQ(drive.state3d().xd_mps, 0.0);
  EXPECT_EQ(drive.state3d().yd_mps, 0.0);
  EXPECT_GT(drive.state3d().y_m, 0.5) << "it moved while the command was fresh";
}

TEST(CraneDriveWithABridge, ARunwayEndStopStopsTheBridgeAndCutsTheDriveTowardsIt) {
  plan::CraneLimits limits;
  limits.rail_min_m = 0.0;
  limits.rail_max_m = 1.0;
  plan::RunwayLimits runway;
  runway.runway_min_m = 0.0;
  runway.runway_max_m = 1.5;
  const CraneDriveSettings settings =
      drive_settings(CraneParams{}, BridgeParams{}, limits, runway, 0.02, 0.03, 0.1, kStepS);
  EXPECT_DOUBLE_EQ(settings.end_stop_max_m, 1.02);
  EXPECT_DOUBLE_EQ(settings.bridge.end_stop_min_m, -0.03);
  EXPECT_DOUBLE_EQ(settings.bridge.end_stop_max_m, 1.53);
  CraneDrive drive(CraneParams{}, BridgeParams{}, at_3d(0.5, 1.3), settings);
  int arrivals = 0;
  DriveStep step;
  for (int i = 0; i < 1000; ++i) {
    step = drive.advance(received(drive, push_both(0.0, 40.0)), kTickS, drive.time_s());
    if (step.reached_end_stop_y) ++arrivals;
    EXPECT_FALSE(step.reached_end_stop);
  }
  EXPECT_EQ(arrivals, 1);
  EXPECT_EQ(step.end_stop_y, 1);
  EXPECT_EQ(step.end_stop, 0);
  EXPECT_TRUE(step.braked);
  EXPECT_EQ(step.applied_bridge_force_n, 0.0);  // the drive towards the switch is cut
  EXPECT_NEAR(drive.state3d().y_m, 1.53, 0.01);
  EXPECT_EQ(drive.state3d().yd_mps, 0.0);
  // The trolley still drives along the bridge; a force inward drives the bridge back.
  for (int i = 0; i < 200; ++i) {
    step = drive.advance(received(drive, push_both(20.0, -40.0)), kTickS, drive.time_s());
  }
  EXPECT_EQ(step.end_stop_y, 0);
  EXPECT_FALSE(step.braked);
  EXPECT_LT(drive.state3d().y_m, 1.53);
  EXPECT_GT(drive.state3d().x_m, 0.5);
}

TEST(CraneDriveWithABridge, ABridgeForceOutsideTheDriveRangeIsAProblem) {
  const CraneParams crane;
  const BridgeParams bridge;
  const CraneDriveSettings settings =
      drive_settings(crane, bridge, plan::CraneLimits{}, plan::RunwayLimits{}, 0.02, 0.02, 0.1, kStepS);
  const double bound = 50.0 * (bridge.mass_kg + crane.payload_mass_kg) * crane.gravity_mps2;
  EXPECT_DOUBLE_EQ(settings.bridge.max_force_n, bound);
  EXPECT_TRUE(std::isinf(settings.bridge.end_stop_max_m)) << "a runway without ends has no end stops";
  const CraneDrive drive(crane, bridge, at_3d(0.5, 0.5), settings);
  EXPECT_FALSE(drive.problem(push_both(10.0, 0.99 * bound)));
  const auto huge = drive.problem(push_both(10.0, 1.01 * bound));
  ASSERT_TRUE(huge);
  EXPECT_NE(huge->find("bridge force"), std::string::npos) << *huge;
  EXPECT_TRUE(drive.problem(push_both(10.0, -1.01 * bound)));
  EXPECT_TRUE(drive.problem(push_both(10.0, std::nan(""))));
  EXPECT_TRUE(drive.problem(push_both(10.0, std::numeric_limits<double>::infinity())));
  EXPECT_FALSE(drive.problem(push_both(10.0, std::nan(""), true))) << "a brake ignores the forces";
  // A one-axis crane ignores the bridge force.
  const CraneDrive one_axis(crane, at(0.5), drive_settings(crane, plan::CraneLimits{}, 0.02, 0.1, kStepS));
  EXPECT_FALSE(one_axis.problem(push_both(10.0, 1e9)));
}

}  // namespace
}  // namespace crane::sim
