// The controller core on a crane with a bridge (ControllerCoreSettings::bridge): diagonal moves
// planned along their path (plan::plan_path) and tracked on the exact 3-D model
// (control::run_planar_closed_loop), with model errors, a cancel and an emergency stop; the plans
// it refuses; the idle hold in both planes; and, without a bridge, the one-axis figures exactly as
// they were before the bridge (recorded from main at 1915b18, bit for bit).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "crane/control/closed_loop.h"
#include "crane/control/controller_core.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/planner.h"
#include "crane/sim/crane_dynamics.h"
#include "crane/sim/crane_dynamics_3d.h"
#include "lab_crane.h"

namespace crane::control {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

using test::lab_bridge;
using test::lab_rail;
using test::lab_runway;

/// configs/lab-crane.yaml's simulator (M 7 kg, m 1.025 kg, friction 4.4 N / 0.01 m/s / −0.5).
sim::CraneParams lab_crane() { return sim::CraneParams{}; }

/// lab-crane.yaml's controller (700 / 200, pd-ff-swing, 1 kHz, swing offset 0.2 m), settle 3 s, on
/// the bridge.
ControllerCoreSettings bridge_controller() {
  ControllerCoreSettings s;
  s.pd.gains = {700.0, 200.0};
  s.pd.mode = ControlMode::kPdFfSwing;
  s.pd.swing.max_offset_m = 0.2;
  s.pd.model = lab_crane();
  s.limits = lab_rail();
  s.rate_hz = 1000.0;
  s.settle_s = 3.0;
  s.bridge = BridgeAxisSettings{lab_runway(), lab_bridge(), 1.0};
  return s;
}

struct Move {
  double x0, y0, x1, y1;
};

/// The moves the tests run: two diagonals and one of the bridge alone, cable 0.6 → 0.4 → 0.6.
const std::vector<Move>& moves() {
  static const std::vector<Move> all{{0.1, 0.1, 0.9, 1.3}, {0.8, 0.2, 0.2, 1.0}, {0.5, 0.1, 0.5, 1.4}};
  return all;
}

/// plan_path with lab-crane.yaml's planner (alpha 5, PSO 20 × 30 seed 1, finishing): the defaults.
plan::PathPlan plan(const Move& move, const plan::RunwayLimits& runway = lab_runway()) {
  const plan::PlanarTask task{move.x0, move.y0, move.x1, move.y1, 0.6, 0.4, 0.6, 0.0};
  auto planned = plan::plan_path(task, lab_rail(), runway, plan::PlannerSettings{});
  EXPECT_TRUE(planned.ok()) << (planned.ok() ? "" : planned.error().message);
  return std::move(planned).value();
}

ClosedLoopSettings loop_settings() {
  ClosedLoopSettings loop;
  loop.settle_s = 3.0;
  return loop;
}

PlanarClosedLoopResult run(const Move& move, const sim::CraneParams& crane = lab_crane(),
                           const sim::BridgeParams& bridge = lab_bridge(),
                           const ClosedLoopSettings& loop = loop_settings()) {
  const plan::PathPlan p = plan(move);
  return run_planar_closed_loop(p.trajectory(), p.frame(), bridge_controller(), crane, bridge, loop);
}

std::string name(const Move& m) {
  char text[96];
  std::snprintf(text, sizeof text, "(%g, %g) -> (%g, %g)", m.x0, m.y0, m.x1, m.y1);
  return text;
}

TEST(ControllerBridge, BridgeGainsAreTheTrolleysScaledByTheAxisMasses) {
  const PlanarPdController law(bridge_controller().pd, lab_bridge());
  EXPECT_DOUBLE_EQ(law.bridge_gain_scale(), (20.0 + 1.025) / (7.0 + 1.025));
  // At rest with the payload hanging still, PD alone: the bridge's force is the trolley's, scaled.
  plan::TrajectorySample trolley, bridge;
  trolley.x_m = 0.01;
  bridge.x_m = 0.01;
  trolley.cable_m = bridge.cable_m = 0.4;
  ControllerSettings pd = bridge_controller().pd;
  pd.mode = ControlMode::kPd;
  const PlanarPdController::Forces f =
      PlanarPdController(pd, lab_bridge()).update(trolley, bridge, 0.0, 0.0, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(f.trolley_n, 7.0);
  EXPECT_DOUBLE_EQ(f.bridge_n, 7.0 * law.bridge_gain_scale());
}

TEST(ControllerBridge, FeedforwardAloneDrivesTheExact3DModelAlongThePlan) {
  // The feedforward forces of the reference, applied open loop to the model the feedforward
  // assumes, reproduce the plan: what is left for the PD is the model error.
  const plan::PathPlan p = plan(moves()[0]);
  ControllerSettings pd = bridge_controller().pd;
  pd.mode = ControlMode::kPdFf;
  const PlanarPdController law(pd, lab_bridge());
  sim::CraneState3D s0;
  s0.x_m = 0.1;
  s0.y_m = 0.1;
  s0.cable_m = 0.6;
  sim::CraneSimulator3D sim(lab_crane(), lab_bridge(), s0);
  const double dt = 1e-4;
  double worst_mm = 0.0;
  for (double t = 0.0; t < p.trajectory().duration_s(); t += dt) {
    const plan::PlanarSample r = p.at(t);
    plan::TrajectorySample tx, ty;
    tx.xdd_mps2 = r.xdd_mps2;
    tx.xd_mps = r.xd_mps;
    tx.theta_rad = r.theta_x_rad;
    tx.thetad_radps = r.theta_xd_radps;
    tx.cable_m = r.cable_m;
    tx.cabled_mps = r.cabled_mps;
    tx.cabledd_mps2 = r.cabledd_mps2;
    ty = tx;
    ty.xdd_mps2 = r.ydd_mps2;
    ty.xd_mps = r.yd_mps;
    ty.theta_rad = r.theta_y_rad;
    ty.thetad_radps = r.theta_yd_radps;
    const PlanarPdController::Forces f = law.feedforward(tx, ty);
    sim.advance(f.trolley_n, f.bridge_n, {r.cable_m, r.cabled_mps, r.cabledd_mps2}, dt, dt);
    const plan::PlanarSample next = p.at(t + dt);
    worst_mm = std::max(worst_mm, 1e3 * std::hypot(sim.state().x_m - next.x_m, sim.state().y_m - next.y_m));
  }
  std::printf("feedforward alone, open loop: largest distance from the plan %.3g mm\n", worst_mm);
  EXPECT_LT(worst_mm, 1.0);
}

TEST(ControllerBridge, NominalMovesEndOnTargetWithoutSwing) {
  for (const Move& move : moves()) {
    const PlanarClosedLoopResult r = run(move);
    std::printf(
        "nominal %s: %.2f s, residual swing %.3g deg, max %.3g deg, final error %.3g mm, max speeds %.4f / "
        "%.4f m/s\n",
        name(move).c_str(), r.duration_s, r.residual_swing_deg, r.max_swing_deg, r.final_position_error_mm,
        r.max_trolley_speed_mps, r.max_bridge_speed_mps);
    EXPECT_EQ(r.refusal, "") << name(move);
    EXPECT_EQ(r.final_state, Reported::kIdle) << name(move);
    EXPECT_LT(r.residual_swing_deg, 0.005) << name(move);
    EXPECT_LT(r.final_position_error_mm, 1.0) << name(move);
    EXPECT_LT(r.max_trolley_speed_mps, 0.3 * 1.01) << name(move);
    EXPECT_LT(r.max_bridge_speed_mps, 0.2 * 1.01) << name(move);
  }
}

TEST(ControllerBridge, TheModesDoOnTheBridgeWhatTheyDoOnOneAxis) {
  // PD alone lags and leaves swing; the feedforward removes it on the model; the swing feedback
  // removes what a pendulum 5 % longer than the model leaves.
  const plan::PathPlan p = plan(moves()[0]);
  sim::CraneParams longer = lab_crane();
  longer.pendulum_scale = 1.05;
  const auto residual = [&](ControlMode mode, const sim::CraneParams& crane) {
    ControllerCoreSettings settings = bridge_controller();
    settings.pd.mode = mode;
    return run_planar_closed_loop(p.trajectory(), p.frame(), settings, crane, lab_bridge(), loop_settings())
        .residual_swing_deg;
  };
  const double pd = residual(ControlMode::kPd, lab_crane());
  const double ff = residual(ControlMode::kPdFf, lab_crane());
  const double ff_longer = residual(ControlMode::kPdFf, longer);
  const double swing_longer = residual(ControlMode::kPdFfSwing, longer);
  std::printf("residual swing: pd %.3g deg, pd-ff %.3g deg; pendulum x1.05: pd-ff %.3g deg, pd-ff-swing %.3g deg\n",
              pd, ff, ff_longer, swing_longer);
  EXPECT_GT(pd, 0.1);
  EXPECT_LT(ff, 0.005);
  EXPECT_GT(ff_longer, 0.1);
  EXPECT_LT(swing_longer, 0.05);
}

TEST(ControllerBridge, AHoistOnlyMoveKeepsTheCraneWhereItIs) {
  const plan::PlanarTask task{0.5, 0.7, 0.5, 0.7, 0.6, 0.6, 0.3, 0.0};
  auto planned = plan::plan_path(task, lab_rail(), lab_runway(), plan::PlannerSettings{});
  ASSERT_TRUE(planned.ok()) << planned.error().message;
  const PlanarClosedLoopResult r = run_planar_closed_loop(planned.value().trajectory(), planned.value().frame(),
                                                          bridge_controller(), lab_crane(), lab_bridge(), loop_settings());
  std::printf("hoist only 0.6 -> 0.3 m at (0.5, 0.7): %.2f s, residual %.3g deg, %.3g mm from where it was, cable %.4f m\n",
              r.duration_s, r.residual_swing_deg, r.final_position_error_mm, r.final_crane.cable_m);
  EXPECT_EQ(r.refusal, "");
  EXPECT_LT(r.residual_swing_deg, 0.005);
  EXPECT_LT(r.final_position_error_mm, 1.0);
  EXPECT_NEAR(r.final_crane.cable_m, 0.3, 1e-9);
}

/// The crane differs from the model: payload ×, pendulum length ×, friction × on both axes.
struct ModelError {
  double payload = 1.0, length = 1.0, friction = 1.0;
};

PlanarClosedLoopResult run_with(const Move& move, const ModelError& e) {
  sim::CraneParams crane = lab_crane();
  sim::BridgeParams bridge = lab_bridge();
  crane.payload_mass_kg *= e.payload;
  crane.pendulum_scale = e.length;
  crane.friction_static_n *= e.friction;
  crane.friction_kr_ns2pm2 *= e.friction;
  bridge.friction_static_n *= e.friction;
  bridge.friction_kr_ns2pm2 *= e.friction;
  return run(move, crane, bridge);
}

TEST(ControllerBridge, EachSingleModelErrorLeavesLittleSwing) {
  const ModelError errors[] = {{0.8, 1.0, 1.0},  {1.2, 1.0, 1.0}, {1.0, 0.95, 1.0},
                               {1.0, 1.05, 1.0}, {1.0, 1.0, 0.5}, {1.0, 1.0, 1.5}};
  for (const Move& move : moves()) {
    for (const ModelError& e : errors) {
      const PlanarClosedLoopResult r = run_with(move, e);
      std::printf("%s payload x%.2f length x%.2f friction x%.1f: residual %.3g deg, final error %.3g mm\n",
                  name(move).c_str(), e.payload, e.length, e.friction, r.residual_swing_deg,
                  r.final_position_error_mm);
      EXPECT_LT(r.residual_swing_deg, 0.05)
          << name(move) << " payload " << e.payload << " length " << e.length << " friction " << e.friction;
      EXPECT_EQ(r.final_state, Reported::kIdle);
    }
  }
}

TEST(ControllerBridge, TheWorstCombinationOfModelErrorsLeavesLittleSwing) {
  double worst = 0.0;
  std::string where;
  for (const Move& move : moves()) {
    for (double payload : {0.8, 1.2}) {
      for (double length : {0.95, 1.05}) {
        for (double friction : {0.5, 1.5}) {
          const PlanarClosedLoopResult r = run_with(move, {payload, length, friction});
          if (r.residual_swing_deg > worst) {
            worst = r.residual_swing_deg;
            where = name(move) + " payload x" + std::to_string(payload) + " length x" +
                    std::to_string(length) + " friction x" + std::to_string(friction);
          }
        }
      }
    }
  }
  std::printf("worst combination: residual %.3g deg at %s\n", worst, where.c_str());
  EXPECT_LT(worst, 0.1) << where;
}

TEST(ControllerBridge, ACancelStopsAlongThePathWithoutSwing) {
  for (const Move& move : moves()) {
    const plan::PathPlan p = plan(move);
    const plan::Trajectory& trj = p.trajectory();
    ClosedLoopSettings loop = loop_settings();
    loop.cancel_at_s = 0.5 * trj.duration_s();
    const PlanarClosedLoopResult r =
        run_planar_closed_loop(trj, p.frame(), bridge_controller(), lab_crane(), lab_bridge(), loop);
    const double decel_s = trj.duration_s() - trj.tf2_s();
    const double period_s = 2.0 * std::numbers::pi * std::sqrt(0.4 / 9.81);
    ASSERT_TRUE(r.stop_time_s.has_value());
    std::printf(
        "cancel %s at %.2f s: at rest after %.3f s (deceleration %.3f s + period %.3f s), residual %.3g deg, "
        "%.3g mm off the path\n",
        name(move).c_str(), *loop.cancel_at_s, *r.stop_time_s, decel_s, period_s, r.residual_swing_deg,
        1e3 * std::abs(p.frame().across_m(r.final_crane.x_m, r.final_crane.y_m)));
    EXPECT_LE(*r.stop_time_s, decel_s + period_s) << name(move);
    EXPECT_LT(r.residual_swing_deg, 0.01) << name(move);
    EXPECT_EQ(r.final_state, Reported::kIdle);
    // It stopped on the path, short of its end.
    EXPECT_LT(std::abs(p.frame().across_m(r.final_crane.x_m, r.final_crane.y_m)), 1e-3);
    EXPECT_LT(p.frame().along_m(r.final_crane.x_m, r.final_crane.y_m), p.length_m());
  }
}

TEST(ControllerBridge, AnEmergencyStopAtFullSpeedBrakesBothAxesToRestWithinOneSecond) {
  for (const Move& move : moves()) {
    const plan::PathPlan p = plan(move);
    const plan::Trajectory& trj = p.trajectory();
    ClosedLoopSettings loop = loop_settings();
    loop.estop_at_s = 0.5 * (trj.tf1_s() + trj.tf2_s());  // in the cruise: full speed
    const PlanarClosedLoopResult r =
        run_planar_closed_loop(trj, p.frame(), bridge_controller(), lab_crane(), lab_bridge(), loop);
    ASSERT_TRUE(r.stop_time_s.has_value());
    std::printf(
        "emergency stop %s at %.2f s: at rest after %.3f s, max swing %.3g deg, speeds at the end %.2g / "
        "%.2g m/s\n",
        name(move).c_str(), *loop.estop_at_s, *r.stop_time_s, r.max_swing_deg, r.final_crane.xd_mps,
        r.final_crane.yd_mps);
    EXPECT_LT(*r.stop_time_s, 1.0) << name(move);
    EXPECT_EQ(r.final_state, Reported::kEmergencyStop);
    EXPECT_LT(std::abs(r.final_crane.xd_mps), 0.005);
    EXPECT_LT(std::abs(r.final_crane.yd_mps), 0.005);
  }
}

// ------------------------------------------------------------------------- refused plans

/// The status after handing `order` to a core that sees the crane at (x, y) with `cable`.
Status after_order(const ControllerCoreSettings& settings, MoveOrder order, double x, double y,
                   double cable) {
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

TEST(ControllerBridge, APlanThatStartsWhereTheCraneIsIsAccepted) {
  const plan::PathPlan p = plan(moves()[0]);
  const Status s =
      after_order(bridge_controller(), MoveOrder{"j", p.trajectory(), 0.0, p.frame()}, 0.1, 0.1, 0.6);
  EXPECT_EQ(s.refusals, 0u) << s.refusal_text;
  EXPECT_EQ(s.state, Reported::kTracking);
}

TEST(ControllerBridge, APlanThatDoesNotStartAtTheBridgeIsRefused) {
  const plan::PathPlan p = plan(moves()[0]);
  const Status s =
      after_order(bridge_controller(), MoveOrder{"j", p.trajectory(), 0.0, p.frame()}, 0.1, 0.15, 0.6);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_EQ(s.refused_job_id, "j");
  EXPECT_EQ(s.refusal_code, "plan_rejected_by_controller");
  EXPECT_NE(s.refusal_text.find("trolley and bridge are at (0.1, 0.15) m"), std::string::npos)
      << s.refusal_text;
  EXPECT_EQ(s.state, Reported::kIdle);
}

TEST(ControllerBridge, APlanFasterThanTheBridgeIsRefused) {
  // Planned for a bridge of 0.4 m/s, handed to the 0.2 m/s one.
  const plan::PathPlan p = plan(moves()[2], lab_runway(0.4));
  const Status s =
      after_order(bridge_controller(), MoveOrder{"j", p.trajectory(), 0.0, p.frame()}, 0.5, 0.1, 0.6);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_EQ(s.refusal_code, "plan_rejected_by_controller");
  EXPECT_NE(s.refusal_text.find("speed_limit along its path"), std::string::npos) << s.refusal_text;
  EXPECT_NE(s.refusal_text.find("the bridge's 0.2 m/s"), std::string::npos) << s.refusal_text;
}

TEST(ControllerBridge, APlanOffTheRunwayIsRefused) {
  // A path that would end beyond the runway of a shorter crane.
  const plan::PathPlan p = plan(moves()[0]);
  ControllerCoreSettings settings = bridge_controller();
  settings.bridge->runway.runway_max_m = 1.2;
  const Status s = after_order(settings, MoveOrder{"j", p.trajectory(), 0.0, p.frame()}, 0.1, 0.1, 0.6);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_NE(s.refusal_text.find("beyond the runway"), std::string::npos) << s.refusal_text;
}

TEST(ControllerBridge, AOneAxisOrderOnACraneWithABridgeIsRefused) {
  plan::Task task{0.1, 0.9, 0.6, 0.4, 0.6};
  auto planned = plan::plan_move(task, lab_rail(), plan::PlannerSettings{});
  ASSERT_TRUE(planned.ok());
  const Status s = after_order(bridge_controller(),
                               MoveOrder{"j", plan::make_trajectory(task, planned.value())}, 0.1, 0.1, 0.6);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_NE(s.refusal_text.find("this crane has a bridge"), std::string::npos) << s.refusal_text;
}

TEST(ControllerBridge, APathOrderOnACraneWithoutABridgeIsRefused) {
  const plan::PathPlan p = plan(moves()[0]);
  ControllerCoreSettings settings = bridge_controller();
  settings.bridge.reset();
  const Status s = after_order(settings, MoveOrder{"j", p.trajectory(), 0.0, p.frame()}, 0.1, 0.1, 0.6);
  EXPECT_EQ(s.refusals, 1u);
  EXPECT_NE(s.refusal_text.find("this crane has no bridge"), std::string::npos) << s.refusal_text;
}

// ---------------------------------------------------------------------------- soft limits

/// A core tracking the first move, measured at its start, then once with `m` changed.
struct SoftLimitRun {
  Mode mode;
  std::string log;
  Command command;
};
SoftLimitRun after_measuring(const std::function<void(Measurement&)>& change) {
  const plan::PathPlan p = plan(moves()[0]);
  ControllerCore core(bridge_controller());
  Measurement m;
  m.x_m = m.y_m = 0.1;
  m.cable_m = 0.6;
  core.step(0.0, m);
  core.execute(MoveOrder{"j", p.trajectory(), 0.0, p.frame()});
  m.crane_time_s = m.received_s = 0.001;
  core.step(0.001, m);
  EXPECT_EQ(core.mode(), Mode::kTracking);
  change(m);
  m.crane_time_s = m.received_s = 0.002;
  const StepOutput out = core.step(0.002, m);
  SoftLimitRun r{core.mode(), "", out.command.value_or(Command{})};
  for (const LogEntry& line : out.log) r.log += line.text + "\n";
  return r;
}

TEST(ControllerBridge, ABridgeTooFastOrOffTheRunwayStopsTheCrane) {
  const SoftLimitRun fast = after_measuring([](Measurement& m) { m.yd_mps = 0.25; });
  EXPECT_EQ(fast.mode, Mode::kStopping);
  EXPECT_NE(fast.log.find("soft limit: bridge at 0.25 m/s, above the speed limit"), std::string::npos)
      << fast.log;
  // Braking from the measured speed: the bridge is pushed back.
  EXPECT_LT(fast.command.bridge_force_n, 0.0);
  const SoftLimitRun off = after_measuring([](Measurement& m) { m.y_m = -0.02; });
  // At rest already (the measured bridge does not move): stopped at once, the job ends there.
  EXPECT_NE(off.log.find("soft limit: bridge at -0.02 m, beyond the runway"), std::string::npos) << off.log;
  EXPECT_NE(off.log.find("move stopped at (0.1, -0.02) m"), std::string::npos) << off.log;
  EXPECT_EQ(off.mode, Mode::kIdle);
  const SoftLimitRun within = after_measuring([](Measurement& m) { m.yd_mps = 0.21; });
  EXPECT_EQ(within.mode, Mode::kTracking) << within.log;
}

TEST(ControllerBridge, AResetIsRefusedWhileTheBridgeStillMoves) {
  ControllerCore core(bridge_controller());
  Measurement m;
  m.x_m = 0.5;
  m.y_m = 0.7;
  m.cable_m = 0.4;
  core.step(0.0, m);
  core.emergency_stop();
  m.crane_time_s = m.received_s = 0.001;
  core.step(0.001, m);
  ASSERT_EQ(core.mode(), Mode::kEmergencyStop);
  m.crane_time_s = m.received_s = 0.002;
  core.step(0.002, m);  // at rest: latched, holding
  EXPECT_TRUE(core.status().trolley_at_rest);
  m.yd_mps = 0.01;
  core.reset();
  m.crane_time_s = m.received_s = 0.003;
  const StepOutput out = core.step(0.003, m);
  EXPECT_EQ(core.mode(), Mode::kEmergencyStop);
  EXPECT_EQ(core.status().refusal_code, "reset_refused");
  EXPECT_NE(core.status().refusal_text.find("the bridge still moves"), std::string::npos)
      << core.status().refusal_text;
  ASSERT_TRUE(out.command.has_value());
  m.yd_mps = 0.0;
  core.reset();
  m.crane_time_s = m.received_s = 0.004;
  core.step(0.004, m);
  EXPECT_EQ(core.mode(), Mode::kIdle);
}

TEST(ControllerBridge, ACancelWhileDeceleratingFinishesThePlansOwnDeceleration) {
  const plan::PathPlan p = plan(moves()[0]);
  const plan::Trajectory& trj = p.trajectory();
  ClosedLoopSettings loop = loop_settings();
  loop.cancel_at_s = trj.tf2_s() + 0.3;
  const PlanarClosedLoopResult r =
      run_planar_closed_loop(trj, p.frame(), bridge_controller(), lab_crane(), lab_bridge(), loop);
  ASSERT_TRUE(r.stop_time_s.has_value());
  std::printf("cancel while decelerating: at rest after %.3f s, residual %.3g deg, %.3g mm from the target\n",
              *r.stop_time_s, r.residual_swing_deg, r.final_position_error_mm);
  EXPECT_LT(r.residual_swing_deg, 0.01);
  EXPECT_LT(r.final_position_error_mm, 1.0);  // the plan's own end
}

// ------------------------------------------------------------------------------ idle hold

TEST(ControllerBridge, TheIdleHoldDampsASwingInBothPlanes) {
  const ControllerCoreSettings settings = bridge_controller();
  ControllerCore core(settings);
  sim::CraneState3D s0;
  s0.x_m = 0.5;
  s0.y_m = 0.7;
  s0.cable_m = 0.4;
  s0.theta_x_rad = 2.0 / kDeg;
  s0.theta_y_rad = -1.5 / kDeg;
  sim::CraneSimulator3D sim(lab_crane(), lab_bridge(), s0);
  const auto amplitude_deg = [&] {
    const double w = std::sqrt(9.81 / 0.4);
    const sim::CraneState3D& s = sim.state();
    return kDeg * std::hypot(std::hypot(s.theta_x_rad, s.theta_xd_radps / w),
                             std::hypot(s.theta_y_rad, s.theta_yd_radps / w));
  };
  const double before = amplitude_deg();
  bool at_rest = false;
  for (int i = 0; i < 15000; ++i) {
    const double t = i * 1e-3;
    Measurement m;
    m.crane_time_s = m.received_s = t;
    const sim::CraneState3D& s = sim.state();
    m.x_m = s.x_m;
    m.xd_mps = s.xd_mps;
    m.y_m = s.y_m;
    m.yd_mps = s.yd_mps;
    m.cable_m = s.cable_m;
    m.theta_rad = s.theta_x_rad;
    m.thetad_radps = s.theta_xd_radps;
    m.theta_y_rad = s.theta_y_rad;
    m.theta_yd_radps = s.theta_yd_radps;
    const StepOutput out = core.step(t, m);
    ASSERT_TRUE(out.command.has_value());
    sim.advance(out.command->force_n, out.command->bridge_force_n, {out.command->cable_m, 0.0, 0.0}, 1e-3,
                2.5e-4);
    at_rest = core.status().trolley_at_rest;
  }
  std::printf("idle hold: swing amplitude %.3g deg -> %.3g deg in 15 s, held %.3g mm from the hold point\n",
              before, amplitude_deg(), 1e3 * std::hypot(sim.state().x_m - 0.5, sim.state().y_m - 0.7));
  EXPECT_LT(amplitude_deg(), 0.05 * before);
  EXPECT_LT(std::hypot(sim.state().x_m - 0.5, sim.state().y_m - 0.7), 0.005);
  EXPECT_TRUE(at_rest);
  EXPECT_EQ(core.mode(), Mode::kIdle);
}

// ---------------------------------------------------------- without a bridge: as before

/// The recorded figures are those of x86-64 (SSE2, no fused multiply-add): a compiler that fuses
/// multiply and add (GCC on aarch64 by default) rounds differently, bit for bit.
#if defined(__x86_64__) && !defined(__FMA__)
constexpr bool kRecordedArithmetic = true;
#else
constexpr bool kRecordedArithmetic = false;
#endif

TEST(ControllerBridge, WithoutABridgeTheOneAxisClosedLoopIsBitForBitAsBefore) {
  if (!kRecordedArithmetic) GTEST_SKIP() << "figures recorded on x86-64 without FMA";
  // Figures of main at 1915b18 (before the bridge), recorded in hexadecimal: a move 0.1 -> 0.9 m,
  // cable 0.6 -> 0.4 -> 0.6, on a crane with 20 % more payload and a 5 % longer pendulum, in mode
  // pd-ff-swing: nominal, cancelled and emergency-stopped at half time, and with a swing at the start.
  const double expected[4][9] = {
      {0x1.878b944f98196p+1, 0x1.a6a263148a564p-7, 0x1.df575ee9c721p-1, 0x1.cc5216b067fe3p-1,
       0x1.3371c20749e1p-2, 0x1.a0afd736f2e21p+0, 0x1.e0a0d392b6cecp+2, -0x1p+0, 0x1.e8dba912996cp-10},
      {0x1.eca16ed73b011p+1, 0x1.04006fbca0ac6p-5, 0x1.faad4c06f145fp+7, 0x1.4b1738502489cp-1,
       0x1.3371c20749e1p-2, 0x1.3a2c261a4cfcep-1, 0x1.e0a0d392b6cecp+2, 0x1.7d70a3d70a3d7p+0,
       0x1.f53253e06e212p-16},
      {0x1.eb4df330d4bcap+2, 0x1.eb4df330d4bcap+2, 0x1.64807343ae78dp+8, 0x1.164566c6d1adbp-1,
       0x1.3371c20749e1p-2, 0x1.3a2c261a4cfcep-1, 0x1.f1c5861e2b346p+2, 0x1.3333333333334p-2,
       0x1.eaf44a94619e4p+2},
      {0x1.839cc7fe7daf5p+1, 0x1.b8488423830fp-4, 0x1.ff5b0e7ec17a8p-1, 0x1.cc49e497efef4p-1,
       0x1.3374a28c54c4cp-2, 0x1.190525a62918ap+6, 0x1.d3fd2af319a25p+2, -0x1p+0, 0x1.c6afcd050825dp-10},
  };
  const plan::CraneLimits limits = lab_rail();
  const plan::Task task{0.1, 0.9, 0.6, 0.4, 0.6};
  // The figures were recorded with the PSO (the planner's search then); the loop is what is compared.
  plan::PlannerSettings pso;
  pso.method = plan::PlannerMethod::kPso;
  auto planned = plan::plan_move(task, limits, pso);
  ASSERT_TRUE(planned.ok());
  const plan::Trajectory trj = plan::make_trajectory(task, planned.value());
  ControllerCoreSettings core = bridge_controller();
  core.bridge.reset();
  sim::CraneParams crane = lab_crane();
  crane.payload_mass_kg *= 1.2;
  crane.pendulum_scale = 1.05;
  for (int scenario = 0; scenario < 4; ++scenario) {
    ClosedLoopSettings loop = loop_settings();
    if (scenario == 1) loop.cancel_at_s = 0.5 * trj.duration_s();
    if (scenario == 2) loop.estop_at_s = 0.5 * trj.duration_s();
    if (scenario == 3) loop.initial_swing_rad = 0.02;
    const ClosedLoopResult r = run_closed_loop(trj, core, crane, loop);
    const double got[9] = {r.max_swing_deg,
                           r.residual_swing_deg,
                           r.final_position_error_mm,
                           r.final_position_m,
                           r.max_speed_mps,
                           r.rms_tracking_error_mm,
                           r.max_force_n,
                           r.stop_time_s.value_or(-1.0),
                           r.end_swing_amplitude_deg};
    for (int i = 0; i < 9; ++i)
      EXPECT_EQ(got[i], expected[scenario][i]) << "scenario " << scenario << " figure " << i;
  }
}

TEST(ControllerBridge, WithoutABridgeTheIdleHoldEmergencyStopAndResetAreBitForBitAsBefore) {
  if (!kRecordedArithmetic) GTEST_SKIP() << "figures recorded on x86-64 without FMA";
  // main at 1915b18: the core idle with a swinging payload, an emergency stop at 3 s, a reset at
  // 6 s, on the one-axis simulator; the trolley, the swing and the sum of the commanded forces.
  ControllerCoreSettings settings;
  settings.pd.mode = ControlMode::kPdFfSwing;
  settings.limits.rail_min_m = 0.0;
  settings.limits.rail_max_m = 1.0;
  ControllerCore core(settings);
  sim::CraneState s0;
  s0.x_m = 0.5;
  s0.cable_m = 0.4;
  s0.theta_rad = 0.03;
  sim::CraneSimulator sim(sim::CraneParams{}, s0);
  double sum_force = 0.0;
  for (int i = 0; i < 8000; ++i) {
    const double t = i * 1e-3;
    if (i == 3000) core.emergency_stop();
    if (i == 6000) core.reset();
    Measurement m;
    m.crane_time_s = sim.time_s();
    m.x_m = sim.state().x_m;
    m.xd_mps = sim.state().xd_mps;
    m.cable_m = sim.state().cable_m;
    m.theta_rad = sim.state().theta_rad;
    m.thetad_radps = sim.state().thetad_radps;
    m.received_s = t;
    const StepOutput out = core.step(t, m);
    const Command c = out.command.value_or(Command{0.0, 0.4, 0, 0, true});
    sum_force += c.force_n;
    if (c.brake) {
      sim.apply_brake();
    } else {
      sim.release_brake();
    }
    sim.advance(c.force_n, {c.cable_m, c.cabled_mps, c.cabledd_mps2}, 1e-3, 2.5e-4);
  }
  EXPECT_EQ(sim.state().x_m, 0x1.e55e5e50b656cp-2);
  EXPECT_EQ(sim.state().theta_rad, 0x1.149dd0cd1d7bap-14);
  EXPECT_EQ(sim.state().thetad_radps, -0x1.900ccd197622p-13);
  EXPECT_EQ(sum_force, -0x1.2c0dcc0227d13p+10);
  EXPECT_EQ(core.mode(), Mode::kIdle);
}

}  // namespace
}  // namespace crane::control
