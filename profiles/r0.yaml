# Robot R0 of docs/math.md §10: a stronger, faster robot than the chapter's, on
# which docs/math.md's precision figures were verified (1.5 kg, 0.15 m track,
# 0.03 m wheels, 20:1 DC motors, 1040-count encoders per wheel turn, 10 ms
# control, 1 kHz plant). Keys not given keep the built-in defaults
# (docs/config.md). The motor values are assumed (see `motor` below).

robot:
  mass: 1.5                 # [kg]
  inertia: 0.006            # [kg·m²]
  wheel_radius: 0.03        # [m]
  track_width: 0.15         # [m]
  wheel_inertia: 0          # [kg·m²] per wheel (assumed negligible)
  linear_damping: 0         # [N·s/m] (the motors' back-EMF damps)
  angular_damping: 0        # [N·m·s]

# Assumed motors that give docs/math.md §10's nominal θ = (1.5, 13.33, 0.006,
# 0.075): b_e = ηN²k_M k_E/R_a = 0.006 N·m·s per wheel.
motor:
  supply_voltage: 12        # [V]
  gear_ratio: 20            # [motor turns/wheel turn]
  torque_constant: 0.015    # [N·m/A]
  back_emf_constant: 0.015  # [V·s/rad]
  resistance: 15            # [Ω]
  current_limit: 0.8        # [A] stall current V_s/R_a
  current_constant: 66.667  # [A/(N·m)] 1/k_M at the motor shaft

encoder:
  pulses_per_rev: 13        # [1/motor turn] 13 · 4 · 20 = 1040 counts per wheel turn
  quadrature: 4

limits:
  v_max: 1.0                # [m/s]
  w_max: 7.2                # [rad/s] (Ω = 6 rad/s with the planner's 1.2 headroom)
  wheel_speed_max: 50       # [rad/s] 1.5 m/s at the rim
  accel_max: 4.8            # [m/s²] (A_r = 4 m/s² with the 1.2 headroom, docs/math.md §10 P1)
  angular_accel_max: 64     # [rad/s²] (α = 2A_r/L = 53 rad/s² with the headroom)

# docs/math.md §10: P8's stiff inner loop (a_m = 30 1/s, K_v = 60 N·s/m,
# K_ω = 0.24 N·m·s, docs/math.md §10's ε for R0). The outer gains are the default
# bandwidth gains with auto bandwidth (docs/tuning.md): P9's ω_n = a_m/5 =
# 6 rad/s, ζ = 1, K_x = 2 on the dynamic plant (K_y = 144 at 0.5 m/s), and
# ω_n = 12 rad/s, ζ = 1, K_x = 60 on the ideal one; `diffctl tune --config
# profiles/r0.yaml` prints the reasoning.
controller:
  period: 0.01              # [s]
  reference_bandwidth: 30
  kv: 60
  kw: 0.24
  epsilon: [73.3, 293, 0.158, 0.315]

planner:
  speed: 0.5                # [m/s]

field:
  x_min: -3.0
  x_max: 3.0
  y_min: -2.0
  y_max: 2.0
