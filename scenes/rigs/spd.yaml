# SPD, the paper's baseline with one fixed off-centre photodiode, 4 cm forward, tilted
# 45 deg down (aira_drake/guidance/rigs.py make_rig explains the tilt). The conventions
# are explained in aira.yaml.
name: spd
law: spd
mounts:
  - {name: fixed_front, p_BP: [0.04, 0.0, -0.02], n_B: [0.7071067811865476, 0.0, -0.7071067811865475]}
