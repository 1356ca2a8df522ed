# Lab crane: the scaled testbed of the paper's experiment (Wang, Fang, Jiang 2014, section 3).
# Every key is optional; a key left out takes the default shown in the comment. Units are in
# the key names (m, s, rad, kg, N, Hz). Unknown keys are an error.

crane:
  id: lab-crane                  # crane id jobs name (default crane-1)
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
  # The floor below the crane (configs/lab-hall.yaml has a plant with one, every key explained):
  # hoist_height_m: 1.2          # hoist above the floor (hook height = this - cable); required with
  #                              # locations or blocked_regions, then > cable_max_m (default +inf)
  # load_height_m: 0.0           # hook to the load's lowest point, for a job that names none (default 0)
  # hook: {mass_kg: 0.1, pendulum_offset_m: 0.0, height_m: 0.05}   # the hook travelling empty (defaults)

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

model:                           # what the controller and the planner believe; a key left out
                                 # equals the simulator's value
  trolley_mass_kg: 7.0
  payload_mass_kg: 1.025         # a job may name its own payload (JobRequest.payload_mass_kg)
  friction_static_n: 4.4
  friction_epsilon_mps: 0.01
  friction_kr_ns2pm2: -0.5
  pendulum_offset_m: 0.0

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
  # blend_corners: true          # a route around a blocked region passes its corners without stopping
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
  job_store: lab-crane.jobs.sqlite
  retention_days: 90             # final jobs older than this are deleted (MES retries: idempotent within it)

dds:
  domain_id: 42                  # overridden by the CRANE_DOMAIN_ID environment variable
  profile_file: loopback-profile.xml   # Fast DDS profile, relative to this file: loopback only

# A plant with things on its floor (configs/lab-hall.yaml explains each key):
# clearance_m: 0.05              # the load's lowest point above any region it passes over (default 0.05)
# locations:                     # named places to pick or set down: cable_m is the cable length there
#   - {name: bay-a, x_m: 0.1, cable_m: 0.7}                       # y_m: 0 on a crane without a bridge
# blocked_regions:               # boxes on the floor: cleared by lifting, or gone round
#   - {name: press, x_m: [0.4, 0.6], y_m: [-1, 1], top_m: 0.3}
# orders: {load_handling: confirm, dwell_s: 1.0, confirm_timeout_s: 600}   # (defaults)
