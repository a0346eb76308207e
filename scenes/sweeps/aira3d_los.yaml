# aira3d (descending along the approach) against aira on the same line-of-sight grid:
# 6 distances x 4 bearings at 1.1 m in the hall and 2 x 4 at 2 m, 2 seeds each, 128
# episodes, the realistic defaults and the hall's reflections. The table is in docs/guidance.md.
#   python scripts/sweep.py scenes/sweeps/aira3d_los.yaml --out results/aira3d_los.csv
scenario:
  scene_file: ../los_hall.yaml
rigs: [aira, aira3d]
starts:
  - [0.940, 0.342, 1.1]   # 1 m, 20 deg
  - [-0.342, 0.940, 1.1]   # 1 m, 110 deg
  - [-0.940, -0.342, 1.1]   # 1 m, 200 deg
  - [0.342, -0.940, 1.1]   # 1 m, 290 deg
  - [1.879, 0.684, 1.1]   # 2 m, 20 deg
  - [-0.684, 1.879, 1.1]   # 2 m, 110 deg
  - [-1.879, -0.684, 1.1]   # 2 m, 200 deg
  - [0.684, -1.879, 1.1]   # 2 m, 290 deg
  - [2.819, 1.026, 1.1]   # 3 m, 20 deg
  - [-1.026, 2.819, 1.1]   # 3 m, 110 deg
  - [-2.819, -1.026, 1.1]   # 3 m, 200 deg
  - [1.026, -2.819, 1.1]   # 3 m, 290 deg
  - [4.229, 1.539, 1.1]   # 4.5 m, 20 deg
  - [-1.539, 4.229, 1.1]   # 4.5 m, 110 deg
  - [-4.229, -1.539, 1.1]   # 4.5 m, 200 deg
  - [1.539, -4.229, 1.1]   # 4.5 m, 290 deg
  - [5.638, 2.052, 1.1]   # 6 m, 20 deg
  - [-2.052, 5.638, 1.1]   # 6 m, 110 deg
  - [-5.638, -2.052, 1.1]   # 6 m, 200 deg
  - [2.052, -5.638, 1.1]   # 6 m, 290 deg
  - [7.518, 2.736, 1.1]   # 8 m, 20 deg
  - [-2.736, 7.518, 1.1]   # 8 m, 110 deg
  - [-7.518, -2.736, 1.1]   # 8 m, 200 deg
  - [2.736, -7.518, 1.1]   # 8 m, 290 deg
  - [1.268, 2.719, 2.0]   # 3 m, 65 deg, 2 m up
  - [-2.719, 1.268, 2.0]   # 3 m, 155 deg, 2 m up
  - [-1.268, -2.719, 2.0]   # 3 m, 245 deg, 2 m up
  - [2.719, -1.268, 2.0]   # 3 m, 335 deg, 2 m up
  - [2.536, 5.438, 2.0]   # 6 m, 65 deg, 2 m up
  - [-5.438, 2.536, 2.0]   # 6 m, 155 deg, 2 m up
  - [-2.536, -5.438, 2.0]   # 6 m, 245 deg, 2 m up
  - [5.438, -2.536, 2.0]   # 6 m, 335 deg, 2 m up
start_yaws_deg: [0.0]
seeds: 2
sweep_seed: 2026
