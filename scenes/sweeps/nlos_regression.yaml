# Issue 11's NLOS acceptance sweep: every named start of the paper's environments 1, 2,
# 4 and 5, AIRA rig, default scenario (reflections on, K = 3), 10 seeds each. A start
# passes when it lands in at least 9 of its 10 seeds and never crashes. env3 is left
# out: the paper's AIRA failed there (no light reaches its starts before the second
# bounce).
#   python scripts/sweep.py scenes/sweeps/nlos_regression.yaml --out results/nlos_regression.csv
scenario:
  scene_file: ../nlos_env1.yaml   # replaced by each entry of `scenes`
  rig: aira
  duration_s: 150.0
scenes: [../nlos_env1.yaml, ../nlos_env2.yaml, ../nlos_env4.yaml, ../nlos_env5.yaml]
all_named_starts: true
seeds: 10
sweep_seed: 2026
