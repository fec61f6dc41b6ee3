#set controller.adaptive=false
#set plant.mass_scale=1.5
#set limits.v_max=0.4
duration: 5
commands:
  - {t: 0.0, cmd: set_point, x: 0.5, y: 0.0}
