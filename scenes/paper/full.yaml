# The full paper grid (make paper): target at most 2 hours on 2 cores.
# Schema: aira_drake/evaluation/paper/grids.py (PaperGrid); paths relative to the repository root.
name: full
scene: scenes/los_hall.yaml
reflection_bounces: 3   # LOS episodes: the hall's reflections (0: direct light only)
workers: 2
light_field:   # figure 1: 12 x 12 starts in one quadrant, 4 sources, ArPD6
  sources: [ir_bulb, vcsel_no_lens, vcsel_lens1, vcsel_lens2]
  rig: arpd6
  grid: {height_m: 1.1, max_m: 1.2, points_per_side: 12}
  seeds: [0]
  duration_s: 60.0
  examples: 4
num_pd:        # figure 2
  rigs: [arpd3, arpd4, arpd6, arpd8, arpd16]
  grid: {height_m: 1.1, max_m: 1.2, points_per_side: 12}
  seeds: [0]
  duration_s: 60.0
  examples: 4
tilt: {height_m: 1.0, distances_m: [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0], tilt_step_deg: 1.0}
yaw: {height_m: 1.2, trials: 50}
directions: {height_m: 1.0, extent_m: 1.5, points_per_side: 13, trials: 20,
             rigs: [arpd3, arpd6], camera_rigs: [apriltag]}
los:           # figure 6: 6 distances x 3 heights x 4 bearings per rig
  rigs: [mpd, arpd3, arpd6, apriltag, aira]
  distances_m: [0.25, 0.5, 0.75, 1.0, 1.25, 1.5]
  heights_m: [0.8, 1.0, 1.2]
  bearings_per_point: 4
  seeds: [0]
  duration_s: 90.0
range:         # figure 7: 13 distances x 5 bearings per rig at 1 m
  rigs: [mpd, arpd3, arpd6, apriltag, aira]
  height_m: 1.0
  distances_m: [0.3, 0.6, 0.9, 1.2, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 11.0, 13.5]
  trials: 5
  duration_s: 90.0
  reliable_fraction: 0.8
nlos:          # figure 8: ten runs per environment (env1 spread over its five starts)
  rig: aira
  reflection_bounces: 3
  duration_s: 150.0
  examples_per_env: 2
  envs:
    - {scene: scenes/nlos_env1.yaml, starts: [p1, p2, p3, p4, p5], seeds: [0, 1]}
    - {scene: scenes/nlos_env2.yaml, starts: [north], seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}
    - {scene: scenes/nlos_env3.yaml, starts: [north], seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}
    - {scene: scenes/nlos_env4.yaml, starts: [south], seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}
    - {scene: scenes/nlos_env5.yaml, starts: [far], seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}
beyond:   # issue 15: the DC chain against the lock-in receiver, side by side
  duration_s: 120.0
  range_height_m: 1.0
  range_scenarios: [scenes/scenarios/lockin_hall.yaml, scenes/scenarios/lockin_overcast.yaml,
                    scenes/scenarios/lockin_sun.yaml]
  cases:
    - {name: full sun, scenario: scenes/scenarios/lockin_sun.yaml, starts: [six_m], seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
    - {name: overcast, scenario: scenes/scenarios/lockin_overcast.yaml, starts: [six_m], seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
    - {name: lamp beside the pad, scenario: scenes/scenarios/lockin_lamp.yaml, starts: [lamp_side], seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
    - {name: env3 (lock-in with relays), scenario: scenes/scenarios/nlos_env3_relay.yaml,
       dc_scenario: scenes/scenarios/nlos_env3_dc.yaml, starts: [north, east, north_west], seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
    - {name: two pads (land on pad_a from beside pad_b), scenario: scenes/scenarios/two_pads.yaml,
       starts: [near_b], seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
