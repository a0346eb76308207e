# NLOS environment 3 of the AIRA paper (section "Non Line of Sight Evaluation", figure
# "nlos_eval", env 3): the station behind an obstacle, complete NLOS.
# Units: metres, degrees. Plan view (x east, y north; not to scale):
#
#   y=6 +--------------------------------------------+
#       |  north_west        north                    |
#   y=2.4 |##############################|               |   ### full-height shelving
#   y=2 |                        ##|     |  exit       |
#       |       [S]              ##| ch. ##            |
#   y=0.8|                        ##| ##               |   east
#   y=0 +------------------------mouth--##-------------+
#       x=0                      x=3  3.4 4.2 4.6      x=9
description: >
  Paper NLOS env 3, the landing station behind an obstacle, "completely non line of
  sight of any light path emitting from the landing station" (the paper's AIRA failed
  here). A 9 x 6 x 3 m room. The station (20 x 25 cm glass, IR bulb 5 cm beneath)
  stands at (1.5, 1.0) in a 3 x 2 m nook in the south-west corner, closed by
  full-height shelving 0.4 m deep: a run along y = 2.0 .. 2.4 m from the west wall to
  x = 4.6 m, and a return along x = 3.0 .. 3.4 m from y = 0.8 m to the first run. The
  nook's only gap is its 0.8 m mouth at the south end of the return (y = 0 .. 0.8 m),
  and it faces a 0.4 m deep, full-height cabinet (x = 4.2 .. 4.6 m, y = 0 .. 1.4 m)
  0.8 m away: a light trap. The channel between return and cabinet leads out
  through a 0.6 m gap (x = 4.2 .. 4.6 m, y = 1.4 .. 2.0 m) into the room. So the bulb
  lights only the nook, the mouth, the cabinet's west face and the channel's south
  end, and the starts see none of those: no direct path from the bulb to any start,
  and no single-bounce path either (every surface point the bulb sees directly is
  hidden from every start; tests/core/test_nlos_scenes.py checks both on a dense sample of
  the surfaces). Light reaches the starts only after two or more reflections. Starts,
  1.1 m high: north_west (1.5, 4.5), north (4.0, 4.5), east (7.5, 1.0). Not every
  place in the room is that dark: a band running north-east from the exit gap (from
  about (5, 2.5) to (8, 5.5)) looks through it onto the lit floor and ceiling of the
  channel; the starts keep at least 2 m from it. The paper
  gives no dimensions for this environment. Reflectances: floor 0.3, walls 0.6,
  ceiling 0.8 (ordinary indoor values), shelving and cabinet 0.5 (painted wood).
room:
  min: [0.0, 0.0, 0.0]
  max: [9.0, 6.0, 3.0]
  reflectance: {floor: 0.3, ceiling: 0.8, walls: 0.6}
boxes:
  # Everything runs 5 cm into the room's walls, floor and ceiling, and the return 5 cm
  # into the run, so that no face is coplanar with another.
  - name: shelving_run
    center: [2.275, 2.2, 1.5]
    size: [4.65, 0.40, 3.10]
    reflectance: 0.5
  - name: shelving_return
    center: [3.2, 1.425, 1.5]
    size: [0.40, 1.25, 3.10]
    reflectance: 0.5
  - name: cabinet
    center: [4.4, 0.675, 1.5]
    size: [0.40, 1.45, 3.10]
    reflectance: 0.5
station:
  position: [1.5, 1.0, 0.10]
  pad_size: [0.20, 0.25]
  glass_transmittance: 0.98
emitters:
  - name: ir_bulb
    position: [1.5, 1.0, 0.05]
    direction: [0.0, 0.0, 1.0]
    radiant_power_w: 1.09  # W, emitters.IR_BULB_RADIANT_POWER_W (1.0899) rounded: 1 LSB at 40 m behind the default filters
    pattern: !PaperSource {name: ir_bulb}
starts:
  north_west: [1.5, 4.5, 1.1]
  north: [4.0, 4.5, 1.1]
  east: [7.5, 1.0, 1.1]
