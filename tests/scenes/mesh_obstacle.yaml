# A small room with one mesh obstacle, a low-poly ball hanging in the air: a test
# scene for the light transport against Mitsuba 3 (tests/core/test_light_vs_mitsuba.py,
# tests/data/mitsuba/mesh_obstacle.json).
# Units: metres, degrees. Side view (x east, z up; not to scale):
#
#   z=3 +-----------------------------+
#       |              ( ball )       |   ball: radius 0.6 m, centre 1.0 m high
#       |     [S]                     |
#   z=0 +-----------------------------+
#       x=0                          x=6
description: >
  A 6 x 5 x 3 m room (floor 0.3, walls 0.6, ceiling 0.8: ordinary indoor values) with
  a ball of reflectance 0.5 hanging in the air: icosphere.obj (80 flat faces, unit
  radius) scaled to 0.6 m, its centre at (3.5, 2.5, 1.0), 1.5 m east of the station
  and 0.4 m above the floor. The default station (20 x 25 cm glass, top 10 cm above
  the floor) at (2.0, 2.5) with a plain 1 W m = 1 Lambertian source 5 cm beneath the
  glass, pointing up: the ball's top and the ceiling and wall beyond it lie in its
  shadow.
room:
  min: [0.0, 0.0, 0.0]
  max: [6.0, 5.0, 3.0]
  reflectance: {floor: 0.3, ceiling: 0.8, walls: 0.6}
meshes:
  - name: ball
    file: icosphere.obj
    position: [3.5, 2.5, 1.0]
    scale: 0.6  # m per unit of the file: a 0.6 m radius
    reflectance: 0.5
station:
  position: [2.0, 2.5, 0.10]
emitters:
  - name: lambertian_1w
    position: [2.0, 2.5, 0.05]
    direction: [0.0, 0.0, 1.0]
    radiant_power_w: 1.0  # W, a unit source: irradiances read per watt
    pattern: !Lambertian {order: 1}
