# Industrial gantry for the paper's simulation task (0 → 10 m, lifting 3 m → 1.5 m, 1.5 m/s).
# Masses are those of a light workshop crane; the PD gains are scaled from the lab crane's
# (same natural frequency order, critically damped): kp = (M+m)·ω², kd = 2·√(kp·(M+m)),
# ω = 6 rad/s. The gantry travels along a 40 m runway (crane.bridge): 7.5 t moves along it, the
# 6 t bridge (four times the trolley) and the trolley; the runway's friction is the trolley's law
# scaled to the weight on its wheels.

crane:
  id: gantry-10m
  rail_min_m: 0.0
  rail_max_m: 20.0
  cable_min_m: 1.0
  cable_max_m: 6.0
  trolley_speed_max_mps: 1.5
  hoist_speed_max_mps: 1.2
  swing_limit_rad: 0.25
  park_position_m: 0.0
  park_cable_m: 3.0
  payload_max_kg: 5000
  bridge:                        # the bridge along the runway (y); configs/lab-crane-3d.yaml has every key
    runway_min_m: 0.0
    runway_max_m: 40.0
    speed_max_mps: 1.0
    mass_kg: 7500                # bridge 6000 kg plus trolley 1500 kg, the payload apart
    friction_static_n: 1400      # ≈ the trolley's 600 N × (7500 + 3000) / (1500 + 3000)
    friction_epsilon_mps: 0.01
    friction_kr_ns2pm2: -120     # the trolley's -50, scaled alike
    park_position_m: 0.0
    emergency_decel_mps2: 1.0    # as the trolley's (crane.emergency_decel_mps2, default 1.0)

simulator:
  trolley_mass_kg: 1500
  payload_mass_kg: 3000
  friction_static_n: 600
  friction_epsilon_mps: 0.01
  friction_kr_ns2pm2: -50
  gravity_mps2: 9.81
  step_s: 0.00025
  telemetry_rate_hz: 200
  command_timeout_s: 0.2

controller:
  kp_npm: 162000
  kd_nspm: 54000
  mode: pd-ff-swing              # pd | pd-ff (PD + model feedforward) | pd-ff-swing (plus swing feedback)
  swing_damping_ratio: 1.0       # ζ of the swing error under swing feedback (default 1.0)
  swing_return_radps: 0.5        # rate the feedback's trolley correction returns to the plan (default 0.5)
  swing_max_accel_mps2: 1.0      # largest trolley acceleration the swing feedback adds (default 1.0)
  swing_max_offset_m: 0.5        # beyond this from the plan the swing feedback only returns (default 0.1)
  rate_hz: 500
  settle_s: 5.0
  telemetry_timeout_s: 0.25
  supervision_timeout_s: 1.0     # no dispatcher (its crane/execute liveliness) this long: supervision lost
  on_supervision_loss: finish    # then: finish the planned move, or stop it swing-free ("stop")

planner:
  alpha: 25
  pso:
    swarm_size: 20
    iterations: 30
    seed: 1

dispatcher:
  # The SQLite job store (relative to this file; $CRANE_JOB_STORE overrides it): every job, its
  # outcome and the e-stop latches survive a restart, and a repeated job id never runs twice
  # within retention_days. `cranectl history` reads it. "none" runs without one (not advised).
  job_store: industrial-10m.jobs.sqlite
  retention_days: 90             # final jobs older than this are deleted (MES retries: idempotent within it)

dds:
  domain_id: 43
  profile_file: loopback-profile.xml
