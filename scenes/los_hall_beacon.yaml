# scenes/los_hall.yaml, the default hall, with the station's bulb switched at 1050 Hz
# (50 % duty; radiant_power_w stays the average power: the DC chain reads the same light
# as los_hall.yaml's steady bulb). For the paper report's DC-against-lock-in rows
# (issue 15; scenes/scenarios/lockin_hall.yaml).
description: >
  Indoor hall, 30 x 30 x 3 m, ordinary reflectances (floor 0.3, walls 0.6,
  ceiling 0.8). Landing station (20 x 25 cm anti-reflective glass, 10 cm above the
  floor) at the origin with the IR bulb 5 cm beneath the glass, switched at 1050 Hz.
room:
  min: [-15.0, -15.0, 0.0]
  max: [15.0, 15.0, 3.0]
  reflectance: {floor: 0.3, ceiling: 0.8, walls: 0.6}
station:
  position: [0.0, 0.0, 0.10]
  pad_size: [0.20, 0.25]
  glass_transmittance: 0.98
emitters:
  - name: ir_bulb
    position: [0.0, 0.0, 0.05]
    direction: [0.0, 0.0, 1.0]
    radiant_power_w: 1.09  # W, emitters.IR_BULB_RADIANT_POWER_W (1.0899) rounded: 1 LSB at 40 m behind the default filters
    pattern: !PaperSource {name: ir_bulb}
    modulation: !SquareWave {frequency_hz: 1050.0, duty: 0.5}
starts:
  near_0_5m: [0.5, 0.0, 1.1]
  near_0_8m: [0.8, 0.0, 1.1]
  one_m: [1.0, 0.0, 1.1]
  three_m: [3.0, 0.0, 1.1]
  six_m: [0.0, 6.0, 1.0]
  ten_m: [-7.07, -7.07, 1.2]
