# The chapter's robot ("Generic Real-Time Motion Controller for Differential
# Mobile Robots") with the defaults of docs/math.md (§2 gains, §4 robot and motor,
# §5 MRAC, §6 encoder, §7 EKF). Every key is set explicitly; loading this file
# gives exactly the built-in defaults (tests/config/profile_test.cc checks it).
# Keys, units and ranges: docs/config.md.

robot:
  mass: 0.6                               # [kg] mass m of the robot
  inertia: 6e-4                           # [kg·m²] yaw inertia I about the axle midpoint
  wheel_radius: 0.025                     # [m] wheel radius R
  track_width: 0.07                       # [m] track width L, the full distance between the wheels
  wheel_inertia: 2e-6                     # [kg·m²] J_w = J_wheel + N² J_rotor, per wheel
  linear_damping: 0.2                     # [N·s/m] linear damping d_v of the body
  angular_damping: 2e-4                   # [N·m·s] angular damping d_ω of the body

motor:
  supply_voltage: 12                      # [V] H-bridge supply V_s (100 % duty)
  gear_ratio: 3.71                        # [motor turns/wheel turn] gear ratio N
  torque_constant: 0.0020534              # [N·m/A] torque constant k_M of the true motor
  back_emf_constant: 0.0020534            # [V·s/rad] back-EMF constant k_E of the true motor
  resistance: 30                          # [Ω] armature resistance R_a
  inductance: 0                           # [H] armature inductance L_a (0: current follows voltage at once)
  current_limit: 0.4                      # [A] driver current limit I_max (the chapter's I_max)
  current_constant: 487                   # [A/(N·m)] controller's current constant k_i at the motor shaft (0.487 A/mN·m = 487)
  efficiency: 1                           # [-] gearbox efficiency η
  viscous_friction: 0                     # [N·m·s] viscous friction b_w at the wheel
  coulomb_friction: 0                     # [N·m] Coulomb friction τ_c at the wheel

encoder:
  pulses_per_rev: 512                     # [1/motor turn] encoder pulses per motor revolution, before quadrature
  quadrature: 4                           # [edges/pulse] edges counted per pulse

limits:
  v_max: 0.5                              # [m/s] |v| limit of commands and of the law
  w_max: 6                                # [rad/s] |ω| limit of commands and of the law
  wheel_speed_max: 20                     # [rad/s] |ω_wheel| limit of each wheel
  accel_max: 0.3                          # [m/s²] linear acceleration the motors can give
  angular_accel_max: 8                    # [rad/s²] angular acceleration the motors can give
  saturation: keep_turn_rate              # [-] what survives wheel-speed saturation (docs/math.md §9)

controller:
  period: 0.052                           # [s] control period T_c
  law: chapter                            # [-] form of the tracking law (docs/math.md §2)
  gains: bandwidth                        # [-] manual: kx, ky, kh as given; bandwidth: scheduled with speed (docs/tuning.md)
  kx: 1                                   # [1/s] K_x, along-track gain (gains: manual)
  ky: 36                                  # [1/m²] K_y, cross-track gain (gains: manual)
  kh: 2.4                                 # [1/s] K_h, heading gain (kanayama form: K_θ [1/m]) (gains: manual)
  lookahead: 0.05                         # [m] pure_pursuit: L_0 of the lookahead L = L_0 + T_L |v_r|
  lookahead_time: 0.5                     # [s] pure_pursuit: T_L of the lookahead L = L_0 + T_L |v_r|
  bandwidth: auto                         # [rad/s] ω_n of the outer loop under bandwidth gains; auto: from the robot (docs/math.md §10 P9)
  damping: auto                           # [-] ζ under bandwidth gains; auto: 1
  longitudinal_bandwidth: auto            # [1/s] K_x under bandwidth gains; auto: ω_n/3 (0.6/T_c on the ideal plant)
  schedule_speed_min: auto                # [m/s] v_min: K_y = ω_n²/max(|v_r|, v_min)²; auto: max(0.05, planner.speed/2)
  hold_integral: auto                     # [1/s²] K_i of the along-track integral in hold, v_c += K_i ∫x_e dt, against a steady pull (docs/tuning.md); auto: K_x²/2; 0: off
  adaptive: true                          # [-] MRAC adaptation on/off
  calibrated_speeds: true                 # [-] the MRAC's measured v, ω use the filter's wheel and track calibration (ekf.model: bias); false: the nominal geometry
  reference_bandwidth: 6                  # [1/s] a_m of the reference model
  kv: 2.4                                 # [N·s/m] K_v, speed error gain
  kw: 0.0024                              # [N·m·s] K_ω, turn-rate error gain
  epsilon: [110, 6, 0.01, 0.0013]         # [-] adaptation gains ε₁..ε₄
  adaptation_filter: 0.05                # [s] τ_f: e and φ low-passed alike for adaptation; 0 = off
  theta_min: auto                         # [-] lower bounds of θ₁..θ₄; auto: [0.25, 0, 0.25, 0] × nominal
  theta_max: auto                         # [-] upper bounds of θ₁..θ₄; auto: 4 × nominal

planner:
  mode: ghost                             # [-] ghost: moving reference; chapter: jumping virtual points
  spacing: 0.05                           # [m] Δs between virtual points
  accel: auto                             # [m/s²] A_r of the ghost; auto: limits.accel_max / 1.2
  turn_rate: auto                         # [rad/s] Ω of in-place turns; auto: limits.w_max / 1.2
  turn_accel: auto                        # [rad/s²] α of in-place turns; auto: limits.angular_accel_max / 1.2
  turn_in_place_threshold: 0.5            # [rad] |θ_v| above this: turn in place first
  speed: 0.3                              # [m/s] v_f of set_point and set_trajectory legs
  leash: 0.1                              # [m] x_l: the ghost waits when the robot lags more
  max_path_points: 20000                  # [-] capacity of follow_path (allocated once)
  path_tolerance: 0.005                   # [m] follow_path passes within this of every point (0: through each)
  path_slots: 4                           # [-] follow_path plans (and set_trajectory lists) prepared ahead per source
  max_trajectory_points: 1000             # [-] capacity of set_trajectory (allocated once)

supervisor:
  period: 0.1                             # [s] supervisor period T_s
  arrival_tolerance: 0.016                # [m] d_arr, default arrival distance of a target
  tolerance_x: 0.016                      # [m] |x_e| window of an achieved virtual point
  tolerance_y: 0.01                       # [m] |y_e| window of an achieved virtual point
  tolerance_h: 0.5                        # [rad] |h_e| window of an achieved virtual point
  pass_by_distance: 0.05                  # [m] a passed-by target counts as arrived only this close
  heading_tolerance: 0.05                 # [rad] the final turn to h is done within this
  arrival_timeout: 10                     # [s] abort when not arrived this long after the ghost; 0: never
  command_timeout: 0.5                    # [s] velocity-command watchdog; 0: off

ekf:
  model: bias                             # [-] bias: 6-state bias-augmented filter; pose: 3-state
  slip_k: 0.02                            # [-] k_s, wheel-travel noise proportional to travel
  odometry_k: 0                           # [m] k_d, wheel-travel variance per metre
  odometry_sigma0: 3e-5                   # [m] σ₀, wheel-travel noise floor
  process_noise: 1e-6                     # [-] q_a = q_g, pose process noise per 10 ms
  bias_prior: [0.005, 0.005, 0.02]        # [-] prior σ of a_L, a_R, g
  bias_walk: 1e-6                         # [-] random walk of the biases
  vision_sigma_xy: 0.005                  # [m] camera σ of x and y assumed
  vision_sigma_h: 0.02                    # [rad] camera σ of the heading assumed
  gate_probability: 0.999                 # [-] χ² gate of camera fixes
  reinit_after_rejections: 3              # [-] re-initialise from the camera after this many rejections in a row
  history_s: 0.5                          # [s] ring length for latency-compensated fusion

runtime:
  policy: fifo                            # [-] scheduling policy of the tasks
  priorities:
    control: 80                           # [-] priority of the control task
    supervisor: 70                        # [-] priority of the supervisor task
    vision: 60                            # [-] priority of the vision task
    script: 50                            # [-] priority of the script task (plays a script's commands)
    log: 20                               # [-] priority of the log task (writes the log)
  cpu_affinity: -1                        # [-] CPU the control task is pinned to; -1: no pinning
  lock_memory: true                       # [-] mlockall at start
  physics_rate: 1000                      # [Hz] simulator plant step rate
  overrun_policy: warn                    # [-] what a control-period overrun does
  overrun_halt_after: 5                   # [-] overruns in a row before halt (overrun_policy: halt)

server:
  max_connections: 32                     # [-] command connections at once; one more is told so and closed
  rate_limit: 200                         # [1/s] sustained requests a second per connection
  rate_burst: 100                         # [-] requests a connection may send at once before the rate limit
  idle_timeout: 300                       # [s] a connection that sends nothing for this long is closed
  line_timeout: 10                        # [s] a line not ended within this of its first byte: error, closed
  max_line_bytes: 1048576                 # [B] longest request line or WebSocket message (a long follow_path)

field:
  x_min: -2.5                             # [m] lower x edge of the field
  x_max: 2.5                              # [m] upper x edge of the field
  y_min: -2                               # [m] lower y edge of the field
  y_max: 2                                # [m] upper y edge of the field

board:
  port: ""                                # [-] serial device of the motor board; empty: the simulated robot
  baud: 1000000                           # [baud] UART rate (USB CDC-ACM and ptys ignore it)
  watchdog: 0.2                           # [s] the board stops the motors without a DUTY this long
  stream_period: 0.002                    # [s] the board sends its counts this often
  invert_left_encoder: false              # [-] the board negates the left wheel's counts
  invert_right_encoder: false             # [-] the board negates the right wheel's counts
  invert_left_motor: false                # [-] the board negates the left wheel's duty
  invert_right_motor: false               # [-] the board negates the right wheel's duty
  brake: false                            # [-] stopped motors shorted instead of coasting

pose_source:
  type: sim                               # [-] sim (the simulated camera), none, ssl_vision, udp
  listen: ""                              # [-] address:port; empty: the type's default
  interface: ""                           # [-] local IPv4 address a multicast group is joined on
  team: yellow                            # [-] ssl_vision: our team
  robot_id: 0                             # [-] our robot's id
  min_confidence: 0.5                     # [-] ssl_vision: less confident detections are dropped
  cameras: []                             # [-] ssl_vision: camera ids used; empty: all
  max_rate: 400                           # [1/s] fixes a second at most (more: a flood)
