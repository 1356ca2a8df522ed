// Crane dynamics and the PD(+feedforward) controller (the offline closed loop: closed_loop_test.cpp).

#include <gtest/gtest.h>

#include <cmath>

#include "crane/control/pd_controller.h"
#include "crane/plan/planner.h"
#include "crane/sim/crane_dynamics.h"
#include "paper_tasks.h"

namespace crane {
namespace {

sim::CraneParams lab_crane() { return sim::CraneParams{}; }  // the defaults are the lab crane

TEST(Dynamics, FrictionlessCraneConservesMomentumAndEnergy) {
  sim::CraneParams p = lab_crane();
  p.friction_static_n = 0.0;
  p.friction_kr_ns2pm2 = 0.0;
  sim::CraneState s0;
  s0.cable_m = 0.5;
  s0.theta_rad = 0.2;
  sim::CraneSimulator sim(p, s0);
  const auto momentum = [&](const sim::CraneState& s) {
    return (p.trolley_mass_kg + p.payload_mass_kg) * s.xd_mps +
           p.payload_mass_kg * s.cable_m * std::cos(s.theta_rad) * s.thetad_radps;
  };
  const auto energy = [&](const sim::CraneState& s) {
    const double m = p.payload_mass_kg, L = s.cable_m;
    const double vx = s.xd_mps + L * std::cos(s.theta_rad) * s.thetad_radps;
    const double vy = L * std::sin(s.theta_rad) * s.thetad_radps;
    return 0.5 * p.trolley_mass_kg * s.xd_mps * s.xd_mps + 0.5 * m * (vx * vx + vy * vy) -
           m * p.gravity_mps2 * L * std::cos(s.theta_rad);
  };
  const double p0 = momentum(sim.state()), e0 = energy(sim.state());
  sim.advance(0.0, {0.5, 0.0, 0.0}, 10.0, 2.5e-4);
  EXPECT_NEAR(momentum(sim.state()), p0, 1e-9);
  EXPECT_NEAR(energy(sim.state()), e0, 1e-9);
  EXPECT_GT(std::abs(sim.state().xd_mps), 1e-3);  // the trolley does get pushed around
}

TEST(Dynamics, PendulumPeriodMatchesSmallAngleTheoryOnABrakedTrolley) {
  sim::CraneState s0;
  s0.cable_m = 0.4;
  s0.theta_rad = 0.01;
  sim::CraneSimulator sim(lab_crane(), s0);
  sim.apply_brake();
  // Half a period later the swing has reversed.
  const double half_period = M_PI * std::sqrt(0.4 / 9.81);
  sim.advance(0.0, {0.4, 0.0, 0.0}, half_period, 1e-4);
  EXPECT_NEAR(sim.state().theta_rad, -0.01, 1e-6);
  EXPECT_EQ(sim.state().x_m, 0.0);
}

TEST(Dynamics, FrictionLaw) {
  const auto p = lab_crane();
  EXPECT_EQ(sim::rail_friction(p, 0.0), 0.0);
  EXPECT_NEAR(sim::rail_friction(p, 0.3), 4.4 * std::tanh(30.0) + 0.5 * 0.09, 1e-12);
  EXPECT_NEAR(sim::rail_friction(p, -0.3), -sim::rail_friction(p, 0.3), 1e-12);
}

// ---- rail end stops (limit switches) and the hoist's range ----

/// A lab crane on a rail with switches at -0.52 and 1.02 m, the trolley at `x0` with `v0`.
sim::CraneSimulator railed_crane(double x0, double v0, double theta0 = 0.0) {
  sim::CraneState s0;
  s0.x_m = x0;
  s0.xd_mps = v0;
  s0.cable_m = 0.4;
  s0.theta_rad = theta0;
  sim::CraneSimulator sim(lab_crane(), s0);
  sim.set_end_stops(-0.52, 1.02);
  return sim;
}

TEST(EndStops, WithoutEndStopsNothingChanges) {
  sim::CraneState s0;
  s0.cable_m = 0.4;
  sim::CraneSimulator plain(lab_crane(), s0), stopped(lab_crane(), s0);
  stopped.set_end_stops(-1e3, 1e3);  // far away: never reached
  for (int i = 0; i < 100; ++i) {
    plain.advance(20.0, {0.4, 0.0, 0.0}, 0.01, 2.5e-4);
    stopped.advance(20.0, {0.4, 0.0, 0.0}, 0.01, 2.5e-4);
  }
  EXPECT_EQ(plain.state().x_m, stopped.state().x_m);
  EXPECT_EQ(plain.state().theta_rad, stopped.state().theta_rad);
  EXPECT_EQ(plain.end_stop(), 0);
  EXPECT_EQ(stopped.end_stop(), 0);
}

TEST(EndStops, ATrolleyDrivenIntoTheSwitchStopsThereAndTheDriveIsCut) {
  auto sim = railed_crane(0.9, 0.3);
  for (int i = 0; i < 300; ++i) sim.advance(20.0, {0.4, 0.0, 0.0}, 0.01, 2.5e-4);  // 3 s pushing on
  EXPECT_EQ(sim.end_stop(), +1);
  EXPECT_EQ(sim.end_stop_trips(), 1);
  EXPECT_EQ(sim.state().xd_mps, 0.0);
  EXPECT_EQ(sim.state().xdd_mps2, 0.0);
  EXPECT_GE(sim.state().x_m, 1.02);
  EXPECT_LT(sim.state().x_m, 1.02 + 1e-3);  // stopped within one step of the switch
  EXPECT_NE(sim.state().theta_rad, 0.0);    // the payload swings on under the stopped trolley
}

TEST(EndStops, ThePayloadSwingCannotDragTheTrolleyOn) {
  // At the switch, at rest, the payload swung far out towards +x: its pull is outward.
  auto sim = railed_crane(1.02, 0.0, 0.4);
  double max_x = sim.state().x_m;
  for (int i = 0; i < 300; ++i) {
    sim.advance(0.0, {0.4, 0.0, 0.0}, 0.01, 2.5e-4);
    max_x = std::max(max_x, sim.state().x_m);
  }
  EXPECT_EQ(max_x, 1.02);
  EXPECT_EQ(sim.state().x_m, 1.02);  // the brake holds it both ways until driven inward
  EXPECT_EQ(sim.end_stop(), +1);
  EXPECT_EQ(sim.end_stop_trips(), 0);  // it never reached the switch moving: nothing tripped
}

TEST(EndStops, AForceInwardDrivesTheTrolleyBackOntoTheRail) {
  auto sim = railed_crane(0.95, 0.3);
  for (int i = 0; i < 100; ++i) sim.advance(20.0, {0.4, 0.0, 0.0}, 0.01, 2.5e-4);
  ASSERT_EQ(sim.end_stop(), +1);
  for (int i = 0; i < 100; ++i) sim.advance(-20.0, {0.4, 0.0, 0.0}, 0.01, 2.5e-4);
  EXPECT_EQ(sim.end_stop(), 0);
  EXPECT_LT(sim.state().x_m, 1.0);
  EXPECT_LT(sim.state().xd_mps, 0.0);
}

TEST(EndStops, TheMinusEndWorksTheSameWay) {
  auto sim = railed_crane(-0.4, -0.3);
  for (int i = 0; i < 300; ++i) sim.advance(-20.0, {0.4, 0.0, 0.0}, 0.01, 2.5e-4);
  EXPECT_EQ(sim.end_stop(), -1);
  EXPECT_EQ(sim.end_stop_trips(), 1);
  EXPECT_EQ(sim.state().xd_mps, 0.0);
  EXPECT_LE(sim.state().x_m, -0.52);
  EXPECT_GT(sim.state().x_m, -0.52 - 1e-3);
  // A trolley that starts beyond a switch is held there too.
  auto beyond = railed_crane(-0.6, 0.0);
  beyond.advance(-20.0, {0.4, 0.0, 0.0}, 0.5, 2.5e-4);
  EXPECT_EQ(beyond.end_stop(), -1);
  EXPECT_EQ(beyond.state().x_m, -0.6);
}

TEST(EndStops, TheHoistStopsAtTheEndsOfItsRange) {
  sim::CraneState s0;
  s0.cable_m = 0.4;
  sim::CraneSimulator sim(lab_crane(), s0);
  sim.set_hoist_range(0.1, 0.6);
  sim.advance(0.0, {0.4, -1.0, 0.0}, 1.0, 2.5e-4);  // paying in 1 m/s for 1 s
  EXPECT_EQ(sim.state().cable_m, 0.1);
  EXPECT_EQ(sim.state().cabled_mps, 0.0);
  sim.advance(0.0, {5.0, 0.0, 0.0}, 0.1, 2.5e-4);  // a set-point far beyond the range
  EXPECT_EQ(sim.state().cable_m, 0.6);
  EXPECT_TRUE(std::isfinite(sim.state().theta_rad));
}

TEST(DriveLimits, ACommandOutsideTheCranesRangeIsNamed) {
  const auto p = lab_crane();
  const auto limits = sim::drive_limits(p, 0.1, 1.0, 0.5);
  const double weight = (p.trolley_mass_kg + p.payload_mass_kg) * p.gravity_mps2;
  EXPECT_DOUBLE_EQ(limits.max_force_n, 50.0 * weight);
  EXPECT_DOUBLE_EQ(limits.cable_min_m, 0.05);
  EXPECT_DOUBLE_EQ(limits.cable_max_m, 1.05);
  EXPECT_FALSE(sim::drive_command_problem(49.0 * weight, {0.4, 0.9, 5.0}, limits));
  EXPECT_FALSE(sim::drive_command_problem(-49.0 * weight, {1.04, -0.9, -5.0}, limits));
  EXPECT_TRUE(sim::drive_command_problem(51.0 * weight, {0.4, 0.0, 0.0}, limits));
  EXPECT_TRUE(sim::drive_command_problem(NAN, {0.4, 0.0, 0.0}, limits));
  EXPECT_TRUE(sim::drive_command_problem(0.0, {0.04, 0.0, 0.0}, limits));
  EXPECT_TRUE(sim::drive_command_problem(0.0, {1.06, 0.0, 0.0}, limits));
  EXPECT_TRUE(sim::drive_command_problem(0.0, {0.4, 1.1, 0.0}, limits));
  EXPECT_TRUE(sim::drive_command_problem(0.0, {0.4, 0.0, 100.0}, limits));
  const auto message = sim::drive_command_problem(1e6, {0.4, 0.0, 0.0}, limits);
  ASSERT_TRUE(message);
  EXPECT_NE(message->find("trolley force"), std::string::npos) << *message;
  // No cable range: never down to a zero-length cable.
  const auto open = sim::drive_limits(p, 0.0, INFINITY, 0.5);
  EXPECT_DOUBLE_EQ(open.cable_min_m, sim::kMinCableM);
  EXPECT_TRUE(sim::drive_command_problem(0.0, {1e-6, 0.0, 0.0}, open));
  EXPECT_FALSE(sim::drive_command_problem(0.0, {1e3, 0.0, 0.0}, open));
}

TEST(Controller, FeedforwardIsTheForceTheModelNeeds) {
  // Along the plan, the dynamics' first equation rearranged for F must equal F_ff.
  const auto p = test::simulation();
  auto plan = plan::plan_move(p.task, p.limits, p.settings);
  ASSERT_TRUE(plan.ok());
  const auto trj = plan::make_trajectory(p.task, plan.value());
  control::ControllerSettings cs;
  cs.mode = control::ControlMode::kPdFf;
  cs.model = sim::CraneParams{1500, 3000, 600, 0.01, -50, 9.81};
  const control::PdController controller(cs);
  const auto ref = trj.at(0.4 * trj.tf1_s());
  // Tracking perfectly: PD adds nothing.
  EXPECT_DOUBLE_EQ(controller.update(ref, ref.x_m, ref.xd_mps), controller.feedforward(ref));
  // Start the simulator exactly on the reference with F = F_ff: ẍ follows the plan.
  sim::CraneState s{ref.x_m, ref.xd_mps, ref.theta_rad, ref.thetad_radps, ref.cable_m, ref.cabled_mps, 0.0};
  sim::CraneSimulator sim(cs.model, s);
  sim.advance(controller.feedforward(ref), {ref.cable_m, ref.cabled_mps, ref.cabledd_mps2}, 1e-7, 1e-7);
  EXPECT_NEAR(sim.state().xdd_mps2, ref.xdd_mps2, 1e-4);
}

}  // namespace
}  // namespace crane
