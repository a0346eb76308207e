# Open ground with the landing station and a second IR source, a lamp 3 m away on the
# floor facing up (an IR flood lamp or a heater: the kind of light a room may switch
# on). Faults of kind !LampOn switch it on mid-flight (emitter index 1); without one it
# shines from the start.
description: Open ground, the default station and IR bulb, plus a lamp at x = 3 m.
station:
  position: [0.0, 0.0, 0.10]
emitters:
  - name: ir_bulb
    position: [0.0, 0.0, 0.05]
    radiant_power_w: 0.73  # the calibrated IR bulb (aira_drake.light.emitters)
    pattern: !PaperSource {name: ir_bulb}
  - name: lamp
    position: [3.0, 0.0, 0.05]
    radiant_power_w: 0.73  # as bright as the bulb: the worst case of a look-alike
    pattern: !Lambertian {order: 1}
