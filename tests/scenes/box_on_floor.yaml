# A small room with one box on the floor: a test scene for the light transport against
# Mitsuba 3 (tests/core/test_light_vs_mitsuba.py, tests/data/mitsuba/box_on_floor.json).
# Units: metres, degrees. Plan view (x east, y north; not to scale):
#
#   y=5 +-----------------------------+
#       |                             |
#       |        [S]        [box]     |   box 1 m wide, 1 m tall
#       |                             |
#   y=0 +-----------------------------+
#       x=0                          x=6
description: >
  A 6 x 5 x 3 m room (floor 0.3, walls 0.6, ceiling 0.8: ordinary indoor values) with
  a 1 x 1 x 1 m box of reflectance 0.5 on the floor, its centre 2 m east of the
  station. The default station (20 x 25 cm glass, top 10 cm above the floor) at
  (2.0, 2.5) with a plain 1 W m = 1 Lambertian source 5 cm beneath the glass, pointing
  up: the box's far side and the floor behind it get no direct light.
room:
  min: [0.0, 0.0, 0.0]
  max: [6.0, 5.0, 3.0]
  reflectance: {floor: 0.3, ceiling: 0.8, walls: 0.6}
boxes:
  # Runs 5 cm into the floor (no coplanar faces); top at 1.0 m.
  - name: box
    center: [4.0, 2.5, 0.475]
    size: [1.0, 1.0, 1.05]
    reflectance: 0.5
station:
  position: [2.0, 2.5, 0.10]
emitters:
  - name: lambertian_1w
    position: [2.0, 2.5, 0.05]
    direction: [0.0, 0.0, 1.0]
    radiant_power_w: 1.0  # W, a unit source: irradiances read per watt
    pattern: !Lambertian {order: 1}
