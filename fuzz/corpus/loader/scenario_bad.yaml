duration: -1
seed: abc
speed: 3
controller: {kx: [1, 2], bogus: 1}
commands:
  - {t: 0.0, cmd: set_velocity, v: .nan, angle: 0.0}
  - {t: 1.0, cmd: fly}
  - [1, 2]
events: {t: 1}
