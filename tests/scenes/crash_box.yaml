# Crash test scene: a 6 x 6 x 3 m room with the default station and IR bulb at its
# centre and a shelf-like box hanging at drone height between a start 0.7 m east of
# the station and the station itself, so that an ArPD rig's first motion (straight
# towards the light, at 1 m) runs into it.
description: >
  Crash test: room 6 x 6 x 3 m, station and IR bulb at the origin, a 0.2 x 0.6 x
  0.3 m box centred at (0.35, 0, 1.0) (faces x = 0.25 .. 0.45 m, y = -0.3 .. 0.3 m,
  z = 0.85 .. 1.15 m). It leaves the bulb in sight of a drone 0.7 m east at 1 m: the
  segment from the bulb to the drone passes x = 0.45 m at 0.67 m height, below it.
  Named start: east (0.7, 0, 1.0), the box face 0.25 m away.
room:
  min: [-3.0, -3.0, 0.0]
  max: [3.0, 3.0, 3.0]
boxes:
  - name: shelf
    center: [0.35, 0.0, 1.0]
    size: [0.2, 0.6, 0.3]
    reflectance: 0.5
station:
  position: [0.0, 0.0, 0.10]
emitters:
  - name: ir_bulb
    position: [0.0, 0.0, 0.05]
    radiant_power_w: 1.09  # W, the calibrated IR bulb (aira_drake.light.emitters)
    pattern: !PaperSource {name: ir_bulb}
starts:
  east: [0.7, 0.0, 1.0]
