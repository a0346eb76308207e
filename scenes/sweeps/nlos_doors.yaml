# NLOS: the paper's five environments from every named start of each, AIRA rig, 3 reflection
# bounces (the NLOS scenes need reflected light), 3 seeds each.
#   python scripts/sweep.py scenes/sweeps/nlos_doors.yaml --out results/nlos.csv
# The first run on a scene precomputes its reflections (seconds to a minute, cached).
scenario:
  scene_file: ../nlos_env1.yaml   # replaced by each entry of `scenes`
  rig: aira
  reflection_bounces: 3   # the default, spelled out: the openings are lit by reflections
  duration_s: 150.0
scenes: [../nlos_env1.yaml, ../nlos_env2.yaml, ../nlos_env3.yaml, ../nlos_env4.yaml,
         ../nlos_env5.yaml]
all_named_starts: true
seeds: 3
sweep_seed: 2026
