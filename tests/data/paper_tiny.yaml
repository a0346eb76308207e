# A tiny paper grid for the end-to-end test (tests/paper/test_paper_pipeline.py): every stage
# and figure runs, on one or two episodes per experiment (~1 minute on 2 cores).
name: tiny
scene: scenes/los_hall.yaml
reflection_bounces: 3   # LOS episodes: the hall's reflections (0: direct light only)
workers: 2
light_field:
  sources: [ir_bulb, vcsel_lens1]
  rig: arpd6
  grid: {height_m: 1.1, max_m: 0.8, points_per_side: 1}
  seeds: [0]
  duration_s: 30.0
  examples: 1
num_pd:
  rigs: [arpd3, arpd16]
  grid: {height_m: 1.1, max_m: 0.6, points_per_side: 1}
  seeds: [0]
  duration_s: 30.0
  examples: 1
tilt: {height_m: 1.0, distances_m: [0.5, 2.0], tilt_step_deg: 5.0, best_tilt_step_m: 0.25,
       best_tilt_max_m: 12.0}
yaw: {height_m: 1.2, distances_m: [0.5, 3.0], range_distances_m: [0.3, 1.0, 3.0], trials: 5}
directions: {height_m: 1.0, extent_m: 1.0, points_per_side: 3, trials: 2,
             rigs: [arpd3], camera_rigs: [apriltag]}
los:
  rigs: [arpd3, aira]
  distances_m: [0.5]
  heights_m: [1.0]
  bearings_per_point: 1
  seeds: [0]
  duration_s: 60.0
range:
  rigs: [arpd6, aira]
  height_m: 1.0
  distances_m: [0.6, 2.0]
  trials: 1
  duration_s: 60.0
  reliable_fraction: 0.8
nlos:
  rig: aira
  reflection_bounces: 3
  duration_s: 60.0
  examples_per_env: 1
  envs:
    - {scene: scenes/nlos_env4.yaml, starts: [front_of_door], seeds: [0]}
beyond:
  duration_s: 6.0   # short: the table is drawn, whatever the outcomes
  range_height_m: 1.0
  range_scenarios: [scenes/scenarios/lockin_sun.yaml]
  cases:
    - {name: full sun, scenario: scenes/scenarios/lockin_sun.yaml, starts: [six_m], seeds: [1]}
