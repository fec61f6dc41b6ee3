# setTrajectory, field case 2 (§5.2): a path across the field to its far
# right. The chapter gives the case by its figure, not by coordinates; these
# points make the same shape: from the left half, a zig-zag of three legs to
# the right-hand end, arriving facing along the field.
duration: 20.0
seed: 6
config: profiles/rac.yaml
plant:
  model: dynamic
  initial_pose: [-1.0, 0.0, 0.0]
  # A robot as built (docs/math.md §7.1): wheel radii off by ±0.2 %, the track by 1 %,
  # and a little slip; the bias filter learns them from the camera.
  wheel_radius_scale: [1.002, 0.998]
  track_width_scale: 1.01
  wheel_slip_sigma: 0.002
commands:
  - {t: 0.0, cmd: set_trajectory, points: [[-0.4, 0.3], [0.3, -0.2], [1.1, 0.1, 0.0]]}
