# The chapter's sequence of setVelocity commands (§3.2.3): angle 0, then two
# at 1.3 rad, then halt. A change of direction above
# planner.turn_in_place_threshold stops, turns in place and goes on.
duration: 16.0
seed: 1
config: profiles/rac.yaml
plant:
  model: dynamic
  # A robot as built (docs/math.md §7.1): wheel radii off by ±0.2 %, the track by 1 %,
  # and a little slip; the bias filter learns them from the camera.
  wheel_radius_scale: [1.002, 0.998]
  track_width_scale: 1.01
  wheel_slip_sigma: 0.002
commands:
  - {t: 0.0, cmd: set_velocity, v: 0.2, angle: 0.0}
  - {t: 4.0, cmd: set_velocity, v: 0.2, angle: 1.3}
  - {t: 8.0, cmd: set_velocity, v: 0.15, angle: 1.3}
  - {t: 12.0, cmd: halt}
