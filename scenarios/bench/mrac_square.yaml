# Tracking target: a 1 m square of set_trajectory points with
# headings at 0.5 m/s on robot R0 (profiles/r0.yaml, A_r = 4 m/s²), dynamic
# plant, MRAC, true pose to the controller (plant.perfect_state, as for the
# figure-eight). Targets: done in ≤ 10 s (the last arrival event), never more
# than 2 mm off the edges (max_cross_track_m), final error ≤ 2 mm, ≤ 0.02 rad.
#   build/bin/diffctl sim scenarios/bench/mrac_square.yaml
#   ... --set plant.perfect_state=false   (the EKF with the 3 mm camera)
duration: 12.0
seed: 1
config: profiles/r0.yaml
planner: {speed: 0.5}
plant:
  model: dynamic
  perfect_state: true
commands:
  - {t: 0, cmd: set_trajectory, points: [[1, 0, 1.5708], [1, 1, 3.14159], [0, 1, -1.5708], [0, 0, 0]]}
