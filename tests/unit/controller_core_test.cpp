// The controller core through every transition, on the simulated crane, with a fake clock.
#include "crane/control/controller_core.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/plan/planner.h"
#include "crane/sim/crane_dynamics.h"

namespace crane::control {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// The lab crane of the paper's experiment: rail 0–1 m, cable 0.2–0.8 m, Vmax 0.3 m/s.
config::PlantConfig lab_plant() {
  config::PlantConfig p = config::default_config();
  p.crane.limits.rail_min_m = 0.0;
  p.crane.limits.rail_max_m = 1.0;
  p.crane.limits.cable_min_m = 0.2;
  p.crane.limits.cable_max_m = 0.8;
  p.crane.limits.hoist_speed_max_mps = 0.3;
  p.crane.limits.swing_limit_rad = 0.2;
  p.controller.mode = control::ControlMode::kPdFf;
  p.controller.settle_s = 1.0;
  p.controller.telemetry_timeout_s = 0.1;
  return p;
}

plan::Trajectory paper_move(double from_m = 0.0, double to_m = 0.6, double alpha = 5.0) {
  plan::Task task;
  task.start_m = from_m;
  task.target_m = to_m;
  task.cable_start_m = task.cable_travel_m = task.cable_end_m = 0.4;
  plan::CraneLimits limits = lab_plant().crane.limits;
  plan::PlannerSettings settings;
  settings.alpha = alpha;
  const auto plan = plan::plan_move(task, limits, settings);
  EXPECT_TRUE(plan.ok());
  return plan::make_trajectory(task, plan.value());
}

/// The core on the simulated crane at 1 kHz; the clock is the loop's own.
class Harness {
 public:
  explicit Harness(ControllerCoreSettings settings = config::controller_core_settings(lab_plant()))
      : core(settings), sim(lab_plant().simulator.crane, initial()) {}

  static sim::CraneState initial() {
    sim::CraneState s;
    s.x_m = 0.0;
    s.cable_m = 0.4;
    return s;
  }
  /// Steps for `seconds`; while `telemetry` is false the core gets no fresh sample.
  void run(double seconds, bool telemetry = true) {
    const long n = std::lround(seconds / kPeriod);
    for (long i = 0; i < n; ++i) step(telemetry);
  }
  /// Steps until `done` holds (true) or `limit_s` passes (false).
  bool run_until(const std::function<bool()>& done, double limit_s) {
    const long n = std::lround(limit_s / kPeriod);
    for (long i = 0; i < n; ++i) {
      if (done()) return true;
      step(true);
    }
    return done();
  }
  void step(bool telemetry = true) {
    if (telemetry) {
      Measurement m;
      m.crane_time_s = sim.time_s();
      m.x_m = sim.state().x_m;
      m.xd_mps = sim.state().xd_mps;
      m.cable_m = sim.state().cable_m;
      m.cabled_mps = sim.state().cabled_mps;
      m.theta_rad = sim.state().theta_rad;
      m.thetad_radps = sim.state().thetad_radps;
      m.received_s = now;
      latest = m;
    }
    StepOutput out = core.step(now, latest);
    for (auto& r : out.reports) reports.push_back(r);
    if (out.command) {
      last = *out.command;
      if (last.brake && !sim.braked()) sim.apply_brake();
      if (!last.brake && sim.braked()) sim.release_brake();
      sim.advance(last.force_n, {last.cable_m, last.cabled_mps, last.cabledd_mps2}, kPeriod, 2.5e-4);
    } else {
      sim.advance(0.0, {sim.state().cable_m, 0.0, 0.0}, kPeriod, 2.5e-4);
    }
    max_swing = std::max(max_swing, std::abs(sim.state().theta_rad));
    now += kPeriod;
  }
  bool reported(Reported state) const {
    for (const auto& r : reports) {
      if (r.state == state) return true;
    }
    return false;
  }
  bool at_rest() const { return std::abs(sim.state().xd_mps) < 0.005; }

  static constexpr double kPeriod = 1e-3;
  ControllerCore core;
  sim::CraneSimulator sim;
  std::optional<Measurement> latest;
  std::vector<Status> reports;
  Command last;
  double now = 0.0;
  double max_swing = 0.0;
};

TEST(ControllerCore, TracksSettlesAndCompletesThePaperMove) {
  Harness h;
  h.run(0.01);
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
  h.core.execute({"paper", paper_move()});
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kTracking);
  EXPECT_EQ(h.core.status().job_id, "paper");
  ASSERT_TRUE(h.run_until([&] { return h.core.mode() == Mode::kSettling; }, 4.0));
  ASSERT_TRUE(h.run_until([&] { return h.core.mode() == Mode::kIdle; }, 2.0));
  EXPECT_TRUE(h.reported(Reported::kDone));
  EXPECT_EQ(h.core.status().last_job_id, "paper");
  EXPECT_EQ(h.core.status().last_job_end, MoveEnd::kCompleted);
  EXPECT_NEAR(h.sim.state().x_m, 0.6, 0.002);
  EXPECT_LT(h.core.status().residual_swing_rad, 0.5 * kDeg);
  EXPECT_TRUE(h.core.status().trolley_at_rest);
  // The same job again is never run twice.
  h.core.execute({"paper", paper_move(0.6, 0.0)});
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
}

TEST(ControllerCore, CancelInStageOneStopsSwingFreeWithinTheBound) {
  Harness h;
  const plan::Trajectory move = paper_move();
  h.core.execute({"paper", move});
  h.run(0.5 * move.tf1_s());
  h.core.cancel("paper");
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kStopping) << "the stop begins within one control period";
  const double cancel_s = h.now;
  ASSERT_TRUE(h.run_until([&] { return h.core.mode() == Mode::kIdle; }, 5.0));
  EXPECT_TRUE(h.reported(Reported::kStopped));
  EXPECT_EQ(h.core.status().last_job_end, MoveEnd::kStopped);
  const double pendulum_s = 2.0 * std::numbers::pi * std::sqrt(0.4 / 9.81);
  EXPECT_LT(h.now - cancel_s, (move.duration_s() - move.tf2_s()) + pendulum_s);
  EXPECT_TRUE(h.at_rest());
  EXPECT_LT(h.sim.state().x_m, 0.3);
  double residual = 0.0;
  for (int i = 0; i < 2000; ++i) {
    h.step();
    residual = std::max(residual, std::abs(h.sim.state().theta_rad));
  }
  EXPECT_LT(residual, 0.5 * kDeg);
}

TEST(ControllerCore, CancelOfAnotherJobIsIgnored) {
  Harness h;
  h.core.execute({"paper", paper_move()});
  h.run(0.3);
  h.core.cancel("other");
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kTracking);
}

TEST(ControllerCore, EmergencyStopOverridesTrackingAndLatchesUntilReset) {
  Harness h;
  h.core.execute({"paper", paper_move()});
  h.run(1.5);  // cruise at 0.3 m/s
  h.core.emergency_stop();
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop);
  const double estop_s = h.now;
  // A reset while the trolley still brakes is refused, with a reason.
  h.core.reset();
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop);
  EXPECT_EQ(h.core.status().refusal_code, "reset_refused");
  EXPECT_EQ(h.core.status().refusals, 1u);
  ASSERT_TRUE(h.run_until([&] { return h.core.status().trolley_at_rest; }, 2.0));
  // 0.3 m/s at 1 m/s²: 0.3 s, plus the settling of the measured speed.
  EXPECT_LT(h.now - estop_s, 0.6);
  EXPECT_EQ(h.core.status().last_job_end, MoveEnd::kStopped);
  EXPECT_TRUE(h.last.brake) << "held by the brake while latched";
  // Latched: a plan is refused, and nothing moves.
  h.core.execute({"next", paper_move(h.sim.state().x_m, 0.9)});
  h.run(0.5);
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop);
  EXPECT_EQ(h.core.status().refused_job_id, "next");
  EXPECT_EQ(h.core.status().refusal_code, "plan_rejected_by_controller");
  // Reset at rest: idle again, and the idle hold damps the swing the stop left.
  h.core.reset();
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
  EXPECT_FALSE(h.last.brake);
  h.run(8.0);
  EXPECT_LT(std::abs(h.sim.state().theta_rad), 0.5 * kDeg);
}

// The second path to the brake: the supervising dispatcher's heartbeat lists the crane as
// emergency-stopped. A controller that never read the stop command brakes and latches from it,
// a listing older than a reset this controller accepted does not latch it again, and no
// heartbeat ever releases the latch.
TEST(ControllerCore, TheSupervisorsLatchListBrakesAndLatchesWithoutAStopCommand) {
  Harness h;
  h.core.execute({"paper", paper_move()});
  h.run(1.5);  // cruise at 0.3 m/s
  h.core.supervisor_lists(false, h.now);
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kTracking) << "a heartbeat that does not list the crane changes nothing";
  h.core.supervisor_lists(true, h.now);
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop) << "the listing latches within one tick";
  ASSERT_TRUE(h.run_until([&] { return h.core.status().trolley_at_rest; }, 2.0));
  EXPECT_TRUE(h.last.brake);
  // A heartbeat that no longer lists it releases nothing: only a reset does.
  h.core.supervisor_lists(false, h.now);
  h.run(0.2);
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop);

  // Reset at rest. The dispatcher's heartbeats still list the crane for a while (it has not
  // read the reset yet): within the grace they do not latch it again.
  h.core.supervisor_lists(true, h.now);
  h.core.reset();
  h.step();
  ASSERT_EQ(h.core.mode(), Mode::kIdle);
  const double released_s = h.now;
  for (double t = 0.1; t < ControllerCore::kResetGraceS - 0.05; t += 0.1) {
    h.run(0.1);
    h.core.supervisor_lists(true, h.now);
    h.step();
    ASSERT_EQ(h.core.mode(), Mode::kIdle) << "a listing " << h.now - released_s << " s after the release";
  }
  // The dispatcher releases too; a later listing is a new emergency stop: latched at once.
  h.core.supervisor_lists(false, h.now + 0.01);
  h.run(0.05);
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
  h.core.supervisor_lists(true, h.now);
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop) << "a listing after the dispatcher's release latches";
}

// A dispatcher that still lists the crane kResetGraceS after the controller's reset refused the
// reset (or never read it): the controller latches again, so that both latches agree.
TEST(ControllerCore, AListingThatOutlastsTheResetGraceLatchesAgain) {
  Harness h;
  h.run(0.2);
  h.core.emergency_stop();
  h.run(0.5);
  ASSERT_EQ(h.core.mode(), Mode::kEmergencyStop);
  h.core.reset();
  h.step();
  ASSERT_EQ(h.core.mode(), Mode::kIdle);
  h.core.supervisor_lists(true, h.now);
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
  h.run(ControllerCore::kResetGraceS + 0.1);
  // The same heartbeat again decides nothing new; a newer one past the grace latches.
  h.core.supervisor_lists(true, h.now - ControllerCore::kResetGraceS - 0.05);
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
  h.core.supervisor_lists(true, h.now);
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop);
}

// The idle hold damps a swing by moving the trolley, then brings it back. Only once that is over
// does the controller report the trolley at rest: a plan made from the position it reports then
// still starts within the start tolerance when it arrives seconds later.
TEST(ControllerCore, IdleHoldReportsRestOnlyOnceItNoLongerMovesTheTrolley) {
  Harness h;
  h.core.execute({"paper", paper_move()});
  h.run(1.5);  // cruise at 0.3 m/s
  h.core.emergency_stop();
  ASSERT_TRUE(h.run_until([&] { return h.core.status().trolley_at_rest; }, 2.0));
  ASSERT_GT(std::abs(h.sim.state().theta_rad) + std::abs(h.sim.state().thetad_radps), 1.0 * kDeg)
      << "the stop left no swing to damp";
  h.core.reset();
  h.step();
  ASSERT_EQ(h.core.mode(), Mode::kIdle);
  const double reset_x = h.sim.state().x_m;
  double farthest_m = 0.0;  // how far the hold moved the trolley
  ASSERT_TRUE(h.run_until(
      [&] {
        farthest_m = std::max(farthest_m, std::abs(h.sim.state().x_m - reset_x));
        return h.core.status().trolley_at_rest;
      },
      20.0));
  EXPECT_GT(farthest_m, 0.02) << "the hold did not have to move the trolley: the test shows nothing";
  const double rest_x = h.sim.state().x_m;
  for (int i = 0; i < 5000; ++i) {
    h.step();
    ASSERT_LT(std::abs(h.sim.state().x_m - rest_x), config::controller_core_settings(lab_plant()).start_tolerance_m)
        << "the trolley moved on after the controller said it was at rest";
  }
}

TEST(ControllerCore, EmergencyStopOverridesACancelsStopRamp) {
  Harness h;
  const plan::Trajectory move = paper_move(0.0, 0.9, 100.0);
  h.core.execute({"slow", move});
  h.run(0.6);
  h.core.cancel("slow");
  h.run(0.05);
  ASSERT_EQ(h.core.mode(), Mode::kStopping);
  h.core.emergency_stop();
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop) << "within one control period";
  const double estop_s = h.now;
  ASSERT_TRUE(h.run_until([&] { return h.at_rest() && h.core.status().trolley_at_rest; }, 1.0));
  EXPECT_LT(h.now - estop_s, 1.0);
}

TEST(ControllerCore, EmergencyStopOverridesAPlanThatHasJustArrived) {
  Harness h;
  h.run(0.01);
  h.core.execute({"paper", paper_move()});
  h.core.emergency_stop();
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop);
  // The job is over, and the status says so (its dispatcher waits for this job's end).
  EXPECT_EQ(h.core.status().last_job_id, "paper");
  EXPECT_EQ(h.core.status().last_job_end, MoveEnd::kStopped);
  h.run(0.5);
  EXPECT_LT(std::abs(h.sim.state().x_m), 1e-6) << "the plan never started";
  EXPECT_TRUE(h.core.status().trolley_at_rest);
}

TEST(ControllerCore, StaleTelemetryFaultsAndAbandonsTheMoveThenRecovers) {
  Harness h;
  h.core.execute({"paper", paper_move()});
  h.run(0.5);
  h.run(0.2, false);
  EXPECT_EQ(h.core.mode(), Mode::kFault);
  EXPECT_EQ(h.last.force_n, 0.0);
  EXPECT_EQ(h.core.status().last_job_end, MoveEnd::kAbandoned);
  EXPECT_EQ(h.core.status().last_job_id, "paper");
  h.step(true);
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
}

TEST(ControllerCore, EmergencyStopDuringAFaultAppliesTheBrake) {
  Harness h;
  h.core.execute({"paper", paper_move()});
  h.run(1.2);
  h.run(0.2, false);
  ASSERT_EQ(h.core.mode(), Mode::kFault);
  h.core.emergency_stop();
  h.step(false);
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop);
  EXPECT_TRUE(h.last.brake) << "no feedback to brake with: the holding brake";
  // Telemetry back: still latched.
  h.run(0.5, true);
  EXPECT_EQ(h.core.mode(), Mode::kEmergencyStop);
}

TEST(ControllerCore, RefusesPlansThatBreakTheCranesLimits) {
  Harness h;
  h.run(0.01);
  // 0 -> 3 m on a 1 m rail, a 0.5 s ramp of k = 4000 (a stranger's plan).
  plan::Task task;
  task.start_m = 0.0;
  task.target_m = 3.0;
  task.cable_start_m = task.cable_travel_m = task.cable_end_m = 0.4;
  plan::RampShape ramp{0.5, 4000.0, 1.0, 0.4, 0.4, 9.81};
  h.core.execute({"hostile", plan::Trajectory(task, ramp, ramp)});
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
  EXPECT_EQ(h.core.status().refused_job_id, "hostile");
  EXPECT_EQ(h.core.status().refusal_code, "plan_rejected_by_controller");
  h.run(0.5);
  EXPECT_LT(std::abs(h.sim.state().x_m), 0.01) << "the trolley stays put";
  // A plan that starts somewhere else than the trolley.
  h.core.execute({"elsewhere", paper_move(0.3, 0.9)});
  h.step();
  EXPECT_EQ(h.core.status().refused_job_id, "elsewhere");
  EXPECT_NE(h.core.status().refusal_text.find("starts at"), std::string::npos) << h.core.status().refusal_text;
  EXPECT_EQ(h.core.status().refusals, 2u);
}

TEST(ControllerCore, SupervisionLossStopsOrFinishesByPolicy) {
  for (const bool finish : {true, false}) {
    ControllerCoreSettings s = config::controller_core_settings(lab_plant());
    s.finish_on_supervision_loss = finish;
    s.supervision_timeout_s = 0.2;
    Harness h(s);
    h.core.heard_supervisor(0.0);
    h.core.execute({"paper", paper_move()});
    h.step();
    EXPECT_TRUE(h.core.status().supervised);
    h.run(1.2);  // no heartbeat since t = 0
    EXPECT_FALSE(h.core.status().supervised);
    ASSERT_TRUE(h.run_until([&] { return h.core.mode() == Mode::kIdle; }, 6.0));
    EXPECT_EQ(h.core.status().last_job_end, finish ? MoveEnd::kCompleted : MoveEnd::kStopped) << finish;
  }
}

TEST(ControllerCore, APlanWaitsForTheFirstTelemetryThenStartsOrIsRefused) {
  Harness h;
  h.core.execute({"early", paper_move()});
  h.run(0.1, false);
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
  h.step(true);
  EXPECT_EQ(h.core.mode(), Mode::kTracking);

  Harness late;
  late.core.execute({"never", paper_move()});
  late.run(6.0, false);
  EXPECT_EQ(late.core.status().refused_job_id, "never");
}

TEST(ControllerCore, SoftLimitStopsACraneFasterThanItsLimit) {
  Harness h;
  h.core.execute({"paper", paper_move()});
  h.run(0.2);
  // The crane runs away (a broken drive): measured far above Vmax·(1 + margin).
  sim::CraneState runaway = h.sim.state();
  runaway.xd_mps = 0.5;
  h.sim = sim::CraneSimulator(lab_plant().simulator.crane, runaway);
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kStopping) << "a protective stop";
  ASSERT_TRUE(h.run_until([&] { return h.core.mode() == Mode::kIdle; }, 5.0));
  EXPECT_EQ(h.core.status().last_job_end, MoveEnd::kStopped);
  EXPECT_GE(h.sim.state().x_m, -0.01);
  EXPECT_LE(h.sim.state().x_m, 1.01);
}

TEST(ControllerCore, ShutdownStopsTheMoveAndRefusesNewOnes) {
  Harness h;
  h.core.execute({"paper", paper_move()});
  h.run(1.5);
  h.core.shutdown();
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kStopping);
  EXPECT_FALSE(h.core.quiescent());
  ASSERT_TRUE(h.run_until([&] { return h.core.quiescent(); }, 5.0));
  EXPECT_TRUE(h.at_rest());
  h.core.execute({"late", paper_move(h.sim.state().x_m, 0.9)});
  h.step();
  EXPECT_EQ(h.core.status().refused_job_id, "late");
}

TEST(ControllerCore, NonFiniteTelemetryIsTreatedAsStale) {
  Harness h;
  h.core.execute({"paper", paper_move()});
  h.run(0.3);
  for (int i = 0; i < 200; ++i) {
    Measurement m = *h.latest;
    m.x_m = std::nan("");
    m.received_s = h.now;
    h.latest = m;
    const auto out = h.core.step(h.now, h.latest);
    if (out.command) {
      EXPECT_TRUE(std::isfinite(out.command->force_n));
    }
    h.now += Harness::kPeriod;
  }
  EXPECT_EQ(h.core.mode(), Mode::kFault);
}

}  // namespace
}  // namespace crane::control

namespace crane::control {
namespace {

// A job to where the trolley already is, with the same cable: a plan of zero duration. It runs
// (settles and completes) rather than being refused.
TEST(ControllerCore, AZeroDurationPlanCompletes) {
  Harness h;
  h.run(0.01);
  h.core.execute({"stay", paper_move(0.0, 0.0)});
  ASSERT_TRUE(h.run_until([&] { return h.reported(Reported::kDone); }, 3.0)) << h.core.status().refusal_text;
  EXPECT_EQ(h.core.status().refusals, 0u);
  EXPECT_EQ(h.core.status().last_job_end, MoveEnd::kCompleted);
}

}  // namespace
}  // namespace crane::control

namespace crane::control {
namespace {

// A job names its load (JobRequest.payload_mass_kg, carried on the plan): the feedforward assumes
// it, and a load beyond the crane's rated load is refused.
TEST(ControllerCore, TheJobsPayloadIsWhatTheFeedforwardAssumes) {
  config::PlantConfig plant = lab_plant();
  plant.crane.payload_max_kg = 3.0;
  // The crane carries 2.5 kg, the model says 1.025 kg: told the load, the controller tracks the
  // plan closer (its feedforward pulls the payload's weight component m·g·θ right).
  sim::CraneParams loaded = plant.simulator.crane;
  loaded.payload_mass_kg = 2.5;
  const auto tracking_error = [&](double payload_kg) {
    Harness h(config::controller_core_settings(plant));
    h.sim = sim::CraneSimulator(loaded, Harness::initial());
    h.run(0.01);
    h.core.execute({"paper", paper_move(), payload_kg});
    EXPECT_TRUE(h.run_until([&] { return h.core.mode() == Mode::kSettling; }, 4.0));
    return h.core.status().max_tracking_error_m;
  };
  const double told = tracking_error(2.5), untold = tracking_error(0.0);
  EXPECT_LT(told, 0.5 * untold) << "told " << told << " m, untold " << untold << " m";

  Harness h(config::controller_core_settings(plant));
  h.run(0.01);
  h.core.execute({"overload", paper_move(), 3.5});
  h.step();
  EXPECT_EQ(h.core.mode(), Mode::kIdle);
  EXPECT_EQ(h.core.status().refused_job_id, "overload");
  EXPECT_NE(h.core.status().refusal_text.find("rated load"), std::string::npos) << h.core.status().refusal_text;
}

}  // namespace
}  // namespace crane::control
