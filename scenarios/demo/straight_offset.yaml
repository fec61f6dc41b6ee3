# A straight line with an offset: the robot starts 5 cm left of the path and
# 0.1 rad off its direction; the tracking law pulls it onto the line
# (docs/math.md §2: ω_n = |v_r|√K_y, ζ = K_h / (2|v_r|√K_y)).
duration: 20.0
seed: 1
config: profiles/rac.yaml
plant:
  model: dynamic
  initial_pose: [-1.5, 0.05, 0.1]
commands:
  - {t: 0.0, cmd: follow_path, v: 0.2, points: [[-1.5, 0.0], [2.0, 0.0]]}
