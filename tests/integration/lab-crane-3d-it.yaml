# Plant file of the bridge-axis integration tests: the lab crane of lab-crane-it.yaml on a bridge,
# as configs/lab-crane-3d.yaml (runway 0–1.5 m, 0.2 m/s, 20 kg moved along y, the trolley's
# friction law). The domain id is set per test through CRANE_DOMAIN_ID (see CMakeLists.txt).
crane:
  id: lab-crane-3d
  rail_min_m: 0.0
  rail_max_m: 1.0
  cable_min_m: 0.2
  cable_max_m: 0.8
  trolley_speed_max_mps: 0.3
  hoist_speed_max_mps: 0.3
  swing_limit_rad: 0.2
  park_position_m: 0.0
  park_cable_m: 0.4
  payload_max_kg: 2.0
  bridge:
    runway_min_m: 0.0
    runway_max_m: 1.5
    speed_max_mps: 0.2
    mass_kg: 20.0
    friction_static_n: 4.4
    friction_epsilon_mps: 0.01
    friction_kr_ns2pm2: -0.5
    park_position_m: 0.0
    emergency_decel_mps2: 1.0

simulator:
  trolley_mass_kg: 7.0
  payload_mass_kg: 1.025
  friction_static_n: 4.4
  friction_epsilon_mps: 0.01
  friction_kr_ns2pm2: -0.5
  gravity_mps2: 9.81
  step_s: 0.00025
  telemetry_rate_hz: 500
  command_timeout_s: 0.1

controller:
  kp_npm: 700
  kd_nspm: 200
  mode: pd-ff-swing
  rate_hz: 1000
  settle_s: 2.0
  # Stale telemetry faults the move: a little slack over the 0.1 s default for loaded CI machines.
  telemetry_timeout_s: 0.25

planner:
  alpha: 5

dds:
  domain_id: 0
  profile_file: ../../configs/loopback-profile.xml
