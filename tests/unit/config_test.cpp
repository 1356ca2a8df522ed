// Plant configuration: the shipped files load; every kind of bad input fails with
// `file:line: key: reason`.

#include <gtest/gtest.h>

#include "crane/config/plant_config.h"

namespace crane::config {
namespace {

std::string error_of(const std::string& yaml) {
  auto c = parse_plant_config(yaml, "plant.yaml");
  return c.ok() ? std::string("ok") : c.error().message;
}

TEST(Config, ShippedPlantFilesLoad) {
  for (const char* name : {"lab-crane.yaml", "industrial-10m.yaml", "lab-crane-3d.yaml"}) {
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

}  // namespace
}  // namespace crane::config
