#pragma once
// The plant description every service and `cranectl` read: the crane's limits, the simulated
// crane's parameters, the controller, the planner and the DDS settings, and the floor the cranes
// serve: its named locations, its blocked regions and how transport orders wait for the load to
// be attached and released. One YAML file per plant (see configs/lab-crane.yaml for every key
// with its unit and default, configs/lab-hall.yaml for a plant with a floor).
//
// Loading validates types, ranges and unknown keys. Errors read `file:line: key: reason`, with
// `key` the full dotted path (e.g. `configs/lab.yaml:12: controller.kp_npm: must be > 0, got -3`).

#include <optional>
#include <string>
#include <vector>

#include "crane/control/closed_loop.h"
#include "crane/control/controller_core.h"
#include "crane/control/pd_controller.h"
#include "crane/plan/floor.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/planner.h"
#include "crane/plan/route.h"
#include "crane/plan/task.h"
#include "crane/sim/crane_dynamics.h"
#include "crane/sim/crane_dynamics_3d.h"
#include "crane/util/expected.h"

namespace crane::config {

/// The bridge of a crane that has one (YAML `crane.bridge:`, also within a `cranes:` entry): it
/// travels along the runway (y) and carries the trolley (x) and the hoist. Keys: runway_min_m,
/// runway_max_m, speed_max_mps (required), mass_kg, friction_static_n, friction_epsilon_mps,
/// friction_kr_ns2pm2, park_position_m, emergency_decel_mps2, end_stop_overtravel_m;
/// configs/lab-crane-3d.yaml has each with its unit and default.
struct BridgeConfig {
  /// runway_min_m, runway_max_m: the bridge's travel range; speed_max_mps: its speed limit.
  plan::RunwayLimits runway;
  /// Where the simulated bridge starts (on the runway; left out: 0, or the runway end nearest 0).
  double park_position_m = 0.0;
  double emergency_decel_mps2 = 1.0;   ///< bridge deceleration of an emergency stop [m/s²]
  double end_stop_overtravel_m = 0.02; ///< runway limit switches this far beyond each end [m]
  /// What moves along y (bridge plus trolley, the payload apart) and the runway's friction law:
  /// the crane's truth (`bridge:` values, overridden by `simulator.bridge_*`) and what the
  /// controller and planner believe (those, overridden by `model.bridge_*`). The keys
  /// bridge_mass_kg, bridge_friction_static_n, bridge_friction_epsilon_mps and
  /// bridge_friction_kr_ns2pm2 of `simulator:` and `model:` apply to every bridge of the plant;
  /// on a plant without one they are an error. The mass carries the trolley: at least
  /// simulator.trolley_mass_kg in the truth, model.trolley_mass_kg in the belief.
  sim::BridgeParams simulator;
  sim::BridgeParams model;
};

/// The hook and its rigging, the pendulum a crane swings when it travels without a load
/// (YAML `crane.hook:`, also within a `cranes:` entry).
struct HookConfig {
  double mass_kg = 0.1;  ///< hook and rigging (hook.mass_kg, > 0) [kg]
  /// The pendulum without a load is cable + this (hook.pendulum_offset_m, ≥ 0) [m]; with the
  /// load the pendulum offset is the model's (model.pendulum_offset_m).
  double pendulum_offset_m = 0.0;
  /// From the cable's end to the empty hook's lowest point (hook.height_m, ≥ 0) [m]: the empty
  /// hook's "load height" over the floor (plan/floor.h).
  double height_m = 0.05;
};

struct CraneConfig {
  std::string id = "crane-1";
  plan::CraneLimits limits;
  double park_position_m = 0.0;  ///< where the simulated trolley starts
  double park_cable_m = 0.4;     ///< cable length the simulated crane starts with
  /// Trolley deceleration of an emergency stop [m/s²] (crane.emergency_decel_mps2): the
  /// controller brakes the trolley at this rate from whatever speed it has, the hoist held.
  double emergency_decel_mps2 = 1.0;
  /// Rail limit switches sit this far beyond each rail end [m] (crane.end_stop_overtravel_m):
  /// the simulated crane cuts the drive towards that end and brakes when the trolley reaches one.
  double end_stop_overtravel_m = 0.02;
  /// The crane's rated load [kg] (crane.payload_max_kg; default: no limit beyond the bus's 1e6):
  /// a job naming a heavier payload is rejected "overload".
  double payload_max_kg = 1e6;
  /// The bridge (crane.bridge); none: a one-axis crane (a trolley on one rail), as before.
  std::optional<BridgeConfig> bridge;
  /// Height of the hoist above the floor [m] (crane.hoist_height_m): the hook hangs this minus
  /// the cable above the floor. Required on a plant with locations or blocked regions, and then
  /// greater than cable_max_m (the longest cable must not drive the hook into the floor); left
  /// out on a plant without a floor: +inf (nothing below to clear).
  double hoist_height_m = plan::CraneLimits::kNone;
  /// From the hook to the load's lowest point [m] (crane.load_height_m, ≥ 0): the load a job
  /// carries when it names no height of its own.
  double load_height_m = 0.0;
  HookConfig hook;  ///< the hook alone (crane.hook)
};

/// A named place on the floor where a crane picks or sets down a load (YAML `locations:`).
struct Location {
  std::string name;      ///< unique, 1 to 63 bytes of UTF-8 without control characters
  double x_m = 0.0;      ///< along the rail (the trolley's x)
  double y_m = 0.0;      ///< along the runway (0 on a crane without a bridge; YAML default 0)
  double cable_m = 0.0;  ///< cable length to pick or set down there (> 0)
};

/// A blocked region without y_m spans this far either side of y = 0 [m]: across the whole runway
/// of any plant the bus can describe (a wall across the hall).
inline constexpr double kAcrossRunwayM = 1e4;

/// What stands on the floor of the plant and where loads are handled (top-level YAML keys).
struct FloorConfig {
  /// The load keeps at least this above every region it passes over [m] (clearance_m, ≥ 0).
  double clearance_m = 0.05;
  std::vector<Location> locations;           ///< locations:, names unique
  std::vector<plan::BlockedRegion> regions;  ///< blocked_regions:, names unique
  /// The location named `name`, or nullptr.
  const Location* find(const std::string& name) const;
};

/// How a transport order waits for the load to be attached at the pick and released at the drop.
enum class LoadHandling {
  kConfirm,  ///< "confirm": an attach or release confirmation on the bus (the MES, an operator)
  kDwell,    ///< "dwell": a simulated plant; the dispatcher confirms itself after dwell_s
};
/// "confirm" or "dwell".
const char* to_string(LoadHandling handling);

/// Transport orders (YAML `orders:`).
struct OrdersConfig {
  LoadHandling load_handling = LoadHandling::kConfirm;  ///< orders.load_handling
  double dwell_s = 1.0;  ///< orders.dwell_s (> 0): the wait of kDwell at the pick and at the drop
  /// orders.confirm_timeout_s (> 0): a confirmation that does not come within this fails the order.
  double confirm_timeout_s = 600.0;
};

struct SimulatorConfig {
  sim::CraneParams crane;
  double step_s = 2.5e-4;             ///< integrator step
  double telemetry_rate_hz = 500.0;   ///< telemetry publication rate (services)
  double command_timeout_s = 0.1;     ///< brake when actuator commands stop for this long
  /// Rate of the down-sampled telemetry stream for monitors (topic crane/telemetry_monitor, read
  /// by the dispatcher): every monitor_every()-th telemetry sample. At most telemetry_rate_hz.
  double monitor_rate_hz = 50.0;
  /// Every how many telemetry samples one goes to the monitor stream (1 or more).
  int monitor_every() const;
};

/// What the controller does with a running move when it loses its supervisor (the dispatcher).
enum class SupervisionLossPolicy {
  kFinishMove,  ///< "finish": complete the planned move, then hold
  kSwingFreeStop,  ///< "stop": cut the cruise short and decelerate along a swing-free ramp
};

struct ControllerConfig {
  control::PdGains gains;
  /// pd, pd-ff or pd-ff-swing (controller.mode; built-in default pd, both shipped plants use
  /// pd-ff-swing).
  control::ControlMode mode = control::ControlMode::kPd;
  /// Swing-feedback gains (controller.swing_damping_ratio, swing_return_radps,
  /// swing_max_accel_mps2); used in mode pd-ff-swing.
  control::SwingFeedback swing;
  double rate_hz = 1000.0;            ///< control loop rate
  double settle_s = 3.0;              ///< time held at the target after the planned end
  double telemetry_timeout_s = 0.1;   ///< stale telemetry: command zero force, report a fault
  double supervision_timeout_s = 1.0; ///< dispatcher silent this long: supervision is lost
  SupervisionLossPolicy on_supervision_loss = SupervisionLossPolicy::kFinishMove;
};

struct DispatcherConfig {
  /// The SQLite job store (relative to the YAML file). Key absent: "<plant file stem>.jobs.sqlite"
  /// next to the plant file; "none" (explicit): no store, kept here as "".
  std::string job_store;
  double retention_days = 90.0;       ///< final jobs older than this leave the store
  int queue_limit = 1000;             ///< queued jobs per crane before "queue full" rejections
  double component_timeout_s = 1.0;   ///< a planner/controller/simulator silent this long is lost
  double position_tolerance_m = 0.005;///< final position error a job may end with and succeed
  double rest_speed_mps = 0.01;       ///< trolley and cable speed below which a crane is at rest
  double rest_swing_rad = 0.0175;     ///< swing amplitude below which a crane is at rest
  double limit_slack_m = 0.005;       ///< a crane this close beyond a rail end counts as on it
  double max_move_s = 300.0;          ///< a plan longer than this is rejected "move_too_long"
};

struct DdsConfig {
  int domain_id = 0;                  ///< overridden by $CRANE_DOMAIN_ID when set
  std::string profile_file;           ///< Fast DDS XML profile, relative to the YAML file
  /// DDS Security: "auto" (on when security_dir is set; a profile that reaches beyond loopback
  /// without a security_dir is refused at start-up), "on" (security_dir required) or "off" (an
  /// explicit open bus, even on a plant network).
  std::string security = "auto";
  /// Directory of the plant's certificates and signed documents (deploy/security/
  /// make-plant-certs.sh), relative to the YAML file; "" = none.
  std::string security_dir;
};

struct PlantConfig {
  std::string source;                 ///< file the config came from ("<built-in>" for defaults)
  /// Every crane of the plant (YAML `crane:` for one, `cranes:` for a list), ids unique.
  std::vector<CraneConfig> cranes;
  /// The crane this program serves: the first of `cranes` unless select_crane() chose another.
  CraneConfig crane;
  /// The cranes a simulator or controller process serves (select_cranes(); otherwise just
  /// `crane`), in the order given.
  std::vector<CraneConfig> hosted;
  SimulatorConfig simulator;
  /// What the controller believes about the crane (YAML `model:`): masses, friction law and
  /// pendulum-length offset, each equal to the `simulator:` value (the crane's truth) where the
  /// file leaves it out. The controller's feedforward and swing feedback and the planner's swing
  /// design use it. Gravity is the simulator's.
  sim::CraneParams model;
  ControllerConfig controller;
  plan::PlannerSettings planner;
  /// How moves over a floor are routed (planner.blend_corners; default: pass corners without
  /// stopping); the other fields keep plan::RouteSettings's defaults.
  plan::RouteSettings route{.blend_corners = true};
  DispatcherConfig dispatcher;
  DdsConfig dds;
  /// The floor: clearance, locations and blocked regions. Loading checks that every location
  /// is reachable by at least one crane and that none lies within a blocked region.
  FloorConfig floor;
  OrdersConfig orders;

  /// The crane with this id, or nullptr.
  const CraneConfig* find_crane(const std::string& id) const;
};

/// The floor `crane` moves over: its hoist height, the plant's clearance and blocked regions.
plan::Floor floor_of(const PlantConfig& config, const CraneConfig& crane);

/// Why `crane` cannot serve `location` ("x 2 m is beyond the rail [0, 1] m", "y 0.5 m on a crane
/// without a bridge", "y 2 m is beyond the runway [0, 1.5] m", "cable 0.1 m is shorter than the
/// crane's shortest 0.2 m", "cable 0.9 m is longer than the crane's longest 0.8 m", or the empty
/// hook would reach below the floor there), or nullopt when it can.
std::optional<std::string> unreachable(const Location& location, const CraneConfig& crane);

/// The cranes of `config` that reach `location` (pointers into config.cranes), in file order.
std::vector<const CraneConfig*> cranes_reaching(const PlantConfig& config, const Location& location);

/// Makes the crane `id` the one `config.crane` names (for a simulator or controller serving one
/// crane of a multi-crane plant). Error "unknown_crane" when the plant has no such crane.
Expected<PlantConfig> select_crane(PlantConfig config, const std::string& id);

/// The ids of `cranes`, quoted and comma-separated ("'a', 'b'"), for log lines.
std::string quoted_ids(const std::vector<CraneConfig>& cranes);

/// Makes `ids` the cranes `config.hosted` names (a simulator or controller serving several
/// cranes of the plant in one process), `config.crane` the first of them. `ids` is a
/// comma-separated list of crane ids, or "all" for every crane of the plant. Errors:
/// "unknown_crane" (a crane the plant has not), "bad_crane_list" (empty, an empty entry or a
/// repeated id).
Expected<PlantConfig> select_cranes(PlantConfig config, const std::string& ids);

/// Built-in defaults: the lab crane of the paper's experiment, the paper's PD gains, the
/// default PSO settings, and no rail or cable limits.
PlantConfig default_config();

/// The controller core of the plant's selected crane (`config.crane`), as the controller service
/// and `cranectl simulate` run it: gains and mode, feedforward and swing feedback on the plant's
/// `model:`, the crane's limits,
/// the controller's timings and supervision policy, the crane's emergency deceleration; for a
/// crane with a bridge its axis (runway, the model's bridge, the bridge's emergency deceleration).
control::ControllerCoreSettings controller_core_settings(const PlantConfig& config);

/// A simulated crane that differs from the controller's model: each scale given makes the crane's
/// value the model's × F (payload mass; pendulum length over the whole hoist profile; rail
/// friction, and the runway's of a crane with a bridge). A scale left out keeps the plant file's
/// `simulator:` value.
struct ModelError {
  std::optional<double> payload_scale, cable_scale, friction_scale;
  bool any() const { return payload_scale || cable_scale || friction_scale; }
};

/// The crane `cranectl simulate` and the robustness bench simulate for `error`.
sim::CraneParams true_crane(const PlantConfig& config, const ModelError& error);
/// The bridge `cranectl simulate` and the robustness bench simulate for `error` (the payload and
/// the pendulum are true_crane()'s; friction_scale makes the runway's friction the model's × F);
/// none for a crane without a bridge.
std::optional<sim::BridgeParams> true_bridge(const CraneConfig& crane, const ModelError& error);

/// Loads and validates a plant file.
Expected<PlantConfig> load_plant_config(const std::string& path);

/// Same, from YAML text; `source_name` is used in error messages.
Expected<PlantConfig> parse_plant_config(const std::string& yaml_text,
                                         const std::string& source_name);

}  // namespace crane::config
