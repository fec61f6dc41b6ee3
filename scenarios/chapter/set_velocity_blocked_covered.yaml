# setVelocity 0.3 m/s at angle 0 (§3.2.2), with the chapter's two
# disturbances one after the other:
# - from 2 s to 3 s the left wheel is held still: the robot pivots about it,
#   the encoders report it truly, and once the wheel is free the law brings
#   the robot back onto its line (the ghost waits on its leash meanwhile);
# - from 5 s to 8 s the colour code is covered: the camera sees nothing and
#   the estimate runs on odometry alone (the chapter's "Kalman bypass"); when
#   the code is uncovered the first fix is accepted and the estimate snaps
#   back onto the truth.
# Then halt at 13 s: the robot stops within its braking distance.
duration: 15.0
seed: 4
config: profiles/rac.yaml
plant:
  model: dynamic
  initial_pose: [-1.5, 0.0, 0.0]
  wheel_radius_scale: [1.002, 0.998]
  wheel_slip_sigma: 0.002
vision: {enabled: true, rate_hz: 30, sigma_xy: 0.003, sigma_h: 0.01}
commands:
  - {t: 0.0, cmd: set_velocity, v: 0.3, angle: 0.0}
  - {t: 13.0, cmd: halt}
events:
  - {t: 2.0, duration: 1.0, event: block_wheel, wheel: left}
  - {t: 5.0, duration: 3.0, event: vision_blackout}
