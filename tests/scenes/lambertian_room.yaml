# Test scene: a closed-form source. A generalised Lambertian emitter (order 2, 0.5 W)
# 5 cm under a station glass of transmittance 0.95, in a 10 x 10 x 3 m room.
description: Lambertian order-2 test source under a 0.95 glass pad, 10 x 10 x 3 m room.
room:
  min: [-5.0, -5.0, 0.0]
  max: [5.0, 5.0, 3.0]
station:
  position: [0.0, 0.0, 0.10]
  pad_size: [0.20, 0.25]
  glass_transmittance: 0.95
emitters:
  - name: test_led
    position: [0.0, 0.0, 0.05]
    direction: [0.0, 0.0, 1.0]
    radiant_power_w: 0.5
    pattern: !Lambertian {order: 2}
