// Plant ≠ model and the swing feedback (controller mode pd-ff-swing): the closed-loop poles over
// each shipped plant's cable range, and the offline closed loop of the paper's experiment with a
// model error, a swing at the start and sensor noise. Each case runs pd-ff too: the feedback must
// make the difference (the targets of the robustness bench are tighter; these can still fail).

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "crane/config/plant_config.h"
#include "crane/control/closed_loop.h"
#include "crane/control/stability.h"
#include "crane/plan/planner.h"

namespace crane {
namespace {

config::PlantConfig plant(const std::string& name) {
  auto c = config::load_plant_config(std::string(CRANE_CONFIG_DIR) + "/" + name);
  EXPECT_TRUE(c.ok()) << (c.ok() ? "" : c.error().message);
  return c.value();
}

struct BothModes {
  control::ClosedLoopResult pd_ff, swing;
};

/// The paper's experiment (0 → 0.6 m, cable 0.4 m) on the lab crane, in both modes, on a crane
/// that differs from the model as `crane` says.
BothModes experiment(const sim::CraneParams& crane, const control::ClosedLoopSettings& loop) {
  const config::PlantConfig lab = plant("lab-crane.yaml");
  const plan::Task task{0.0, 0.6, 0.4, 0.4, 0.4};
  auto plan = plan::plan_move(task, lab.crane.limits, lab.planner);
  EXPECT_TRUE(plan.ok());
  const plan::Trajectory trajectory = plan::make_trajectory(task, plan.value());
  control::ControllerCoreSettings core = config::controller_core_settings(lab);
  core.settle_s = loop.settle_s;
  BothModes run;
  core.pd.mode = control::ControlMode::kPdFf;
  run.pd_ff = control::run_closed_loop(trajectory, core, crane, loop);
  core.pd.mode = control::ControlMode::kPdFfSwing;
  run.swing = control::run_closed_loop(trajectory, core, crane, loop);
  return run;
}

control::ClosedLoopSettings loop_settings() {
  control::ClosedLoopSettings loop;
  loop.settle_s = 3.0;
  return loop;
}

TEST(SwingFeedback, ShippedPlantsAreStableOverTheirWholeCableRange) {
  for (const char* name : {"lab-crane.yaml", "industrial-10m.yaml"}) {
    const config::PlantConfig p = plant(name);
    control::ControllerSettings s = config::controller_core_settings(p).pd;
    ASSERT_EQ(s.mode, control::ControlMode::kPdFfSwing) << name << " ships with swing feedback";
    const auto& limits = p.crane.limits;
    for (int i = 0; i <= 50; ++i) {
      const double cable = limits.cable_min_m + (limits.cable_max_m - limits.cable_min_m) * i / 50.0;
      const double length = sim::pendulum(p.model, {cable, 0.0, 0.0}).length_m;
      EXPECT_LT(control::slowest_decay(s, length), -0.05) << name << " at cable " << cable << " m";
    }
    // Without the swing loop only the trolley's PD, through the payload's reaction, damps the
    // pendulum, and only a little: the feedback makes the swing die out several times faster.
    const double length = sim::pendulum(p.model, {limits.cable_max_m, 0.0, 0.0}).length_m;
    const double with_feedback = control::slowest_decay(s, length);
    s.mode = control::ControlMode::kPdFf;
    double swing_decay = -1e9;
    for (const auto& pole : control::closed_loop_poles(s, length)) {
      if (std::abs(pole.imag()) > 0.5) swing_decay = std::max(swing_decay, pole.real());
    }
    EXPECT_LT(with_feedback, 3.0 * swing_decay) << name << ": pd-ff-swing " << with_feedback << " 1/s, pd-ff "
                                                << swing_decay << " 1/s";
  }
}

TEST(SwingFeedback, APendulumFivePercentLongerThanTheModelLeavesLittleSwing) {
  sim::CraneParams crane = plant("lab-crane.yaml").simulator.crane;
  crane.pendulum_scale = 1.05;
  const BothModes run = experiment(crane, loop_settings());
  EXPECT_GT(run.pd_ff.residual_swing_deg, 0.3) << "the model error must show without the feedback";
  EXPECT_LT(run.swing.residual_swing_deg, 0.1);
  EXPECT_LT(run.swing.final_position_error_mm, 5.0);
}

TEST(SwingFeedback, MassAndFrictionErrorsTogetherLeaveLittleSwing) {
  sim::CraneParams crane = plant("lab-crane.yaml").simulator.crane;
  crane.payload_mass_kg *= 1.2;
  crane.friction_static_n *= 1.5;
  crane.friction_kr_ns2pm2 *= 1.5;
  crane.pendulum_scale = 1.05;
  const BothModes run = experiment(crane, loop_settings());
  EXPECT_GT(run.pd_ff.residual_swing_deg, 0.5);
  EXPECT_LT(run.swing.residual_swing_deg, 0.15);
}

TEST(SwingFeedback, ASwingPresentAtTheStartIsDampedByTheEndOfTheSettleWindow) {
  const sim::CraneParams crane = plant("lab-crane.yaml").simulator.crane;
  control::ClosedLoopSettings loop = loop_settings();
  loop.initial_swing_rad = 2.0 * 3.14159265358979 / 180.0;
  loop.settle_s = 5.0;
  const BothModes run = experiment(crane, loop);
  EXPECT_GT(run.pd_ff.end_swing_amplitude_deg, 1.0) << "pd-ff cannot damp a swing it did not plan";
  EXPECT_LT(run.swing.end_swing_amplitude_deg, 0.1);
}

TEST(SwingFeedback, SensorNoiseLeavesLittleSwing) {
  const sim::CraneParams crane = plant("lab-crane.yaml").simulator.crane;
  control::ClosedLoopSettings loop = loop_settings();
  loop.sensor_noise_rad = 0.001;
  const BothModes noisy = experiment(crane, loop);
  EXPECT_LT(noisy.swing.residual_swing_deg, 0.1);
  // The noise reaches the crane only through the feedback.
  const BothModes clean = experiment(crane, loop_settings());
  EXPECT_NE(noisy.swing.residual_swing_deg, clean.swing.residual_swing_deg);
  EXPECT_EQ(noisy.pd_ff.residual_swing_deg, clean.pd_ff.residual_swing_deg);
}

// The pendulum is the cable plus 0.1 m of rigging. A model that knows it (model.pendulum_offset_m)
// designs the swing for the pendulum and commands the hoist in cable lengths; one that does not
// leaves the crane swinging.
TEST(SwingFeedback, ThePlannerDesignsTheSwingForTheModelsPendulum) {
  config::PlantConfig lab = plant("lab-crane.yaml");
  sim::CraneParams crane = lab.simulator.crane;
  crane.pendulum_offset_m = 0.1;
  const auto residual = [&](double model_offset_m) {
    plan::Task task{0.0, 0.6, 0.4, 0.4, 0.4};
    task.pendulum_offset_m = model_offset_m;
    auto plan = plan::plan_move(task, lab.crane.limits, lab.planner);
    EXPECT_TRUE(plan.ok());
    const plan::Trajectory trajectory = plan::make_trajectory(task, plan.value());
    EXPECT_DOUBLE_EQ(trajectory.at(0.5).cable_m, 0.4) << "the hoist set-point is a cable length";
    EXPECT_DOUBLE_EQ(trajectory.accel_ramp().shape().cable_from_m, 0.4 + model_offset_m);
    control::ControllerCoreSettings core = config::controller_core_settings(lab);
    core.pd.mode = control::ControlMode::kPdFf;
    core.pd.model.pendulum_offset_m = model_offset_m;
    return control::run_closed_loop(trajectory, core, crane, loop_settings()).residual_swing_deg;
  };
  const double known = residual(0.1), unknown = residual(0.0);
  EXPECT_LT(known, 0.01);
  EXPECT_GT(unknown, 0.3);
}

// Each swing-feedback gain of the plant file changes what the crane does: the paper's experiment
// with a 2° swing at the start, once per gain changed from the shipped value.
TEST(SwingFeedback, EveryGainChangesTheResult) {
  const config::PlantConfig lab = plant("lab-crane.yaml");
  const plan::Task task{0.0, 0.6, 0.4, 0.4, 0.4};
  auto plan = plan::plan_move(task, lab.crane.limits, lab.planner);
  ASSERT_TRUE(plan.ok());
  const plan::Trajectory trajectory = plan::make_trajectory(task, plan.value());
  control::ClosedLoopSettings loop = loop_settings();
  loop.initial_swing_rad = 2.0 * 3.14159265358979 / 180.0;
  const auto run = [&](const std::function<void(control::SwingFeedback&)>& change) {
    control::ControllerCoreSettings core = config::controller_core_settings(lab);
    core.settle_s = loop.settle_s;
    change(core.pd.swing);
    return control::run_closed_loop(trajectory, core, lab.simulator.crane, loop);
  };
  const auto shipped = run([](control::SwingFeedback&) {});
  const auto differs = [&](const control::ClosedLoopResult& r) {
    return std::abs(r.max_swing_deg - shipped.max_swing_deg) > 0.01 ||
           std::abs(r.residual_swing_deg - shipped.residual_swing_deg) > 0.01;
  };
  EXPECT_TRUE(differs(run([](control::SwingFeedback& f) { f.damping_ratio = 0.3; }))) << "swing_damping_ratio";
  EXPECT_TRUE(differs(run([](control::SwingFeedback& f) { f.return_radps = 2.0; }))) << "swing_return_radps";
  EXPECT_TRUE(differs(run([](control::SwingFeedback& f) { f.max_accel_mps2 = 0.05; }))) << "swing_max_accel_mps2";
  EXPECT_TRUE(differs(run([](control::SwingFeedback& f) { f.max_offset_m = 0.005; }))) << "swing_max_offset_m";
}

TEST(SwingFeedback, TheModelSectionIsWhatTheControllerBelieves) {
  const std::string yaml =
      "simulator:\n  payload_mass_kg: 2.0\n  pendulum_offset_m: 0.1\nmodel:\n  payload_mass_kg: 1.5\n"
      "controller:\n  mode: pd-ff-swing\n  swing_damping_ratio: 0.8\n";
  auto c = config::parse_plant_config(yaml, "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->simulator.crane.payload_mass_kg, 2.0);
  EXPECT_EQ(c->model.payload_mass_kg, 1.5);
  EXPECT_EQ(c->model.pendulum_offset_m, 0.1) << "a key left out of model: is the simulator's";
  EXPECT_EQ(c->model.trolley_mass_kg, c->simulator.crane.trolley_mass_kg);
  const auto core = config::controller_core_settings(c.value());
  EXPECT_EQ(core.pd.model.payload_mass_kg, 1.5);
  EXPECT_EQ(core.pd.mode, control::ControlMode::kPdFfSwing);
  EXPECT_EQ(core.pd.swing.damping_ratio, 0.8);
  EXPECT_FALSE(config::parse_plant_config("model:\n  payload_mass_kg: -1\n", "p.yaml").ok());
  EXPECT_FALSE(config::parse_plant_config("model:\n  gravity_mps2: 9\n", "p.yaml").ok())
      << "gravity is the simulator's, not a model key";
}

}  // namespace
}  // namespace crane
