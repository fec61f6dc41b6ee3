# set_point in the chapter's planner mode: the controller's reference jumps
# from one virtual point to the next as each is achieved (MATH.md §9), and the
# supervisor decides arrival; compare with planner.mode: ghost.
duration: 15.0
seed: 1
config: profiles/rac.yaml
planner: {mode: chapter}
plant:
  model: dynamic
  initial_pose: [-0.8, -0.4, 0.0]
commands:
  - {t: 0.0, cmd: set_point, x: 0.0, y: 0.0}
