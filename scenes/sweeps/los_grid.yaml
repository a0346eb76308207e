# A small line-of-sight grid: 4 rigs x 3 starts x 2 headings x 2 seeds = 48 episodes in
# the hall, with its diffuse reflections (3 bounces, the scenario default; set
# `reflection_bounces: 0` in the scenario for direct light only). The first run
# precomputes the hall's reflections (about a minute, cached in .cache/reflections).
#   python scripts/sweep.py scenes/sweeps/los_grid.yaml --out results/los_grid.csv
# Any field of aira_drake.evaluation.sweep_spec.SweepSpec may be set; paths are relative
# to this file.
scenario_file: ../scenarios/default_landing.yaml   # vehicle, rates, sensor parameters
rigs: [aira, mpd, spd, arpd3]
start_names: [one_m, three_m, six_m]   # named starts of los_hall.yaml
start_yaws_deg: [0.0, 120.0]
seeds: 2
sweep_seed: 2026
