// The offline closed loop (control::run_closed_loop): the controller on the simulated crane.

#include <gtest/gtest.h>

#include <cmath>

#include "crane/control/closed_loop.h"
#include "crane/plan/planner.h"
#include "paper_tasks.h"

namespace crane {
namespace {

sim::CraneParams lab_crane() { return sim::CraneParams{}; }  // the defaults are the lab crane

control::ClosedLoopResult simulate(bool feedforward, double step_s) {
  const auto p = test::experiment();
  auto plan = plan::plan_move(p.task, p.limits, p.settings);
  EXPECT_TRUE(plan.ok());
  control::ControllerSettings cs;
  cs.gains = {700.0, 200.0};
  cs.mode = feedforward ? control::ControlMode::kPdFf : control::ControlMode::kPd;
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

}  // namespace
}  // namespace crane
