# scenes/outdoor.yaml, the overcast open ground, with the station's bulb switched at
# 1050 Hz (50 % duty; radiant_power_w stays the average power, so the DC chain reads
# the same light as outdoor.yaml's steady bulb). For the paper report's side-by-side of
# the DC chain and the lock-in receiver (issue 15; scenes/scenarios/lockin_overcast.yaml).
description: >
  scenes/outdoor.yaml (open ground, heavy overcast: 40 W/m^2 diffuse sky, ground
  albedo 0.2) with the station's bulb a 1050 Hz beacon.
station:
  position: [0.0, 0.0, 0.10]
  pad_size: [0.20, 0.25]
  glass_transmittance: 0.98
emitters:
  - name: ir_bulb
    position: [0.0, 0.0, 0.05]
    direction: [0.0, 0.0, 1.0]
    radiant_power_w: 1.09  # W, emitters.IR_BULB_RADIANT_POWER_W rounded
    pattern: !PaperSource {name: ir_bulb}
    spectrum: !IrBulbSpectrum {}
    modulation: !SquareWave {frequency_hz: 1050.0, duty: 0.5}
ambient:
  sun_irradiance_w_m2: 0.0  # overcast: no beam
  sky_irradiance_w_m2: 40.0  # W/m^2 on the horizontal
  ground_albedo: 0.2  # bare soil / weathered concrete, broadband
starts:
  three_m: [3.0, 0.0, 1.1]
  six_m: [0.0, 6.0, 1.0]
