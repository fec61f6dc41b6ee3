duration: 12.0
seed: 1
controller: {kx: 1.0, gains: manual, adaptive: false}
ekf:
  model: pose
  slip_k: 0.0
  odometry_k: 1.0e-4
  odometry_sigma0: 1.0e-4
plant:
  model: dynamic
  mass_scale: 1.5
  wheel_radius_scale: [1.0, 1.01]
  initial_pose: [-1.0, 0.0, 0.0]
  wheel_slip_sigma: 0.002
vision:
  enabled: true
  rate_hz: 30
  sigma_xy: 0.005
  sigma_h: 0.02
  latency_s: 0.05
  drop_probability: 0.1
field: {x_min: -1.0, x_max: 7.0}
commands:
  - {t: 0.0, cmd: set_velocity, v: 0.2, angle: 0.0}
  - {t: 10.0, cmd: halt}
