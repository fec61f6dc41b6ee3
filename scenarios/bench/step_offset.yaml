# Gain-design target: a straight follow_path at 0.3 m/s on robot R0
# (profiles/r0.yaml, 10 ms control) from 10 cm beside the line, heading
# 0.3 rad further away from it, on the ideal plant (the commanded v, ω applied
# exactly) with the true pose. Default (auto) gains: on the ideal plant
# ω_n = 0.12/T_c = 12 rad/s, ζ = 1, K_x = 0.6/T_c = 60 1/s (docs/tuning.md).
# Targets: settles (|y| ≤ 5 mm, |h| ≤ 0.05 rad) within 0.6 s, ≤ 1 mm
# overshoot, ≤ 9.8 mm RMS lateral error over the 20 s.
#   build/bin/diffctl sim scenarios/bench/step_offset.yaml
#   build/bin/diffctl tune --scenario scenarios/bench/step_offset.yaml
duration: 20.0
seed: 1
config: profiles/r0.yaml
field: {x_min: -1.0, x_max: 7.0}
plant:
  model: kinematic
  perfect_state: true
  initial_pose: [0.0, 0.1, 0.3]
commands:
  - {t: 0.0, cmd: follow_path, v: 0.3, points: [[0.0, 0.0], [7.0, 0.0]]}
