// Crane dynamics, the PD(+feedforward) controller and the offline closed loop.

#include <gtest/gtest.h>

#include <cmath>

#include "crane/control/closed_loop.h"
#include "crane/plan/planner.h"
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

control::ClosedLoopResult simulate(bool feedforward, double step_s) {
  const auto p = test::experiment();
  auto plan = plan::plan_move(p.task, p.limits, p.settings);
  EXPECT_TRUE(plan.ok());
  control::ControllerSettings cs;
  cs.gains = {700.0, 200.0};
  cs.feedforward = feedforward;
  cs.model = lab_crane();
  control::ClosedLoopSettings loop;
  loop.sim_step_s = step_s;
  loop.settle_s = 3.0;
  return control::run_closed_loop(plan::make_trajectory(p.task, plan.value()), control::PdController(cs),
                                  lab_crane(), loop);
}

TEST(ClosedLoop, PaperGainsLeaveLessThanOneDegreeOfResidualSwing) {
  const auto r = simulate(false, 2.5e-4);
  EXPECT_LT(r.residual_swing_deg, 1.0);
  EXPECT_LT(r.max_swing_deg, 4.5);
  EXPECT_LT(r.final_position_error_mm, 2.0);
}

TEST(ClosedLoop, FeedforwardCutsResidualSwingByOrdersOfMagnitude) {
  const auto pd = simulate(false, 2.5e-4);
  const auto ff = simulate(true, 2.5e-4);
  EXPECT_LT(ff.residual_swing_deg, 0.05);
  EXPECT_LT(ff.residual_swing_deg, pd.residual_swing_deg / 100.0);
  EXPECT_LT(ff.rms_tracking_error_mm, 0.1);
  EXPECT_LT(ff.max_speed_mps, 0.3 * 1.01);
}

TEST(ClosedLoop, HalvingTheIntegratorStepChangesResidualSwingByLessThanAMilliDegree) {
  for (bool ff : {false, true}) {
    const auto coarse = simulate(ff, 2.5e-4);
    const auto fine = simulate(ff, 1.25e-4);
    EXPECT_LT(std::abs(coarse.residual_swing_deg - fine.residual_swing_deg), 1e-3);
  }
}

TEST(Controller, FeedforwardIsTheForceTheModelNeeds) {
  // Along the plan, the dynamics' first equation rearranged for F must equal F_ff.
  const auto p = test::simulation();
  auto plan = plan::plan_move(p.task, p.limits, p.settings);
  ASSERT_TRUE(plan.ok());
  const auto trj = plan::make_trajectory(p.task, plan.value());
  control::ControllerSettings cs;
  cs.feedforward = true;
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
