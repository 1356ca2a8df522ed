# Plant file of the DDS benchmark (crane_dds_bench): the integration-test lab crane with telemetry
# and control at 1 kHz and a short settle window, so that many jobs run in a short time.
crane:
  id: lab-crane
  rail_min_m: 0.0
  rail_max_m: 1.0
  cable_min_m: 0.2
  cable_max_m: 0.8
  trolley_speed_max_mps: 0.3
  hoist_speed_max_mps: 0.3
  swing_limit_rad: 0.2
  park_position_m: 0.0
  park_cable_m: 0.4

simulator:
  trolley_mass_kg: 7.0
  payload_mass_kg: 1.025
  friction_static_n: 4.4
  friction_epsilon_mps: 0.01
  friction_kr_ns2pm2: -0.5
  gravity_mps2: 9.81
  step_s: 0.00025
  telemetry_rate_hz: 1000
  command_timeout_s: 0.1

controller:
  kp_npm: 700
  kd_nspm: 200
  mode: pd-ff-swing
  rate_hz: 1000
  settle_s: 0.3

planner:
  alpha: 5

dds:
  domain_id: 0
  profile_file: ../../configs/loopback-profile.xml
