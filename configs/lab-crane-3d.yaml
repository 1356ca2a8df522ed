# Lab crane with a bridge: the scaled testbed of the paper's experiment (Wang, Fang, Jiang 2014,
# section 3), its trolley on a bridge that travels along a 1.5 m runway, so the payload swings in
# two planes (common/METHOD.md, "A crane with a bridge"). The trolley, hoist, controller and
# planner are configs/lab-crane.yaml's. Every key is optional unless said otherwise; a key left
# out takes the default shown in the comment. Units are in the key names (m, s, rad, kg, N, Hz).
# Unknown keys are an error.

crane:
  id: lab-crane-3d               # crane id jobs name (default crane-1)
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
  job_store: lab-crane-3d.jobs.sqlite
  retention_days: 90             # final jobs older than this are deleted (MES retries: idempotent within it)

dds:
  domain_id: 42                  # overridden by the CRANE_DOMAIN_ID environment variable; the same lab
                                 # bus as lab-crane.yaml: run one of the two plants on it at a time
  profile_file: loopback-profile.xml   # Fast DDS profile, relative to this file: loopback only
