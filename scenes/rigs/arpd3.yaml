# ArPD3: three fixed downward photodiodes evenly on a 4 cm circle, the first at the
# front (any N >= 2 is the shipped rig `arpdN`). The conventions are explained in
# aira.yaml.
name: arpd3
law: arpd
mounts:
  - {name: down_0, p_BP: [0.04, 0.0, -0.02], n_B: [0.0, 0.0, -1.0]}
  - {name: down_1, p_BP: [-0.02, 0.034641016151377546, -0.02], n_B: [0.0, 0.0, -1.0]}
  - {name: down_2, p_BP: [-0.02, -0.034641016151377546, -0.02], n_B: [0.0, 0.0, -1.0]}
