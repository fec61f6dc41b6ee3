# A 1 m square of set_trajectory points at 0.5 m/s on robot R0 (profiles/r0.yaml),
# for the three processes on loopback of docs/camera.md: the motor board
# (`diffctl board-emu --truth`), the overhead camera (`diffctl camera`) and the
# controller (`diffctl run --board ... --set pose_source.type=ssl_vision`).
# In lockstep it runs on the simulated robot and its camera:
#   build/bin/diffctl sim scenarios/demo/square_camera.yaml
duration: 14.0
seed: 1
config: profiles/r0.yaml
planner: {speed: 0.5}
plant:
  model: dynamic
commands:
  - {t: 0.5, cmd: set_trajectory, points: [[1, 0, 1.5708], [1, 1, 3.14159], [0, 1, -1.5708], [0, 0, 0]]}
