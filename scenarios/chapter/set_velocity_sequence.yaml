# The chapter's sequence of setVelocity commands (§3.2.3): angle 0, then two
# at 1.3 rad, then halt. A change of direction above
# planner.turn_in_place_threshold stops, turns in place and goes on.
duration: 16.0
seed: 1
config: profiles/rac.yaml
plant:
  model: dynamic
commands:
  - {t: 0.0, cmd: set_velocity, v: 0.2, angle: 0.0}
  - {t: 4.0, cmd: set_velocity, v: 0.2, angle: 1.3}
  - {t: 8.0, cmd: set_velocity, v: 0.15, angle: 1.3}
  - {t: 12.0, cmd: halt}
