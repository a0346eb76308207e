# aira3d against aira through env4's door: the starts from which the bulb comes into
# sight below on the way, 3 seeds each, 18 episodes. The table is in docs/guidance.md.
#   python scripts/sweep.py scenes/sweeps/aira3d_nlos.yaml --out results/aira3d_nlos.csv
scenario:
  scene_file: ../nlos_env4.yaml
  duration_s: 150.0   # s, as the NLOS regression
rigs: [aira, aira3d]
start_names: [south, beside_door, front_of_door]
seeds: 3
sweep_seed: 2026
