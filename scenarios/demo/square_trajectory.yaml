# A 1 m square of set_points: each leg is an in-place heading trapezoid, then
# a line trapezoid that reaches the corner with v_r = 0 exactly (docs/math.md §10
# P2); the last point also asks for the final heading.
duration: 40.0
seed: 1
config: profiles/rac.yaml
plant:
  model: dynamic
commands:
  - {t: 0.0, cmd: set_trajectory, points: [[1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0, 0.0]]}
