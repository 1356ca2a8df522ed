# Plant file of the transport-order integration tests: the 3-D lab crane of lab-crane-3d-it.yaml
# in the small hall of configs/lab-hall.yaml (four locations, a low region cleared by lifting, a
# tall one a route goes around), with the load handling confirmed on the bus (the tests confirm
# the attach and the release as an operator would). A second, one-axis crane ("yard-crane", not
# started by the tests) reaches a location the lab crane cannot: an order of the lab crane naming
# it is rejected unreachable_location. The domain id is set per test through CRANE_DOMAIN_ID.
clearance_m: 0.05

cranes:
  - id: lab-crane-3d
    hoist_height_m: 1.2
    load_height_m: 0.1
    hook: {mass_kg: 0.1, pendulum_offset_m: 0.0, height_m: 0.05}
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
      park_position_m: 0.0
      emergency_decel_mps2: 1.0
  - id: yard-crane
    hoist_height_m: 1.2
    rail_min_m: 0.0
    rail_max_m: 3.0
    cable_min_m: 0.2
    cable_max_m: 0.8
    trolley_speed_max_mps: 0.3
    hoist_speed_max_mps: 0.3
    swing_limit_rad: 0.2
    park_cable_m: 0.4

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
  settle_s: 1.5
  # Stale telemetry faults the move: a little slack over the 0.1 s default for loaded CI machines.
  telemetry_timeout_s: 0.25

planner:
  alpha: 5
  blend_corners: true

dds:
  domain_id: 0
  profile_file: ../../configs/loopback-profile.xml

locations:
  - {name: bay-a, x_m: 0.2, y_m: 0.2, cable_m: 0.8}
  - {name: test-stand, x_m: 0.8, y_m: 0.2, cable_m: 0.75}
  - {name: bay-b, x_m: 0.2, y_m: 1.3, cable_m: 0.7}
  - {name: press-feed, x_m: 0.8, y_m: 1.3, cable_m: 0.6}
  - {name: yard, x_m: 2.5, cable_m: 0.6}

blocked_regions:
  - {name: pallets, x_m: [0.4, 0.6], y_m: [0.1, 0.4], top_m: 0.3}
  - {name: machine, x_m: [0.0, 0.6], y_m: [0.6, 0.9], top_m: 1.0}

orders:
  load_handling: confirm
  confirm_timeout_s: 60
