#pragma once
// The plant description every service and `cranectl` read: the crane's limits, the simulated
// crane's parameters, the controller, the planner and the DDS settings. One YAML file per plant
// (see configs/lab-crane.yaml for every key with its unit and default).
//
// Loading validates types, ranges and unknown keys. Errors read `file:line: key: reason`, with
// `key` the full dotted path (e.g. `configs/lab.yaml:12: controller.kp_npm: must be > 0, got -3`).

#include <string>

#include "crane/control/closed_loop.h"
#include "crane/control/pd_controller.h"
#include "crane/plan/planner.h"
#include "crane/plan/task.h"
#include "crane/sim/crane_dynamics.h"
#include "crane/util/expected.h"

namespace crane::config {

struct CraneConfig {
  std::string id = "crane-1";
  plan::CraneLimits limits;
  double park_position_m = 0.0;  ///< where the simulated trolley starts
  double park_cable_m = 0.4;     ///< cable length the simulated crane starts with
};

struct SimulatorConfig {
  sim::CraneParams crane;
  double step_s = 2.5e-4;             ///< integrator step
  double telemetry_rate_hz = 500.0;   ///< telemetry publication rate (services)
  double command_timeout_s = 0.1;     ///< brake when actuator commands stop for this long
};

struct ControllerConfig {
  control::PdGains gains;
  bool feedforward = false;
  double rate_hz = 1000.0;            ///< control loop rate
  double settle_s = 3.0;              ///< time held at the target after the planned end
};

struct DdsConfig {
  int domain_id = 0;                  ///< overridden by $CRANE_DOMAIN_ID when set
  std::string profile_file;           ///< Fast DDS XML profile, relative to the YAML file
};

struct PlantConfig {
  std::string source;                 ///< file the config came from ("<built-in>" for defaults)
  CraneConfig crane;
  SimulatorConfig simulator;
  ControllerConfig controller;
  plan::PlannerSettings planner;
  DdsConfig dds;
};

/// Built-in defaults: the lab crane of the paper's experiment, the paper's PD gains, the
/// default PSO settings, and no rail or cable limits.
PlantConfig default_config();

/// Loads and validates a plant file.
Expected<PlantConfig> load_plant_config(const std::string& path);

/// Same, from YAML text; `source_name` is used in error messages.
Expected<PlantConfig> parse_plant_config(const std::string& yaml_text,
                                         const std::string& source_name);

}  // namespace crane::config
