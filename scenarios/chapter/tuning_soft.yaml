# The chapter's tuning study (§5.1), the soft controller: K_x = 0.1 1/s,
# K_y = 90 1/m², K_h = 2.4 1/s in SI (docs/math.md §2 converts the chapter's mixed
# mm and m/s units; ζ = 0.63 at 0.2 m/s), at the chapter's 0.2 m/s and in its
# planner mode, so that x_e shows the saw-tooth of its figures 12–13 (the
# reference jumps 5 cm ahead each time a virtual point is achieved).
# The robot starts 0.3 rad off the line to (1, 0) and its wheels differ by
# 2 % in radius (1 % each way; the chapter does not give its robot's
# asymmetry): the inner loop's turn rate then carries a bias, which the
# kinematic law cancels with a standing lateral error y_e ≈ bias/(K_y v_r),
# so a harder K_y holds the line closer. The chapter's controller measured
# its speeds with the nominal geometry, and so does this file
# (controller.calibrated_speeds: false); diffctl's default takes the bias
# filter's calibration instead, which removes most of that standing error.
# docs/results.md runs both, and ghost mode (--set planner.mode=ghost).
duration: 14.0
seed: 1
config: profiles/rac.yaml
controller: {calibrated_speeds: false, gains: manual, kx: 0.1, ky: 90, kh: 2.4}
planner: {mode: chapter, speed: 0.2}
plant:
  model: dynamic
  initial_pose: [-1.0, 0.0, 0.3]
  wheel_radius_scale: [1.01, 0.99]
commands:
  - {t: 0.0, cmd: set_point, x: 1.0, y: 0.0}
