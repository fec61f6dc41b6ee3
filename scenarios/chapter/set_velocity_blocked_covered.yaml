# set_velocity 0.3 m/s at angle 0 with the colour code covered (§3.2.2): for
# 4 s the camera sees nothing and the estimate runs on odometry alone (the
# "Kalman bypass"); when the code is uncovered the first fix is accepted and
# the estimate snaps back. The chapter's blocked left wheel needs the dynamic
# plant (issue 4).
duration: 8.0
seed: 4
config: profiles/rac.yaml
plant:
  model: kinematic
  initial_pose: [-1.2, 0.0, 0.0]
  wheel_radius_scale: [1.002, 0.998]
  wheel_slip_sigma: 0.002
vision: {enabled: true, rate_hz: 30, sigma_xy: 0.003, sigma_h: 0.01}
commands:
  - {t: 0.0, cmd: set_velocity, v: 0.3, angle: 0.0}
  - {t: 7.5, cmd: halt}
events:
  - {t: 2.0, duration: 4.0, event: vision_blackout}
