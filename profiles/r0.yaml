# Robot R0 of MATH.md §10: a stronger, faster robot than the chapter's, on
# which MATH.md's precision figures were verified (1.5 kg, 0.15 m track,
# 0.03 m wheels, 20:1 DC motors, 1040-count encoders per wheel turn, 10 ms
# control, 1 kHz plant). Keys not given keep the built-in defaults
# (docs/config.md). The motor values are assumed (for issue 4).

robot:
  mass: 1.5                 # [kg]
  inertia: 0.005            # [kg·m²]
  wheel_radius: 0.03        # [m]
  track_width: 0.15         # [m]
  wheel_inertia: 1e-5       # [kg·m²] per wheel, rotor reflected (assumed)
  linear_damping: 0.5       # [N·s/m] (assumed)
  angular_damping: 0.005    # [N·m·s] (assumed)

motor:
  gear_ratio: 20            # [motor turns/wheel turn]

encoder:
  pulses_per_rev: 13        # [1/motor turn] 13 · 4 · 20 = 1040 counts per wheel turn
  quadrature: 4

limits:
  v_max: 1.0                # [m/s]
  w_max: 7.2                # [rad/s] (Ω = 6 rad/s with the planner's 1.2 headroom)
  wheel_speed_max: 50       # [rad/s] 1.5 m/s at the rim
  accel_max: 4.8            # [m/s²] (A_r = 4 m/s² with the 1.2 headroom, MATH.md §10 P1)
  angular_accel_max: 64     # [rad/s²] (α = 2A_r/L = 53 rad/s² with the headroom)

controller:
  period: 0.01              # [s]

planner:
  speed: 0.5                # [m/s]

field:
  x_min: -3.0
  x_max: 3.0
  y_min: -2.0
  y_max: 2.0
