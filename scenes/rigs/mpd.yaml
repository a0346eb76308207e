# MPD, the paper's baseline with one motorized off-centre photodiode, 4 cm forward and
# 2 cm below the centre of mass. The conventions are explained in aira.yaml.
name: mpd
law: mpd
mounts:
  - {name: motorized_front, p_BP: [0.04, 0.0, -0.02], motorized: true}
