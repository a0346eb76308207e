# AIRA, the paper's rig: one motorized photodiode at the front and two fixed downward
# ones, the three on an equilateral triangle 4 cm from the centre ("Three PDs are placed
# 4cm from the center of the drone as equilateral triangle"). The shipped rig `aira`
# (aira_drake/guidance/rigs.py), within the 2e-17 m rounding of the decimals written
# here. Copy this file to describe your own layout: `rig: my_rig.yaml` in a scenario,
# or `scripts/land.py --rig my_rig.yaml`.
#
# Body frame B: x forward, y left, z up, origin at the centre of mass; metres.
# p_BP: the photodiode's position. n_B: a fixed photodiode's unit normal.
# motorized: the photodiode rides the tilt servo. Its normal then turns in the
#   vertical plane through the centre and its mount, from outwards (tilt 0, the paper's
#   "side facing") to straight down (90 deg); its n_B is not used.
# law: the guidance law that flies the rig: aira | arpd | mpd | spd.
#   aira: exactly one motorized PD and at least two fixed ones facing down.
#   arpd: at least two fixed PDs facing down (within 30 deg of [0, 0, -1]).
#   mpd: one motorized PD. spd: one fixed PD.
# The PDs sit 2 cm below the centre of mass (the board under the frame).
name: aira
law: aira
mounts:
  - {name: motorized_front, p_BP: [0.04, 0.0, -0.02], motorized: true}
  - {name: down_left, p_BP: [-0.02, 0.034641016151377546, -0.02], n_B: [0.0, 0.0, -1.0]}
  - {name: down_right, p_BP: [-0.02, -0.034641016151377546, -0.02], n_B: [0.0, 0.0, -1.0]}
