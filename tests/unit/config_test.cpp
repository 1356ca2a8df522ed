// Plant configuration: the shipped files load; every kind of bad input fails with
// `file:line: key: reason`.

#include <gtest/gtest.h>

#include <cmath>

#include "crane/config/plant_config.h"

namespace crane::config {
namespace {

std::string error_of(const std::string& yaml) {
  auto c = parse_plant_config(yaml, "plant.yaml");
  return c.ok() ? std::string("ok") : c.error().message;
}

TEST(Config, ShippedPlantFilesLoad) {
  for (const char* name : {"lab-crane.yaml", "industrial-10m.yaml", "lab-crane-3d.yaml", "lab-hall.yaml"}) {
    auto c = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/" + name);
    ASSERT_TRUE(c.ok()) << c.error().message;
  }
  auto lab = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/lab-crane.yaml");
  EXPECT_EQ(lab->crane.id, "lab-crane");
  EXPECT_EQ(lab->simulator.crane.trolley_mass_kg, 7.0);
  EXPECT_EQ(lab->simulator.crane.payload_mass_kg, 1.025);
  EXPECT_EQ(lab->simulator.crane.friction_static_n, 4.4);
  EXPECT_EQ(lab->simulator.crane.friction_epsilon_mps, 0.01);
  EXPECT_EQ(lab->simulator.crane.friction_kr_ns2pm2, -0.5);
  EXPECT_EQ(lab->controller.gains.kp_npm, 700.0);
  EXPECT_EQ(lab->controller.gains.kd_nspm, 200.0);
  EXPECT_EQ(lab->crane.limits.trolley_speed_max_mps, 0.3);
  EXPECT_EQ(lab->planner.alpha, 5.0);
  EXPECT_EQ(lab->planner.pso.swarm_size, 20);
  EXPECT_EQ(lab->planner.method, plan::PlannerMethod::kBoundary);
}

TEST(Config, PlannerMethodIsBoundaryOrPso) {
  EXPECT_EQ(parse_plant_config("", "empty.yaml")->planner.method, plan::PlannerMethod::kBoundary);
  auto c = parse_plant_config("planner:\n  method: pso\n", "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->planner.method, plan::PlannerMethod::kPso);
  EXPECT_EQ(parse_plant_config("planner:\n  method: boundary\n", "plant.yaml")->planner.method,
            plan::PlannerMethod::kBoundary);
  EXPECT_EQ(error_of("planner:\n  method: fast\n"),
            "plant.yaml:2: planner.method: must be one of boundary, pso, got 'fast'");
}

TEST(Config, EmptyFileGivesTheDefaults) {
  auto c = parse_plant_config("", "empty.yaml");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->controller.gains.kp_npm, 700.0);
  EXPECT_TRUE(std::isinf(c->crane.limits.rail_max_m));
}

TEST(Config, UnknownKeyIsNamedWithItsLine) {
  EXPECT_EQ(error_of("crane:\n  id: a\n  rail_maxx_m: 3\n"), "plant.yaml:3: crane.rail_maxx_m: unknown key");
  EXPECT_EQ(error_of("plants: {}\n"), "plant.yaml:1: plants: unknown key");
  EXPECT_EQ(error_of("planner:\n  pso:\n    swarm: 3\n"), "plant.yaml:3: planner.pso.swarm: unknown key");
}

TEST(Config, WrongTypesAreNamed) {
  EXPECT_EQ(error_of("controller:\n  kp_npm: lots\n"),
            "plant.yaml:2: controller.kp_npm: expected a number, got 'lots'");
  EXPECT_EQ(error_of("controller:\n  mode: pid\n"),
            "plant.yaml:2: controller.mode: must be one of pd, pd-ff, pd-ff-swing, got 'pid'");
  EXPECT_EQ(error_of("planner:\n  pso:\n    swarm_size: 2.5\n"),
            "plant.yaml:3: planner.pso.swarm_size: expected an integer, got '2.5'");
  EXPECT_EQ(error_of("crane: 5\n"), "plant.yaml:1: crane: must be a mapping of keys to values");
  EXPECT_EQ(error_of("simulator:\n  step_s: [1, 2]\n"),
            "plant.yaml:2: simulator.step_s: expected a number, got '<not a scalar>'");
  EXPECT_EQ(error_of("crane:\n  id:\n"), "plant.yaml:2: crane.id: has no value");
}

TEST(Config, OutOfRangeValuesAreNamed) {
  EXPECT_EQ(error_of("simulator:\n  trolley_mass_kg: -7\n"),
            "plant.yaml:2: simulator.trolley_mass_kg: must be > 0, got -7");
  EXPECT_EQ(error_of("simulator:\n  gravity_mps2: .nan\n"),
            "plant.yaml:2: simulator.gravity_mps2: must be a finite number, got nan");
  EXPECT_EQ(error_of("crane:\n  swing_limit_rad: 2\n"),
            "plant.yaml:2: crane.swing_limit_rad: must be ≤ 1.57079533, got 2");
  EXPECT_EQ(error_of("dds:\n  domain_id: 300\n"), "plant.yaml:2: dds.domain_id: must be in [0, 232], got 300");
}

TEST(Config, CrossFieldChecksNameTheSecondKey) {
  EXPECT_EQ(error_of("crane:\n  rail_min_m: 2\n  rail_max_m: 1\n"),
            "plant.yaml:3: crane.rail_max_m: must be greater than rail_min_m (2), got 1");
  EXPECT_EQ(error_of("crane:\n  rail_min_m: 0\n  rail_max_m: 1\n  park_position_m: 3\n"),
            "plant.yaml:4: crane.park_position_m: must lie on the rail [0, 1], got 3");
  EXPECT_EQ(error_of("planner:\n  tf1_min_s: 2\n  tf1_max_s: 1\n"),
            "plant.yaml:3: planner.tf1_max_s: must be greater than tf1_min_s (2), got 1");
}

// The stop and bound settings of interface version 3, and a plant the DDS contract can carry.
TEST(Config, StopSettingsAndBusBounds) {
  auto c = parse_plant_config("crane:\n  emergency_decel_mps2: 2.5\n  end_stop_overtravel_m: 0.05\n"
                              "dispatcher:\n  max_move_s: 60\nplanner:\n  alpha_max: 50\n  alpha: 10\n",
                              "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->crane.emergency_decel_mps2, 2.5);
  EXPECT_EQ(c->crane.end_stop_overtravel_m, 0.05);
  EXPECT_EQ(c->dispatcher.max_move_s, 60.0);
  EXPECT_EQ(c->planner.alpha_max, 50.0);
  EXPECT_EQ(controller_core_settings(*c).emergency_decel_mps2, 2.5);
  EXPECT_EQ(error_of("crane:\n  emergency_decel_mps2: 0\n"),
            "plant.yaml:2: crane.emergency_decel_mps2: must be > 0, got 0");
  EXPECT_EQ(error_of("planner:\n  alpha_max: 10\n  alpha: 20\n"),
            "plant.yaml:3: planner.alpha: must not exceed planner.alpha_max (10), got 20");
  EXPECT_EQ(error_of("crane:\n  rail_max_m: 20000\n"), "plant.yaml:2: crane.rail_max_m: must be ≤ 10000, got 20000");
  EXPECT_NE(error_of("crane:\n  id: \"a\\tb\"\n").find("crane.id: must be at most 63 bytes"), std::string::npos);
}

TEST(Config, SeveralCranes) {
  auto c = parse_plant_config(
      "cranes:\n  - id: a\n    rail_max_m: 5\n  - id: b\n    rail_max_m: 7\n  - id: c\n", "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_EQ(c->cranes.size(), 3u);
  EXPECT_EQ(c->crane.id, "a");
  ASSERT_NE(c->find_crane("b"), nullptr);
  EXPECT_EQ(c->find_crane("b")->limits.rail_max_m, 7.0);
  EXPECT_EQ(c->find_crane("c")->limits.trolley_speed_max_mps, 0.3);  // per-crane defaults
  EXPECT_EQ(c->find_crane("zz"), nullptr);
  auto b = select_crane(c.value(), "b");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->crane.id, "b");
  EXPECT_EQ(select_crane(c.value(), "zz").error().code, "unknown_crane");

  EXPECT_EQ(error_of("cranes:\n  - id: a\n  - id: a\n"), "plant.yaml:3: cranes[1].id: crane id 'a' is used twice");
  EXPECT_EQ(error_of("crane:\n  id: a\ncranes:\n  - id: b\n"),
            "plant.yaml:3: cranes: give either crane (one) or cranes (a list), not both");
  EXPECT_EQ(error_of("cranes: []\n"), "plant.yaml:1: cranes: must be a non-empty list");
  EXPECT_EQ(error_of("cranes:\n  - id: a\n    speed: 3\n"), "plant.yaml:3: cranes[0].speed: unknown key");
}

TEST(Config, OneProcessHostsTheCranesItIsGiven) {
  auto c = parse_plant_config("cranes:\n  - id: a\n    rail_max_m: 5\n  - id: b\n    rail_max_m: 7\n  - id: c\n",
                              "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_EQ(c->hosted.size(), 1u);  // by default the first crane only, as before
  EXPECT_EQ(c->hosted[0].id, "a");
  auto all = select_cranes(c.value(), "all");
  ASSERT_TRUE(all.ok()) << all.error().message;
  ASSERT_EQ(all->hosted.size(), 3u);
  EXPECT_EQ(all->hosted[2].id, "c");
  auto some = select_cranes(c.value(), "c,b");
  ASSERT_TRUE(some.ok()) << some.error().message;
  ASSERT_EQ(some->hosted.size(), 2u);
  EXPECT_EQ(some->crane.id, "c");
  EXPECT_EQ(some->hosted[1].limits.rail_max_m, 7.0);
  EXPECT_EQ(select_crane(c.value(), "b")->hosted.size(), 1u);
  EXPECT_EQ(select_cranes(c.value(), "a,zz").error().code, "unknown_crane");
  EXPECT_EQ(select_cranes(c.value(), "a,,b").error().code, "bad_crane_list");
  EXPECT_EQ(select_cranes(c.value(), "").error().code, "bad_crane_list");
  EXPECT_EQ(select_cranes(c.value(), "b,b").error().message, "'b,b': crane 'b' given twice");
}

TEST(Config, MonitorRateAndPlannerWorkers) {
  auto c = parse_plant_config("simulator:\n  telemetry_rate_hz: 500\n  monitor_rate_hz: 40\nplanner:\n  workers: 3\n",
                              "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->simulator.monitor_every(), 13);  // 500 / 40 = 12.5, rounded
  EXPECT_EQ(c->planner.workers, 3);
  EXPECT_EQ(default_config().simulator.monitor_every(), 10);  // 500 Hz to 50 Hz
  EXPECT_EQ(error_of("simulator:\n  telemetry_rate_hz: 100\n  monitor_rate_hz: 200\n"),
            "plant.yaml:3: simulator.monitor_rate_hz: must not exceed telemetry_rate_hz (100), got 200");
  EXPECT_NE(error_of("planner:\n  workers: -1\n").find("planner.workers"), std::string::npos);
}

TEST(Config, DdsSecuritySettings) {
  auto c = parse_plant_config("dds:\n  security: on\n  security_dir: certs\n", "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->dds.security, "on");
  EXPECT_EQ(c->dds.security_dir, "certs");
  EXPECT_EQ(default_config().dds.security, "auto");
  EXPECT_EQ(error_of("dds:\n  security: on\n"),
            "plant.yaml:2: dds.security: 'on' needs dds.security_dir (the directory "
            "deploy/security/make-plant-certs.sh filled)");
  EXPECT_EQ(error_of("dds:\n  security: maybe\n"),
            "plant.yaml:2: dds.security: must be one of auto, on, off, got 'maybe'");
}

TEST(Config, DispatcherAndSupervisionSettings) {
  auto c = parse_plant_config(
      "dispatcher:\n  queue_limit: 50\n  component_timeout_s: 0.5\ncontroller:\n  on_supervision_loss: stop\n",
      "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->dispatcher.queue_limit, 50);
  EXPECT_EQ(c->dispatcher.component_timeout_s, 0.5);
  EXPECT_EQ(c->controller.on_supervision_loss, SupervisionLossPolicy::kSwingFreeStop);
  EXPECT_EQ(error_of("controller:\n  on_supervision_loss: panic\n"),
            "plant.yaml:2: controller.on_supervision_loss: must be one of finish, stop, got 'panic'");
  EXPECT_EQ(error_of("dispatcher:\n  queue_limit: 0\n"),
            "plant.yaml:2: dispatcher.queue_limit: must be in [1, 1000000], got 0");
}

TEST(Config, JobStoreIsOnByDefaultAndOffOnlyWhenSaidSo) {
  auto c = parse_plant_config("", "plants/bay.yaml");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->dispatcher.job_store, "bay.jobs.sqlite") << "the default: next to the plant file";
  EXPECT_EQ(c->dispatcher.retention_days, 90.0);
  c = parse_plant_config("dispatcher:\n  job_store: /var/lib/crane/jobs.sqlite\n  retention_days: 30\n", "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->dispatcher.job_store, "/var/lib/crane/jobs.sqlite");
  EXPECT_EQ(c->dispatcher.retention_days, 30.0);
  c = parse_plant_config("dispatcher:\n  job_store: none\n", "plant.yaml");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->dispatcher.job_store, "") << "none: no store";
  EXPECT_EQ(error_of("dispatcher:\n  journal_file: j.log\n"),
            "plant.yaml:2: dispatcher.journal_file: replaced by dispatcher.job_store (an SQLite file; see the "
            "README, \"Operating it\")");
  EXPECT_EQ(error_of("dispatcher:\n  retention_days: 0\n"),
            "plant.yaml:2: dispatcher.retention_days: must be > 0, got 0");
  // load_plant_config resolves it against the file's directory.
  const auto shipped = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/lab-crane.yaml");
  ASSERT_TRUE(shipped.ok()) << shipped.error().message;
  EXPECT_EQ(shipped->dispatcher.job_store, std::string(CRANE_CONFIG_DIR) + "/lab-crane.jobs.sqlite");
}

TEST(Config, SyntaxErrorsAndMissingFilesAreReported) {
  const std::string e = error_of("crane:\n  id: [unclosed\n");
  EXPECT_EQ(e.rfind("plant.yaml:", 0), 0u) << e;
  auto missing = load_plant_config("/nonexistent/plant.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message, "/nonexistent/plant.yaml:0: cannot open file");
}

// The bridge (crane.bridge) and its simulator/model overrides.

TEST(Config, TheLabCraneWithABridgeLoadsWithItsValues) {
  auto c = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/lab-crane-3d.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->crane.id, "lab-crane-3d");
  EXPECT_EQ(c->dispatcher.job_store, std::string(CRANE_CONFIG_DIR) + "/lab-crane-3d.jobs.sqlite");
  EXPECT_EQ(c->dds.domain_id, 42);
  // The lab crane's trolley and hoist.
  EXPECT_EQ(c->crane.limits.rail_min_m, 0.0);
  EXPECT_EQ(c->crane.limits.rail_max_m, 1.0);
  EXPECT_EQ(c->crane.limits.trolley_speed_max_mps, 0.3);
  EXPECT_EQ(c->crane.limits.cable_min_m, 0.2);
  EXPECT_EQ(c->crane.limits.cable_max_m, 0.8);
  EXPECT_EQ(c->crane.limits.swing_limit_rad, 0.2);
  // Today's lab crane in all else.
  auto lab = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/lab-crane.yaml");
  ASSERT_TRUE(lab.ok()) << lab.error().message;
  EXPECT_EQ(c->crane.limits.hoist_speed_max_mps, lab->crane.limits.hoist_speed_max_mps);
  EXPECT_EQ(c->crane.payload_max_kg, lab->crane.payload_max_kg);
  EXPECT_EQ(c->simulator.crane.trolley_mass_kg, lab->simulator.crane.trolley_mass_kg);
  EXPECT_EQ(c->simulator.crane.payload_mass_kg, lab->simulator.crane.payload_mass_kg);
  EXPECT_EQ(c->simulator.step_s, lab->simulator.step_s);
  EXPECT_EQ(c->model.friction_static_n, lab->model.friction_static_n);
  EXPECT_EQ(c->controller.gains.kp_npm, lab->controller.gains.kp_npm);
  EXPECT_EQ(c->controller.mode, lab->controller.mode);
  EXPECT_EQ(c->planner.alpha, lab->planner.alpha);
  EXPECT_EQ(c->dds.profile_file, lab->dds.profile_file);
  ASSERT_TRUE(c->crane.bridge);
  const BridgeConfig& b = *c->crane.bridge;
  EXPECT_EQ(b.runway.runway_min_m, 0.0);
  EXPECT_EQ(b.runway.runway_max_m, 1.5);
  EXPECT_EQ(b.runway.bridge_speed_max_mps, 0.2);
  EXPECT_EQ(b.park_position_m, 0.0);
  EXPECT_EQ(b.emergency_decel_mps2, 1.0);
  EXPECT_EQ(b.end_stop_overtravel_m, 0.02);
  for (const sim::BridgeParams& p : {b.simulator, b.model}) {
    EXPECT_EQ(p.mass_kg, 20.0);
    EXPECT_EQ(p.friction_static_n, c->simulator.crane.friction_static_n);  // the trolley's law
    EXPECT_EQ(p.friction_epsilon_mps, c->simulator.crane.friction_epsilon_mps);
    EXPECT_EQ(p.friction_kr_ns2pm2, c->simulator.crane.friction_kr_ns2pm2);
  }
  // The controller core carries the bridge axis.
  const control::ControllerCoreSettings core = controller_core_settings(*c);
  ASSERT_TRUE(core.bridge);
  EXPECT_EQ(core.bridge->runway.runway_max_m, 1.5);
  EXPECT_EQ(core.bridge->runway.bridge_speed_max_mps, 0.2);
  EXPECT_EQ(core.bridge->model.mass_kg, 20.0);
  EXPECT_EQ(core.bridge->emergency_decel_mps2, 1.0);
}

TEST(Config, TheIndustrialCraneHasABridgeAndTheLabCraneNone) {
  auto lab = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/lab-crane.yaml");
  ASSERT_TRUE(lab.ok()) << lab.error().message;
  EXPECT_FALSE(lab->crane.bridge);
  EXPECT_FALSE(controller_core_settings(*lab).bridge);
  EXPECT_FALSE(true_bridge(lab->crane, ModelError{}));
  EXPECT_FALSE(default_config().crane.bridge);
  auto industrial = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/industrial-10m.yaml");
  ASSERT_TRUE(industrial.ok()) << industrial.error().message;
  ASSERT_TRUE(industrial->crane.bridge);
  const BridgeConfig& b = *industrial->crane.bridge;
  EXPECT_EQ(b.runway.runway_min_m, 0.0);
  EXPECT_EQ(b.runway.runway_max_m, 40.0);
  EXPECT_EQ(b.runway.bridge_speed_max_mps, 1.0);
  EXPECT_GT(b.simulator.mass_kg, 3.0 * industrial->simulator.crane.trolley_mass_kg);
  EXPECT_EQ(b.emergency_decel_mps2, industrial->crane.emergency_decel_mps2);
}

TEST(Config, ABridgeNeedsItsRunwayAndTakesTheDefaultsOtherwise) {
  auto c = parse_plant_config("crane:\n  bridge:\n    runway_min_m: -2\n    runway_max_m: 3\n    speed_max_mps: 0.5\n",
                              "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_TRUE(c->crane.bridge);
  const BridgeConfig& b = *c->crane.bridge;
  EXPECT_EQ(b.runway.runway_min_m, -2.0);
  EXPECT_EQ(b.runway.bridge_speed_max_mps, 0.5);
  EXPECT_EQ(b.park_position_m, 0.0);
  EXPECT_EQ(b.end_stop_overtravel_m, 0.02);
  EXPECT_EQ(b.emergency_decel_mps2, 1.0);
  EXPECT_EQ(b.simulator.mass_kg, sim::BridgeParams{}.mass_kg);
  EXPECT_EQ(b.model.friction_static_n, sim::BridgeParams{}.friction_static_n);
  // Left out, the park position is 0 moved onto the runway.
  c = parse_plant_config("crane:\n  bridge:\n    runway_min_m: 5\n    runway_max_m: 9\n    speed_max_mps: 0.5\n",
                         "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->crane.bridge->park_position_m, 5.0);

  const std::string missing =
      ": missing: a bridge has no default runway (give runway_min_m, runway_max_m and speed_max_mps)";
  EXPECT_EQ(error_of("crane:\n  id: a\n  bridge:\n    runway_max_m: 3\n    speed_max_mps: 0.5\n"),
            "plant.yaml:3: crane.bridge.runway_min_m" + missing);
  EXPECT_EQ(error_of("crane:\n  bridge:\n    runway_min_m: 0\n    runway_max_m: 3\n"),
            "plant.yaml:2: crane.bridge.speed_max_mps" + missing);
  EXPECT_EQ(error_of("cranes:\n  - id: a\n  - id: b\n    bridge: {runway_min_m: 0, speed_max_mps: 1}\n"),
            "plant.yaml:4: cranes[1].bridge.runway_max_m" + missing);
}

TEST(Config, BadBridgeKeysAreNamedWithTheirLine) {
  const std::string runway = "crane:\n  bridge:\n    runway_min_m: 0\n    runway_max_m: 3\n    speed_max_mps: 0.5\n";
  EXPECT_EQ(error_of(runway + "    mass: 20\n"), "plant.yaml:6: crane.bridge.mass: unknown key");
  EXPECT_EQ(error_of(runway + "    mass_kg: -1\n"), "plant.yaml:6: crane.bridge.mass_kg: must be > 0, got -1");
  EXPECT_EQ(error_of(runway + "    friction_epsilon_mps: 0\n"),
            "plant.yaml:6: crane.bridge.friction_epsilon_mps: must be > 0, got 0");
  EXPECT_EQ(error_of(runway + "    friction_static_n: lots\n"),
            "plant.yaml:6: crane.bridge.friction_static_n: expected a number, got 'lots'");
  EXPECT_EQ(error_of(runway + "    park_position_m: 4\n"),
            "plant.yaml:6: crane.bridge.park_position_m: must lie on the runway [0, 3], got 4");
  EXPECT_EQ(error_of(runway + "    emergency_decel_mps2: 0\n"),
            "plant.yaml:6: crane.bridge.emergency_decel_mps2: must be > 0, got 0");
  EXPECT_EQ(error_of(runway + "    end_stop_overtravel_m: 0\n"),
            "plant.yaml:6: crane.bridge.end_stop_overtravel_m: must be > 0, got 0");
  EXPECT_EQ(error_of("crane:\n  bridge:\n    runway_min_m: 3\n    runway_max_m: 1\n    speed_max_mps: 0.5\n"),
            "plant.yaml:4: crane.bridge.runway_max_m: must be greater than runway_min_m (3), got 1");
  EXPECT_EQ(error_of("crane:\n  bridge:\n    runway_min_m: 0\n    runway_max_m: 20000\n    speed_max_mps: 0.5\n"),
            "plant.yaml:4: crane.bridge.runway_max_m: must be ≤ 10000, got 20000");
  EXPECT_EQ(error_of("crane:\n  bridge:\n    runway_min_m: 0\n    runway_max_m: 3\n    speed_max_mps: .nan\n"),
            "plant.yaml:5: crane.bridge.speed_max_mps: must be a finite number, got nan");
  EXPECT_EQ(error_of("crane:\n  bridge: 5\n"), "plant.yaml:2: crane.bridge: must be a mapping of keys to values");
  EXPECT_EQ(error_of("crane:\n  bridge:\n"), "plant.yaml:2: crane.bridge: has no value");
}

TEST(Config, SimulatorAndModelOverrideTheBridge) {
  const std::string plant =
      "crane:\n  bridge:\n    runway_min_m: 0\n    runway_max_m: 3\n    speed_max_mps: 0.5\n"
      "    mass_kg: 30\n    friction_static_n: 5\n";
  // Neither overrides: the truth and the belief are the bridge's own values.
  auto c = parse_plant_config(plant, "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->crane.bridge->simulator.mass_kg, 30.0);
  EXPECT_EQ(c->crane.bridge->model.mass_kg, 30.0);
  EXPECT_EQ(c->crane.bridge->model.friction_static_n, 5.0);
  // simulator: is the truth, and the model believes it unless model: says otherwise.
  c = parse_plant_config(plant + "simulator:\n  bridge_mass_kg: 33\n  bridge_friction_kr_ns2pm2: -0.7\n"
                                 "model:\n  bridge_friction_static_n: 6\n  bridge_friction_epsilon_mps: 0.02\n",
                         "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  const BridgeConfig& b = *c->crane.bridge;
  EXPECT_EQ(b.simulator.mass_kg, 33.0);
  EXPECT_EQ(b.simulator.friction_static_n, 5.0);
  EXPECT_EQ(b.simulator.friction_epsilon_mps, 0.01);
  EXPECT_EQ(b.simulator.friction_kr_ns2pm2, -0.7);
  EXPECT_EQ(b.model.mass_kg, 33.0);
  EXPECT_EQ(b.model.friction_static_n, 6.0);
  EXPECT_EQ(b.model.friction_epsilon_mps, 0.02);
  EXPECT_EQ(b.model.friction_kr_ns2pm2, -0.7);
  EXPECT_EQ(controller_core_settings(*c).bridge->model.friction_static_n, 6.0) << "the controller's belief";
  EXPECT_EQ(controller_core_settings(*c).bridge->runway.runway_max_m, 3.0);
  EXPECT_FALSE(controller_core_settings(default_config()).bridge) << "a one-axis crane: none";
  c = parse_plant_config(plant + "model:\n  bridge_mass_kg: 25\n", "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->crane.bridge->simulator.mass_kg, 30.0);
  EXPECT_EQ(c->crane.bridge->model.mass_kg, 25.0);
  // Every bridge of a plant, in a cranes: list too; a crane without one keeps none.
  c = parse_plant_config(
      "cranes:\n  - id: a\n  - id: b\n    bridge: {runway_min_m: 0, runway_max_m: 3, speed_max_mps: 0.5}\n"
      "simulator:\n  bridge_mass_kg: 40\n",
      "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_FALSE(c->find_crane("a")->bridge);
  EXPECT_EQ(c->find_crane("b")->bridge->simulator.mass_kg, 40.0);
  EXPECT_EQ(select_crane(*c, "b")->crane.bridge->model.mass_kg, 40.0);

  EXPECT_EQ(error_of(plant + "model:\n  bridge_mass_kg: 0\n"), "plant.yaml:9: model.bridge_mass_kg: must be > 0, got 0");
  EXPECT_EQ(error_of(plant + "simulator:\n  bridge_mas_kg: 3\n"), "plant.yaml:9: simulator.bridge_mas_kg: unknown key");
  // What moves along the runway carries the trolley (7 kg here): the error stands where the mass was set.
  const std::string light = "crane:\n  bridge:\n    runway_min_m: 0\n    runway_max_m: 3\n    speed_max_mps: 0.5\n"
                            "    mass_kg: 5\n";
  const std::string why = "): what moves along the runway is the bridge and the trolley, got ";
  EXPECT_EQ(error_of(light), "plant.yaml:6: crane.bridge.mass_kg: must be at least simulator.trolley_mass_kg (7" +
                                 why + "5");
  EXPECT_EQ(error_of(plant + "simulator:\n  bridge_mass_kg: 6\n"),
            "plant.yaml:9: simulator.bridge_mass_kg: must be at least simulator.trolley_mass_kg (7" + why + "6");
  EXPECT_EQ(error_of(plant + "model:\n  bridge_mass_kg: 6\n"),
            "plant.yaml:9: model.bridge_mass_kg: must be at least model.trolley_mass_kg (7" + why + "6");
  EXPECT_EQ(error_of(plant + "model:\n  trolley_mass_kg: 35\n"),
            "plant.yaml:6: crane.bridge.mass_kg: must be at least model.trolley_mass_kg (35" + why + "30");
  EXPECT_EQ(error_of(light + "simulator:\n  trolley_mass_kg: 4\n"), "ok");
  // A plant with no bridge has no bridge to override.
  EXPECT_EQ(error_of("crane:\n  id: a\nsimulator:\n  step_s: 0.001\n  bridge_mass_kg: 30\n"),
            "plant.yaml:5: simulator.bridge_mass_kg: no crane of this plant has a bridge (crane.bridge)");
  EXPECT_EQ(error_of("model:\n  bridge_friction_kr_ns2pm2: 1\n"),
            "plant.yaml:2: model.bridge_friction_kr_ns2pm2: no crane of this plant has a bridge (crane.bridge)");
}

TEST(Config, TheTrueBridgeUnderAModelError) {
  auto c = parse_plant_config(
      "crane:\n  bridge:\n    runway_min_m: 0\n    runway_max_m: 3\n    speed_max_mps: 0.5\n    mass_kg: 30\n"
      "simulator:\n  bridge_friction_static_n: 5\n  bridge_friction_kr_ns2pm2: -1\n"
      "model:\n  bridge_friction_static_n: 4\n  bridge_friction_kr_ns2pm2: -0.8\n  bridge_friction_epsilon_mps: 0.02\n",
      "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  auto same = true_bridge(c->crane, ModelError{});
  ASSERT_TRUE(same);
  EXPECT_EQ(same->friction_static_n, 5.0) << "no scale: the simulator's bridge";
  EXPECT_EQ(same->friction_kr_ns2pm2, -1.0);
  ModelError error;
  error.friction_scale = 1.5;
  error.payload_scale = 2.0;
  auto rough = true_bridge(c->crane, error);
  ASSERT_TRUE(rough);
  EXPECT_DOUBLE_EQ(rough->friction_static_n, 6.0) << "the model's × 1.5";
  EXPECT_DOUBLE_EQ(rough->friction_kr_ns2pm2, -1.2);
  EXPECT_EQ(rough->friction_epsilon_mps, 0.02);
  EXPECT_EQ(rough->mass_kg, 30.0);
}

// The floor (clearance, locations, blocked regions), the crane's heights and hook, and orders.

// A one-axis crane over a floor: rail [0, 1], cable [0.2, 0.8], hoist 1.2 m (lines 1 to 7).
const std::string kFloorCrane =
    "crane:\n  id: a\n  rail_min_m: 0\n  rail_max_m: 1\n  cable_min_m: 0.2\n  cable_max_m: 0.8\n"
    "  hoist_height_m: 1.2\n";

TEST(Config, ThePlantFileWithoutAFloorTakesTheDefaults) {
  auto c = parse_plant_config("", "empty.yaml");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->floor.clearance_m, 0.05);
  EXPECT_TRUE(c->floor.locations.empty());
  EXPECT_TRUE(c->floor.regions.empty());
  EXPECT_EQ(c->floor.find("bay-a"), nullptr);
  EXPECT_TRUE(std::isinf(c->crane.hoist_height_m)) << "no floor: nothing below to clear";
  EXPECT_EQ(c->crane.load_height_m, 0.0);
  EXPECT_EQ(c->crane.hook.mass_kg, 0.1);
  EXPECT_EQ(c->crane.hook.pendulum_offset_m, 0.0);
  EXPECT_EQ(c->crane.hook.height_m, 0.05);
  EXPECT_EQ(c->orders.load_handling, LoadHandling::kConfirm);
  EXPECT_EQ(c->orders.dwell_s, 1.0);
  EXPECT_EQ(c->orders.confirm_timeout_s, 600.0);
  EXPECT_TRUE(c->route.blend_corners);
  EXPECT_EQ(c->route.max_legs, plan::RouteSettings{}.max_legs);
  EXPECT_TRUE(PlantConfig{}.route.blend_corners);
  const plan::Floor floor = floor_of(*c, c->crane);
  EXPECT_TRUE(floor.empty());
  EXPECT_TRUE(std::isinf(floor.hoist_height_m));
  // The shipped plants without a floor load as before.
  for (const char* name : {"lab-crane.yaml", "industrial-10m.yaml", "lab-crane-3d.yaml"}) {
    auto shipped = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/" + name);
    ASSERT_TRUE(shipped.ok()) << shipped.error().message;
    EXPECT_TRUE(shipped->floor.locations.empty()) << name;
    EXPECT_TRUE(std::isinf(shipped->crane.hoist_height_m)) << name;
  }
}

TEST(Config, TheLabHallHasLocationsARegionToLiftOverAndOneToGoRound) {
  auto c = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/lab-hall.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->crane.id, "lab-crane-3d");
  EXPECT_EQ(c->dds.domain_id, 42);
  EXPECT_EQ(c->dispatcher.job_store, std::string(CRANE_CONFIG_DIR) + "/lab-hall.jobs.sqlite");
  EXPECT_EQ(c->crane.hoist_height_m, 1.2);
  EXPECT_EQ(c->crane.load_height_m, 0.1);
  EXPECT_EQ(c->crane.hook.mass_kg, 0.1);
  EXPECT_EQ(c->crane.hook.height_m, 0.05);
  EXPECT_EQ(c->floor.clearance_m, 0.05);
  EXPECT_EQ(c->orders.load_handling, LoadHandling::kDwell);
  EXPECT_EQ(c->orders.dwell_s, 1.0);
  EXPECT_TRUE(c->route.blend_corners);
  // The crane is lab-crane-3d.yaml's.
  auto lab = load_plant_config(std::string(CRANE_CONFIG_DIR) + "/lab-crane-3d.yaml");
  ASSERT_TRUE(lab.ok()) << lab.error().message;
  EXPECT_EQ(c->crane.limits.rail_max_m, lab->crane.limits.rail_max_m);
  EXPECT_EQ(c->crane.limits.cable_min_m, lab->crane.limits.cable_min_m);
  ASSERT_TRUE(c->crane.bridge);
  EXPECT_EQ(c->crane.bridge->runway.runway_max_m, lab->crane.bridge->runway.runway_max_m);
  EXPECT_EQ(c->model.payload_mass_kg, lab->model.payload_mass_kg);

  ASSERT_GE(c->floor.locations.size(), 3u);
  for (const auto& l : c->floor.locations) {
    EXPECT_EQ(unreachable(l, c->crane), std::nullopt) << l.name;
    EXPECT_EQ(c->floor.find(l.name), &l);
  }
  const Location* bay_a = c->floor.find("bay-a");
  ASSERT_NE(bay_a, nullptr);
  EXPECT_EQ(bay_a->cable_m, 0.8);
  ASSERT_EQ(c->floor.regions.size(), 2u);
  const plan::Floor floor = floor_of(*c, c->crane);
  EXPECT_EQ(floor.hoist_height_m, 1.2);
  EXPECT_EQ(floor.clearance_m, 0.05);
  ASSERT_EQ(floor.regions.size(), 2u);
  // The highest a load's lowest point (and the empty hook's) can be lifted, less the clearance.
  const auto& limits = c->crane.limits;
  const double load_reach_m = 1.2 - limits.cable_min_m - c->crane.load_height_m - 0.05;
  const double hook_reach_m = 1.2 - limits.cable_min_m - c->crane.hook.height_m - 0.05;
  const plan::BlockedRegion& low = floor.regions[0];
  const plan::BlockedRegion& tall = floor.regions[1];
  EXPECT_EQ(low.name, "pallets");
  EXPECT_LT(low.top_m, load_reach_m) << "cleared by lifting";
  EXPECT_GT(bay_a->cable_m, 1.2 - c->crane.load_height_m - low.top_m - 0.05)
      << "a load picked at bay-a must lift to pass over the pallets";
  EXPECT_EQ(tall.name, "machine");
  EXPECT_GT(tall.top_m, load_reach_m) << "too tall for a load";
  EXPECT_GT(tall.top_m, hook_reach_m) << "too tall for the empty hook";
  EXPECT_GE(limits.rail_max_m - tall.x_max_m, 0.25) << "a way round within the rail";
  // The straight line from bay-a to bay-b passes over the machine.
  const Location* bay_b = c->floor.find("bay-b");
  ASSERT_NE(bay_b, nullptr);
  EXPECT_GE(bay_a->x_m, tall.x_min_m);
  EXPECT_LE(bay_a->x_m, tall.x_max_m);
  EXPECT_EQ(bay_a->x_m, bay_b->x_m);
  EXPECT_LT(bay_a->y_m, tall.y_min_m);
  EXPECT_GT(bay_b->y_m, tall.y_max_m);
}

TEST(Config, LocationsAndRegionsAreRead) {
  auto c = parse_plant_config(kFloorCrane +
                                  "clearance_m: 0.1\n"
                                  "locations:\n"
                                  "  - {name: bay-a, x_m: 0.2, cable_m: 0.5}\n"
                                  "  - name: bay-b\n    x_m: 0.9\n    y_m: 0\n    cable_m: 0.7\n"
                                  "blocked_regions:\n"
                                  "  - {name: press, x_m: [0.4, 0.6], y_m: [-1, 1], top_m: 0.3}\n"
                                  "  - {name: wall, x_m: [0.7, 0.8], top_m: 2}\n",
                              "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->floor.clearance_m, 0.1);
  ASSERT_EQ(c->floor.locations.size(), 2u);
  EXPECT_EQ(c->floor.locations[0].name, "bay-a");
  EXPECT_EQ(c->floor.locations[0].y_m, 0.0) << "y_m left out: 0";
  EXPECT_EQ(c->floor.locations[1].x_m, 0.9);
  EXPECT_EQ(c->floor.locations[1].cable_m, 0.7);
  ASSERT_EQ(c->floor.regions.size(), 2u);
  const plan::BlockedRegion& press = c->floor.regions[0];
  EXPECT_EQ(press.name, "press");
  EXPECT_EQ(press.x_min_m, 0.4);
  EXPECT_EQ(press.x_max_m, 0.6);
  EXPECT_EQ(press.y_min_m, -1.0);
  EXPECT_EQ(press.y_max_m, 1.0);
  EXPECT_EQ(press.top_m, 0.3);
  const plan::BlockedRegion& wall = c->floor.regions[1];
  EXPECT_EQ(wall.y_min_m, -kAcrossRunwayM) << "y_m left out: across the whole runway";
  EXPECT_EQ(wall.y_max_m, kAcrossRunwayM);
  EXPECT_EQ(c->crane.hoist_height_m, 1.2);
  const plan::Floor floor = floor_of(*c, c->crane);
  EXPECT_EQ(floor.clearance_m, 0.1);
  EXPECT_EQ(floor.regions.size(), 2u);
  EXPECT_FALSE(floor.empty());
}

TEST(Config, BadLocationsAreNamedWithTheirLine) {
  const std::string at = kFloorCrane + "locations:\n";  // entries from line 9
  EXPECT_EQ(error_of(kFloorCrane + "locations: []\n"), "plant.yaml:8: locations: must be a non-empty list");
  EXPECT_EQ(error_of(kFloorCrane + "locations: {a: 1}\n"),
            "plant.yaml:8: locations: must be a non-empty list");
  EXPECT_EQ(error_of(at + "  - {x_m: 0.2, cable_m: 0.5}\n"),
            "plant.yaml:9: locations[0].name: missing: every location has a name");
  EXPECT_EQ(error_of(at + "  - {name: \"\", x_m: 0.2, cable_m: 0.5}\n"),
            "plant.yaml:9: locations[0].name: must not be empty");
  EXPECT_EQ(
      error_of(at + "  - {name: \"a\\tb\", x_m: 0.2, cable_m: 0.5}\n"),
      "plant.yaml:9: locations[0].name: must be at most 63 bytes of UTF-8 without control characters, got "
      "'a\\x09b'");
  EXPECT_EQ(error_of(at + "  - {name: " + std::string(64, 'n') + ", x_m: 0.2, cable_m: 0.5}\n")
                .find("plant.yaml:9: locations[0].name: must be at most 63 bytes"),
            0u);
  EXPECT_EQ(error_of(at + "  - {name: a, x_m: 0.2, cable_m: 0.5}\n  - {name: a, x_m: 0.3, cable_m: 0.5}\n"),
            "plant.yaml:10: locations[1].name: location 'a' is named twice");
  EXPECT_EQ(error_of(at + "  - {name: a, cable_m: 0.5}\n"),
            "plant.yaml:9: locations[0].x_m: missing: a location has x_m and cable_m");
  EXPECT_EQ(error_of(at + "  - {name: a, x_m: 0.2}\n"),
            "plant.yaml:9: locations[0].cable_m: missing: a location has x_m and cable_m");
  EXPECT_EQ(error_of(at + "  - {name: a, x_m: 0.2, cable_m: 0}\n"),
            "plant.yaml:9: locations[0].cable_m: must be > 0, got 0");
  EXPECT_EQ(error_of(at + "  - {name: a, x_m: far, cable_m: 0.5}\n"),
            "plant.yaml:9: locations[0].x_m: expected a number, got 'far'");
  EXPECT_EQ(error_of(at + "  - {name: a, x_m: 0.2, cable_m: 0.5, z_m: 1}\n"),
            "plant.yaml:9: locations[0].z_m: unknown key");
  EXPECT_EQ(error_of(at + "  - bay-a\n"), "plant.yaml:9: locations[0]: must be a mapping of keys to values");
}

TEST(Config, BadRegionsAreNamedWithTheirLine) {
  const std::string at = kFloorCrane + "blocked_regions:\n";  // entries from line 9
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: [0.4, 0.6], y_m: [0, 1], top_m: 0.3}\n"), "ok");
  EXPECT_EQ(error_of(at + "  - {x_m: [0.4, 0.6], top_m: 0.3}\n"),
            "plant.yaml:9: blocked_regions[0].name: missing: every blocked region has a name");
  EXPECT_EQ(
      error_of(at + "  - {name: p, x_m: [0.4, 0.6], top_m: 0.3}\n  - {name: p, x_m: [0, 0.1], top_m: 1}\n"),
      "plant.yaml:10: blocked_regions[1].name: blocked region 'p' is named twice");
  EXPECT_EQ(error_of(at + "  - {name: p, top_m: 0.3}\n"),
            "plant.yaml:9: blocked_regions[0].x_m: missing: a blocked region has x_m and top_m");
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: [0.4, 0.6]}\n"),
            "plant.yaml:9: blocked_regions[0].top_m: missing: a blocked region has x_m and top_m");
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: 0.4, top_m: 0.3}\n"),
            "plant.yaml:9: blocked_regions[0].x_m: expected [min, max], two numbers");
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: [0.4, 0.5, 0.6], top_m: 0.3}\n"),
            "plant.yaml:9: blocked_regions[0].x_m: expected [min, max], two numbers");
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: [0.6, 0.4], top_m: 0.3}\n"),
            "plant.yaml:9: blocked_regions[0].x_m: min must be less than max, got [0.6, 0.4]");
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: [0.4, 0.6], y_m: [1, 1], top_m: 0.3}\n"),
            "plant.yaml:9: blocked_regions[0].y_m: min must be less than max, got [1, 1]");
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: [0.4, wide], top_m: 0.3}\n"),
            "plant.yaml:9: blocked_regions[0].x_m: expected a number, got 'wide'");
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: [0.4, .inf], top_m: 0.3}\n"),
            "plant.yaml:9: blocked_regions[0].x_m: must be finite numbers, got inf");
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: [0.4, 0.6], top_m: 0}\n"),
            "plant.yaml:9: blocked_regions[0].top_m: must be > 0, got 0");
  EXPECT_EQ(error_of(at + "  - {name: p, x_m: [0.4, 0.6], top_m: 0.3, height_m: 1}\n"),
            "plant.yaml:9: blocked_regions[0].height_m: unknown key");
  EXPECT_EQ(error_of("clearance_m: -0.01\n"), "plant.yaml:1: clearance_m: must be ≥ 0, got -0.01");
  EXPECT_EQ(error_of("clearance_m: 0\n"), "ok");
}

TEST(Config, TheHoistHeightIsNeededOverAFloorAndMustClearTheLongestCable) {
  const std::string crane = "crane:\n  id: a\n  cable_min_m: 0.2\n  cable_max_m: 0.8\n";
  EXPECT_EQ(
      error_of(crane + "locations:\n  - {name: a, x_m: 0, cable_m: 0.5}\n"),
      "plant.yaml:1: crane.hoist_height_m: missing: a plant with locations or blocked_regions needs the "
      "height of each crane's hoist above the floor");
  EXPECT_EQ(
      error_of(crane + "blocked_regions:\n  - {name: p, x_m: [0.4, 0.6], top_m: 0.3}\n"),
      "plant.yaml:1: crane.hoist_height_m: missing: a plant with locations or blocked_regions needs the "
      "height of each crane's hoist above the floor");
  EXPECT_EQ(
      error_of("cranes:\n  - id: a\n    hoist_height_m: 2\n  - id: b\n"
               "blocked_regions:\n  - {name: p, x_m: [0.4, 0.6], top_m: 0.3}\n"),
      "plant.yaml:4: cranes[1].hoist_height_m: missing: a plant with locations or blocked_regions needs the "
      "height of each crane's hoist above the floor");
  EXPECT_EQ(
      error_of(crane + "  hoist_height_m: 0.8\n"),
      "plant.yaml:5: crane.hoist_height_m: must be greater than cable_max_m (0.8): the longest cable would "
      "drive the hook into the floor, got 0.8");
  EXPECT_EQ(error_of(crane + "  hoist_height_m: -1\n"),
            "plant.yaml:5: crane.hoist_height_m: must be > 0, got -1");
  EXPECT_EQ(error_of("crane:\n  hoist_height_m: 3\n"), "ok") << "no cable limit: nothing to compare";
  auto c = parse_plant_config(crane + "  hoist_height_m: 5\n  load_height_m: 0.25\n", "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->crane.hoist_height_m, 5.0) << "a hoist height without a floor is kept";
  EXPECT_EQ(c->crane.load_height_m, 0.25);
  EXPECT_EQ(floor_of(*c, c->crane).hoist_height_m, 5.0);
  EXPECT_EQ(error_of(crane + "  load_height_m: -0.1\n"),
            "plant.yaml:5: crane.load_height_m: must be ≥ 0, got -0.1");
}

TEST(Config, TheHookIsReadPerCrane) {
  auto c = parse_plant_config(
      "cranes:\n  - id: a\n    hook: {mass_kg: 2, pendulum_offset_m: 0.1, height_m: 0.3}\n  - id: b\n",
      "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  const HookConfig& a = c->find_crane("a")->hook;
  EXPECT_EQ(a.mass_kg, 2.0);
  EXPECT_EQ(a.pendulum_offset_m, 0.1);
  EXPECT_EQ(a.height_m, 0.3);
  EXPECT_EQ(c->find_crane("b")->hook.mass_kg, 0.1) << "defaults";
  EXPECT_EQ(c->crane.hook.mass_kg, 2.0);
  EXPECT_EQ(error_of("crane:\n  hook:\n    mass_kg: 0\n"),
            "plant.yaml:3: crane.hook.mass_kg: must be > 0, got 0");
  EXPECT_EQ(error_of("crane:\n  hook:\n    pendulum_offset_m: -0.1\n"),
            "plant.yaml:3: crane.hook.pendulum_offset_m: must be ≥ 0, got -0.1");
  EXPECT_EQ(error_of("crane:\n  hook:\n    height_m: -1\n"),
            "plant.yaml:3: crane.hook.height_m: must be ≥ 0, got -1");
  EXPECT_EQ(error_of("crane:\n  hook:\n    weight_kg: 1\n"),
            "plant.yaml:3: crane.hook.weight_kg: unknown key");
  EXPECT_EQ(error_of("crane:\n  hook: 0.1\n"),
            "plant.yaml:2: crane.hook: must be a mapping of keys to values");
}

TEST(Config, OrdersWaitForAConfirmationOrADwell) {
  auto c = parse_plant_config("orders:\n  load_handling: dwell\n  dwell_s: 2.5\n  confirm_timeout_s: 30\n",
                              "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->orders.load_handling, LoadHandling::kDwell);
  EXPECT_EQ(c->orders.dwell_s, 2.5);
  EXPECT_EQ(c->orders.confirm_timeout_s, 30.0);
  EXPECT_STREQ(to_string(LoadHandling::kDwell), "dwell");
  EXPECT_STREQ(to_string(LoadHandling::kConfirm), "confirm");
  EXPECT_EQ(parse_plant_config("orders:\n  load_handling: confirm\n", "plant.yaml")->orders.load_handling,
            LoadHandling::kConfirm);
  EXPECT_EQ(error_of("orders:\n  load_handling: auto\n"),
            "plant.yaml:2: orders.load_handling: must be one of confirm, dwell, got 'auto'");
  EXPECT_EQ(error_of("orders:\n  dwell_s: 0\n"), "plant.yaml:2: orders.dwell_s: must be > 0, got 0");
  EXPECT_EQ(error_of("orders:\n  confirm_timeout_s: -5\n"),
            "plant.yaml:2: orders.confirm_timeout_s: must be > 0, got -5");
  EXPECT_EQ(error_of("orders:\n  attach_s: 1\n"), "plant.yaml:2: orders.attach_s: unknown key");
}

TEST(Config, BlendCornersIsAPlannerKey) {
  auto c = parse_plant_config("planner:\n  blend_corners: false\n", "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_FALSE(c->route.blend_corners);
  EXPECT_EQ(error_of("planner:\n  blend_corners: maybe\n"),
            "plant.yaml:2: planner.blend_corners: expected true or false, got 'maybe'");
}

TEST(Config, UnreachableSaysWhyACraneCannotServeALocation) {
  auto c = parse_plant_config(kFloorCrane, "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  const CraneConfig& trolley = c->crane;  // no bridge
  const auto at = [](double x, double y, double cable) { return Location{"l", x, y, cable}; };
  EXPECT_EQ(unreachable(at(0.5, 0, 0.5), trolley), std::nullopt);
  EXPECT_EQ(unreachable(at(0, 0, 0.2), trolley), std::nullopt) << "the ends are reachable";
  EXPECT_EQ(unreachable(at(1, 0, 0.8), trolley), std::nullopt);
  EXPECT_EQ(unreachable(at(2, 0, 0.5), trolley), "x 2 m is beyond the rail [0, 1] m");
  EXPECT_EQ(unreachable(at(-0.1, 0, 0.5), trolley), "x -0.1 m is beyond the rail [0, 1] m");
  EXPECT_EQ(unreachable(at(0.5, 0.5, 0.5), trolley), "y 0.5 m on a crane without a bridge");
  EXPECT_EQ(unreachable(at(0.5, 0, 0.1), trolley), "cable 0.1 m is shorter than the crane's shortest 0.2 m");
  EXPECT_EQ(unreachable(at(0.5, 0, 0.9), trolley), "cable 0.9 m is longer than the crane's longest 0.8 m");
  CraneConfig low = trolley;
  low.hoist_height_m = 0.82;  // the empty hook (0.05 m) reaches 0.03 m below the floor at 0.8 m
  EXPECT_EQ(unreachable(at(0.5, 0, 0.8), low),
            "cable 0.8 m lowers the empty hook 0.03 m below the floor (hoist 0.82 m, hook height 0.05 m)");
  CraneConfig bridged = trolley;
  bridged.bridge = BridgeConfig{};
  bridged.bridge->runway.runway_min_m = 0.0;
  bridged.bridge->runway.runway_max_m = 1.5;
  EXPECT_EQ(unreachable(at(0.5, 1.5, 0.5), bridged), std::nullopt);
  EXPECT_EQ(unreachable(at(0.5, 2, 0.5), bridged), "y 2 m is beyond the runway [0, 1.5] m");
}

TEST(Config, EveryLocationIsReachedBySomeCrane) {
  const std::string two =
      "cranes:\n  - id: a\n    rail_min_m: 0\n    rail_max_m: 1\n    hoist_height_m: 2\n"
      "  - id: b\n    rail_min_m: 5\n    rail_max_m: 6\n    park_position_m: 5.5\n    cable_min_m: 0.3\n"
      "    hoist_height_m: 2\nlocations:\n";  // entries from line 13
  auto c = parse_plant_config(
      two + "  - {name: left, x_m: 0.5, cable_m: 1}\n  - {name: right, x_m: 5.5, cable_m: 1}\n",
      "plant.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  const auto left = cranes_reaching(*c, *c->floor.find("left"));
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0]->id, "a");
  const auto right = cranes_reaching(*c, *c->floor.find("right"));
  ASSERT_EQ(right.size(), 1u);
  EXPECT_EQ(right[0]->id, "b");
  EXPECT_EQ(
      error_of(two + "  - {name: left, x_m: 0.5, cable_m: 1}\n  - {name: middle, x_m: 3, cable_m: 0.3}\n"),
      "plant.yaml:14: locations[1]: no crane reaches location 'middle' (a: x 3 m is beyond the rail [0, 1] "
      "m; "
      "b: x 3 m is beyond the rail [5, 6] m)");
  EXPECT_EQ(
      error_of(kFloorCrane + "locations:\n  - {name: up, x_m: 0.5, y_m: 1, cable_m: 0.5}\n"),
      "plant.yaml:9: locations[0]: no crane reaches location 'up' (a: y 1 m on a crane without a bridge)");
}

TEST(Config, ALocationWithinABlockedRegionIsRefused) {
  const std::string floor =
      kFloorCrane + "blocked_regions:\n  - {name: press, x_m: [0.4, 0.6], top_m: 0.3}\n";
  EXPECT_EQ(
      error_of(
          floor +
          "locations:\n  - {name: ok, x_m: 0.7, cable_m: 0.5}\n  - {name: on-it, x_m: 0.6, cable_m: 0.5}\n"),
      "plant.yaml:12: locations[1]: location 'on-it' (x 0.6 m, y 0 m) lies within blocked region 'press' (x "
      "[0.4, 0.6] m, y [-10000, 10000] m): a load would be set down on it");
  const std::string bridge =
      "crane:\n  hoist_height_m: 2\n  bridge: {runway_min_m: 0, runway_max_m: 2, speed_max_mps: 0.2}\n"
      "blocked_regions:\n  - {name: press, x_m: [0.4, 0.6], y_m: [1, 1.5], top_m: 0.3}\nlocations:\n";
  EXPECT_EQ(error_of(bridge + "  - {name: beside, x_m: 0.5, y_m: 0.5, cable_m: 0.5}\n"), "ok");
  EXPECT_EQ(
      error_of(bridge + "  - {name: on-it, x_m: 0.5, y_m: 1.2, cable_m: 0.5}\n"),
      "plant.yaml:7: locations[0]: location 'on-it' (x 0.5 m, y 1.2 m) lies within blocked region 'press' (x "
      "[0.4, 0.6] m, y [1, 1.5] m): a load would be set down on it");
}

}  // namespace
}  // namespace crane::config
