# setPoint to (0, 0) (§3.2.1) in the chapter's planner mode: the reference
# jumps from one virtual point to the next as each is achieved (docs/math.md §9),
# the supervisor decides arrival within d_arr = 16 mm, and the robot then
# holds at the target. The chapter blames the pull of the power cable for its
# 1–2 cm error at the target: here the cable pulls back along the path with
# 0.02 N (a 2 g weight) for the whole run. In hold the chapter's law resists a
# steady force F along the heading only through K_x x_e, so the robot settles
# F/((K_v + θ₂) K_x) short of the target; this file keeps that law
# (controller.hold_integral: 0). diffctl's default adds an integral of x_e in
# hold, which draws the robot back onto the target:
#   --set controller.hold_integral=auto
# Without the cable: --set 'events=[]'. docs/results.md runs all of them, and
# ghost mode beside it.
duration: 30.0
seed: 1
config: profiles/rac.yaml
controller: {hold_integral: 0}
planner: {mode: chapter}
plant:
  model: dynamic
  initial_pose: [-0.8, -0.4, 0.0]
commands:
  - {t: 0.0, cmd: set_point, x: 0.0, y: 0.0}
events:
  - {t: 0.0, duration: 30.0, event: push, force: [-0.0179, -0.0089]}  # [N] 0.02 N towards the start
