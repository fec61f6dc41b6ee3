# Timing (§4.2): the real-time node at the chapter's periods, 52 ms control
# and 100 ms supervisor (the profile's defaults), driving field case 1 on the
# simulated robot. Run it in real time, not in lockstep:
#   diffctl run --script scenarios/chapter/timing.yaml --duration 60 --summary out/timing.json
# The chapter reports the period as "virtually equal to 52 ms"; the summary's
# timing.control period_ms statistics say how close this machine gets.
duration: 60.0
seed: 5
config: profiles/rac.yaml
controller: {period: 0.052}
supervisor: {period: 0.1}
plant:
  model: dynamic
commands:
  - {t: 0.0, cmd: set_trajectory, points: [[0.5, 0.25], [0.0, 0.5], [-0.5, 0.25], [0.0, 0.0, 0.0]]}
  - {t: 20.0, cmd: set_trajectory, points: [[0.5, 0.25], [0.0, 0.5], [-0.5, 0.25], [0.0, 0.0, 0.0]]}
  - {t: 40.0, cmd: set_trajectory, points: [[0.5, 0.25], [0.0, 0.5], [-0.5, 0.25], [0.0, 0.0, 0.0]]}
