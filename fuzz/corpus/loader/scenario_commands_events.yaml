duration: 30.0
seed: 7
commands:
  - {t: 0.0, cmd: set_velocity, v: 0.3, angle: 0.0, w: 0.1, frame: robot}
  - {t: 1.0, cmd: set_angular_velocity, w: 1.5}
  - {t: 2.0, cmd: set_point, x: 1.0, y: 0.5, h: 1.57, tolerance: 0.02}
  - {t: 3.0, cmd: set_trajectory, points: [[0, 0], [1, 0, 0.5]], tolerances: [0.01, 0.02]}
  - {t: 4.0, cmd: follow_path, v: 0.2, points: [[0, 0], [1, 0], [1, 1]]}
  - {t: 12.0, cmd: halt}
events:
  - {t: 4.0, duration: 2.0, event: vision_blackout}
  - {t: 6.0, duration: 1.0, event: block_wheel, wheel: left}
  - {t: 8.0, event: kidnap, pose: [1.0, 0.5, 0.0]}
  - {t: 9.0, event: vision_outlier, offset: [0.5, 0.0, 0.0]}
  - {t: 10.0, duration: 2.0, event: push, force: [0.0, 0.2]}
