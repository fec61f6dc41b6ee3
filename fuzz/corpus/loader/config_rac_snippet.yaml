robot:
  mass: 0.6
  inertia: 6e-4
  wheel_radius: 0.025
  track_width: 0.07
  wheel_inertia: 2e-6
  linear_damping: 0.2
  angular_damping: 2e-4
motor:
  supply_voltage: 12
  gear_ratio: 3.71
  torque_constant: 0.0020534
  back_emf_constant: 0.0020534
  resistance: 30
  inductance: 0
  current_limit: 0.4
  current_constant: 487
  efficiency: 1
  viscous_friction: 0
  coulomb_friction: 0
encoder:
  pulses_per_rev: 512
  quadrature: 4
limits:
  v_max: 0.5
  w_max: 6
  wheel_speed_max: 20
  accel_max: 0.3
  angular_accel_max: 8
  saturation: keep_turn_rate
controller:
  period: 0.052
  law: chapter
  gains: bandwidth
  kx: 1
  ky: 36
  kh: 2.4
  bandwidth: auto
  damping: auto
  longitudinal_bandwidth: auto
  schedule_speed_min: auto
  adaptive: true
  reference_bandwidth: 6
  kv: 2.4
  kw: 0.0024
  epsilon: [110, 6, 0.01, 0.0013]
  adaptation_filter: 0.05
  theta_min: auto
  theta_max: auto
