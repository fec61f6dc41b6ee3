# The chapter's Kalman filter simulation 3 (§3.1.7.3): the robot drives
# straight at heading h = pi/2 while the 3-state filter of docs/math.md §7 fuses
# odometry with the overhead camera, with the variances of docs/math.md §7:
# camera R_v = diag(0.005², 0.005², 0.02²), odometry Σ_u = diag(k_d|d_j| + σ₀²)
# with k_d = 1e-4 m, σ₀ = 1e-4 m. Compare ekf.model: bias (the default).
duration: 12.0
seed: 3
config: profiles/rac.yaml
ekf:
  model: pose
  slip_k: 0.0
  odometry_k: 1.0e-4
  odometry_sigma0: 1.0e-4
  vision_sigma_xy: 0.005
  vision_sigma_h: 0.02
plant:
  model: kinematic
  initial_pose: [0.0, -1.0, 1.570796]
  wheel_slip_sigma: 0.002
vision:
  enabled: true
  rate_hz: 30
  sigma_xy: 0.005
  sigma_h: 0.02
commands:
  - {t: 0.0, cmd: set_velocity, v: 0.2, angle: 1.570796}
  - {t: 10.0, cmd: halt}
