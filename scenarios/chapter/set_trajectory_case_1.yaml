# setTrajectory, field case 1 (§5.2): a loop that comes back to the start.
# The chapter gives the case by its figure, not by coordinates; these four
# points make the same shape on the field: out to the right, up, back to the
# left and home, facing the way the robot started. Each leg is a set_point
# (turn in place, then a straight trapezoid), the last one decelerates.
duration: 20.0
seed: 5
config: profiles/rac.yaml
plant:
  model: dynamic
  initial_pose: [0.0, 0.0, 0.0]
  # A robot as built (docs/math.md §7.1): wheel radii off by ±0.2 %, the track by 1 %,
  # and a little slip; the bias filter learns them from the camera.
  wheel_radius_scale: [1.002, 0.998]
  track_width_scale: 1.01
  wheel_slip_sigma: 0.002
commands:
  - {t: 0.0, cmd: set_trajectory, points: [[0.5, 0.25], [0.0, 0.5], [-0.5, 0.25], [0.0, 0.0, 0.0]]}
