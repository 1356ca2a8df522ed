# Lab hall: the lab crane with a bridge (configs/lab-crane-3d.yaml: the same crane, controller and
# planner) in a small hall with things on its floor, for transport orders between named
# locations. Every key is optional unless said otherwise; a key left out takes the default shown
# in the comment. Units are in the key names (m, s, rad, kg, N, Hz). Unknown keys are an error.
#
# The floor seen from above (x along the rail, y along the runway; o a location, # a region):
#
#   y [m]
#   1.5 +-------------------------------+
#   1.4 |                               |
#   1.3 |      o                 o      |   o bay-b (0.2), o press-feed (0.8)
#   1.2 |                               |
#   1.1 |                               |
#   1.0 |                               |
#   0.9 |###################            |
#   0.8 |###################            |   # machine, top 1.0 m: too tall, go round
#   0.7 |###################            |
#   0.6 |###################            |
#   0.5 |                               |
#   0.4 |            #######            |
#   0.3 |            #######            |   # pallets, top 0.3 m: clear by lifting
#   0.2 |      o     #######     o      |   o bay-a (0.2), o test-stand (0.8)
#   0.1 |            #######            |
#   0.0 +-------------------------------+
#        0.0   0.2   0.4   0.6   0.8   1.0  x [m]
#
# Heights: the hoist is 1.2 m above the floor and the cable 0.2 to 0.8 m long, so the hook hangs
# 0.4 to 1.0 m above the floor, and a load of the default 0.1 m has its lowest point 0.3 to 0.9 m
# up (the empty hook's, 0.05 m, 0.35 to 0.95 m). The pallets (top 0.3 m, 0.35 m with the
# clearance) are cleared by a load carried on a cable of up to 0.75 m, less its swing's lift; a
# load picked at bay-a (cable 0.8 m) lifts before it passes over them. The machine (top 1.0 m)
# is higher than a load or the empty hook can be lifted: from bay-a to bay-b or to press-feed the
# route goes round it, through the 0.4 m between its end (x 0.6 m) and the rail's (x 1.0 m).

clearance_m: 0.05                # the load's lowest point stays at least this above every region it
                                 # passes over, its swing included (default 0.05)

crane:                           # (or cranes: [...], one entry per crane, each with these keys)
  id: lab-crane-3d               # crane id jobs name (default crane-1)
  hoist_height_m: 1.2            # height of the hoist above the floor: hook height = this - cable. Required
                                 # on a plant with locations or blocked_regions, and then > cable_max_m
                                 # (default: none, +inf, on a plant without a floor)
  load_height_m: 0.1             # from the hook to the load's lowest point, for a job that names none
                                 # (default 0)
  hook:                          # the hook and its rigging: the pendulum of a crane travelling empty
    mass_kg: 0.1                 # the swinging mass without a load (> 0, default 0.1)
    pendulum_offset_m: 0.0       # the empty pendulum's length = cable + this (default 0); with a load
                                 # it is model.pendulum_offset_m
    height_m: 0.05               # from the cable's end to the empty hook's lowest point (default 0.05)
  rail_min_m: 0.0                # trolley travel range on the rail
  rail_max_m: 1.0
  cable_min_m: 0.2               # cable length range the hoist can reach
  cable_max_m: 0.8
  trolley_speed_max_mps: 0.3     # Vmax: no job may ask for more
  hoist_speed_max_mps: 0.3       # largest cable speed |L̇|
  swing_limit_rad: 0.2           # largest swing a plan may ask for
  park_position_m: 0.0           # where the (simulated) trolley starts
  park_cable_m: 0.4              # cable length it starts with
  emergency_decel_mps2: 1.0      # trolley deceleration of an emergency stop (default 1.0)
  end_stop_overtravel_m: 0.02    # rail limit switches this far beyond each rail end (default 0.02)
  payload_max_kg: 2.0            # rated load: a job naming a heavier payload is rejected (default 1e6)
  bridge:                        # the bridge along the runway (y); left out: a one-axis crane
    runway_min_m: 0.0            # bridge travel range on the runway (required)
    runway_max_m: 1.5            # (required)
    speed_max_mps: 0.2           # the bridge's Vmax (required)
    mass_kg: 20.0                # M_y, what moves along the runway: bridge plus trolley (7 kg), the payload
                                 # apart (default 20)
    friction_static_n: 4.4       # the runway's f0 in f = f0·tanh(ẏ/ε) − k_r·|ẏ|·ẏ (default 4.4)
    friction_epsilon_mps: 0.01   # ε (default 0.01)
    friction_kr_ns2pm2: -0.5     # k_r (default -0.5)
    park_position_m: 0.0         # where the (simulated) bridge starts, on the runway (default 0)
    emergency_decel_mps2: 1.0    # bridge deceleration of an emergency stop (default 1.0)
    end_stop_overtravel_m: 0.02  # runway limit switches this far beyond each runway end (default 0.02)

simulator:                       # the crane's truth: its dynamics (common/METHOD.md, "The crane model")
  trolley_mass_kg: 7.0           # M
  payload_mass_kg: 1.025         # m
  friction_static_n: 4.4         # f_r0 in f_r = f_r0·tanh(ẋ/ε) − k_r·|ẋ|·ẋ
  friction_epsilon_mps: 0.01     # ε
  friction_kr_ns2pm2: -0.5       # k_r
  gravity_mps2: 9.81             # g (also used by the planner)
  step_s: 0.00025                # RK4 integrator step
  telemetry_rate_hz: 500         # telemetry publication rate of the simulator service
  command_timeout_s: 0.1         # simulator brakes when actuator commands stop this long
  monitor_rate_hz: 50            # down-sampled telemetry for the dispatcher (crane/telemetry_monitor)
  pendulum_offset_m: 0.0         # pendulum length = cable + this (rigging, load's centre of mass)
  # bridge_mass_kg, bridge_friction_static_n, bridge_friction_epsilon_mps, bridge_friction_kr_ns2pm2:
  # the simulated bridge's, when it differs from crane.bridge (default: crane.bridge's values)

model:                           # what the controller and the planner believe; a key left out
                                 # equals the simulator's value
  trolley_mass_kg: 7.0
  payload_mass_kg: 1.025         # a job may name its own payload (JobRequest.payload_mass_kg)
  friction_static_n: 4.4
  friction_epsilon_mps: 0.01
  friction_kr_ns2pm2: -0.5
  pendulum_offset_m: 0.0
  bridge_mass_kg: 20.0           # the bridge the controller believes in; a bridge_* key left out
  bridge_friction_static_n: 4.4  # equals the simulator's (crane.bridge's unless simulator: overrides it)
  bridge_friction_epsilon_mps: 0.01
  bridge_friction_kr_ns2pm2: -0.5

controller:
  kp_npm: 700                    # PD gains of the paper's experiment
  kd_nspm: 200
  mode: pd-ff-swing              # pd | pd-ff (PD + model feedforward) | pd-ff-swing (plus swing feedback)
  swing_damping_ratio: 1.0       # ζ of the swing error under swing feedback (default 1.0)
  swing_return_radps: 0.5        # rate the feedback's trolley correction returns to the plan (default 0.5)
  swing_max_accel_mps2: 1.0      # largest trolley acceleration the swing feedback adds (default 1.0)
  swing_max_offset_m: 0.2        # beyond this from the plan the swing feedback only returns (default 0.1)
  rate_hz: 1000                  # control loop rate
  settle_s: 3.0                  # time held at the target after the planned end
  telemetry_timeout_s: 0.25      # stale telemetry: zero force and a fault (DDS deadline too)
  supervision_timeout_s: 1.0     # no dispatcher (its crane/execute liveliness) this long: supervision lost
  on_supervision_loss: finish    # then: finish the planned move, or stop it swing-free ("stop")

planner:
  alpha: 5                       # weight of |θ|max in F = Δt + α·|θ|max [s/rad]
  alpha_max: 1000                # largest α a job may ask for (default 1000)
  method: boundary               # boundary: scan and refine the reduced problem on the constraint
                                 # boundary (default, ~0.2 ms a plan); pso: the paper's PSO, then
                                 # the finishing step (the boundary search falls back to it)
  finish: true                   # land on the active constraint after PSO (method pso)
  blend_corners: true            # a route around a region passes its corners without stopping, swing-free
                                 # (default true); false: it stops at rest at every corner
  workers: 0                     # plans computed at once by the planner service (0: one per core)
  # tf1_min_s / tf1_max_s / k0_max: PSO search box; derived from the job when left out
  pso:
    swarm_size: 20
    iterations: 30
    inertia_w: 0.7
    c1: 1.5
    c2: 1.5
    seed: 1
    max_redraws: 40              # draws tried to replace one infeasible particle

dispatcher:
  # The SQLite job store (relative to this file; $CRANE_JOB_STORE overrides it): every job, its
  # outcome and the e-stop latches survive a restart, and a repeated job id never runs twice
  # within retention_days. `cranectl history` reads it. "none" runs without one (not advised).
  job_store: lab-hall.jobs.sqlite
  retention_days: 90             # final jobs older than this are deleted (MES retries: idempotent within it)

dds:
  domain_id: 42                  # overridden by the CRANE_DOMAIN_ID environment variable; the same lab
                                 # bus as lab-crane.yaml and lab-crane-3d.yaml: run one plant on it at a time
  profile_file: loopback-profile.xml   # Fast DDS profile, relative to this file: loopback only

# Named places where a crane picks or sets down a load (an order names two of them). name: unique,
# at most 63 bytes; x_m, y_m: the place on the floor (y_m default 0, the only value on a crane
# without a bridge); cable_m: the cable length to pick or set down there (required, > 0). Every
# location must be reachable by a crane (its rail, runway and cable range) and must not lie
# within a blocked region. `cranectl locations --config this-file` lists them.
locations:
  - {name: bay-a, x_m: 0.2, y_m: 0.2, cable_m: 0.8}        # hook 0.4 m above the floor: a rack 0.3 m high
  - {name: test-stand, x_m: 0.8, y_m: 0.2, cable_m: 0.75}  # hook 0.45 m up
  - {name: bay-b, x_m: 0.2, y_m: 1.3, cable_m: 0.7}        # hook 0.5 m up
  - {name: press-feed, x_m: 0.8, y_m: 1.3, cable_m: 0.6}   # hook 0.6 m up

# Boxes on the floor the load must not touch: name (unique), x_m and y_m: [min, max] (y_m left
# out: across the whole runway), top_m: the height of its top (> 0). A move carries the load at
# least clearance_m above every region it passes over, lifting where the crane can lift that high
# and going round where it cannot (a route of straight legs); a move with no way round is
# rejected no_route.
blocked_regions:
  - {name: pallets, x_m: [0.4, 0.6], y_m: [0.1, 0.4], top_m: 0.3}   # low: cleared by lifting
  - {name: machine, x_m: [0.0, 0.6], y_m: [0.6, 0.9], top_m: 1.0}   # too tall: a route goes round it

orders:                          # transport orders: travel empty, pick, carry, set down
  load_handling: dwell           # confirm: wait for an attach and a release confirmation on the bus (the
                                 # MES or an operator; default); dwell: a simulated plant, the dispatcher
                                 # confirms itself after dwell_s
  dwell_s: 1.0                   # the wait at the pick and at the drop with load_handling dwell (default 1.0)
  confirm_timeout_s: 600         # a confirmation that does not come this long fails the order (default 600)
