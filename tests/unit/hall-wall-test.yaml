# A test plant for cranectl's moves between locations (tests/unit/cranectl_offline_test.cmake):
# the lab crane with a bridge (configs/lab-crane-3d.yaml's geometry) and a second, one-axis crane
# with a short rail, in a hall cut in two by a wall across the whole rail, so that no route joins
# its two halves:
#
#   y [m]
#   1.5 +-------------------------------+
#   1.3 |      o north                  |
#   0.9 |###############################|   # wall, top 1.1 m: too tall, and nothing round it
#   0.6 |###############################|
#   0.2 |      o south          o east  |
#   0.0 +-------------------------------+   o dock (0.3, 0), dock-west (0.05, 0): on both rails
#        0.0   0.2   0.4   0.6   0.8   1.0  x [m]
#
# Crane short-rail (no bridge, rail 0 to 0.5 m) reaches the docks only: east lies beyond its
# rail, south and north off its line y = 0.
clearance_m: 0.05
cranes:
  - id: lab-crane-3d
    hoist_height_m: 1.2
    load_height_m: 0.1
    rail_min_m: 0.0
    rail_max_m: 1.0
    cable_min_m: 0.2
    cable_max_m: 0.8
    trolley_speed_max_mps: 0.3
    hoist_speed_max_mps: 0.3
    swing_limit_rad: 0.2
    bridge:
      runway_min_m: 0.0
      runway_max_m: 1.5
      speed_max_mps: 0.2
      mass_kg: 20.0
  - id: short-rail
    hoist_height_m: 1.2
    rail_min_m: 0.0
    rail_max_m: 0.5
    cable_min_m: 0.2
    cable_max_m: 0.8
    trolley_speed_max_mps: 0.3
    hoist_speed_max_mps: 0.3
    swing_limit_rad: 0.2
controller:
  mode: pd-ff-swing
locations:
  - {name: south, x_m: 0.2, y_m: 0.2, cable_m: 0.6}
  - {name: east, x_m: 0.8, y_m: 0.2, cable_m: 0.6}
  - {name: north, x_m: 0.2, y_m: 1.3, cable_m: 0.6}
  - {name: dock, x_m: 0.3, y_m: 0.0, cable_m: 0.6}
  - {name: dock-west, x_m: 0.05, y_m: 0.0, cable_m: 0.4}
blocked_regions:
  - {name: wall, x_m: [0.0, 1.0], y_m: [0.6, 0.9], top_m: 1.1}
