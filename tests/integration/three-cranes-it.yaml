# Plant file of the several-cranes reliability test: three lab cranes on one plant, one simulator
# and one controller per crane (`--crane ID`), one dispatcher and one planner for the plant.
# Rates are halved against lab-crane-it.yaml so that nine processes fit on a 2-core machine.
cranes:
  - id: bay-1
    rail_min_m: 0.0
    rail_max_m: 1.0
    cable_min_m: 0.2
    cable_max_m: 0.8
    trolley_speed_max_mps: 0.3
    hoist_speed_max_mps: 0.3
    swing_limit_rad: 0.2
    park_position_m: 0.0
    park_cable_m: 0.4
  - id: bay-2
    rail_min_m: 0.0
    rail_max_m: 1.0
    cable_min_m: 0.2
    cable_max_m: 0.8
    trolley_speed_max_mps: 0.3
    hoist_speed_max_mps: 0.3
    swing_limit_rad: 0.2
    park_position_m: 0.0
    park_cable_m: 0.4
  - id: bay-3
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
  telemetry_rate_hz: 250
  command_timeout_s: 0.1

controller:
  kp_npm: 700
  kd_nspm: 200
  mode: pd-ff-swing
  rate_hz: 500
  settle_s: 0.5
  telemetry_timeout_s: 0.25

planner:
  alpha: 5

dds:
  domain_id: 0
  profile_file: ../../configs/loopback-profile.xml
