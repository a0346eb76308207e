# Open ground, no walls: the landing station and its IR bulb on a floor that
# extends without end (tests of range and loss of signal).
description: Open ground with the default station and IR bulb, no enclosure.
station:
  position: [0.0, 0.0, 0.10]
emitters:
  - name: ir_bulb
    position: [0.0, 0.0, 0.05]
    radiant_power_w: 1.09  # the calibrated IR bulb (aira_drake.light.emitters)
    pattern: !PaperSource {name: ir_bulb}
