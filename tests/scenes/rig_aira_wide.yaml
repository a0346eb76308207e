# An AIRA layout that no shipped rig has, for the test that a rig written only in YAML
# flies: the motorized photodiode at the front, 5 cm out, and the two downward ones
# wider apart (6 cm out, 150 deg either side of it), 2.5 cm below the centre of mass.
name: aira_wide
law: aira
mounts:
  - {name: tilting, p_BP: [0.05, 0.0, -0.025], motorized: true}
  - {name: port, p_BP: [-0.051961524227066, 0.03, -0.025], n_B: [0.0, 0.0, -1.0]}
  - {name: starboard, p_BP: [-0.051961524227066, -0.03, -0.025], n_B: [0.0, 0.0, -1.0]}
