# The reduced paper grid (make paper-quick): target at most 10 minutes on 2 cores.
# Same experiments as full.yaml on coarser grids and fewer runs.
name: quick
scene: scenes/los_hall.yaml
reflection_bounces: 3   # LOS episodes: the hall's reflections (0: direct light only)
workers: 2
light_field:
  sources: [ir_bulb, vcsel_no_lens, vcsel_lens1, vcsel_lens2]
  rig: arpd6
  grid: {height_m: 1.1, max_m: 1.2, points_per_side: 4}
  seeds: [0]
  duration_s: 45.0
  examples: 2
num_pd:
  rigs: [arpd3, arpd4, arpd6, arpd8, arpd16]
  grid: {height_m: 1.1, max_m: 1.2, points_per_side: 4}
  seeds: [0]
  duration_s: 45.0
  examples: 2
tilt: {height_m: 1.0, distances_m: [0.25, 0.5, 1.0, 1.5, 3.0], tilt_step_deg: 2.0}
yaw: {height_m: 1.2, trials: 20}
directions: {height_m: 1.0, extent_m: 1.5, points_per_side: 9, trials: 5,
             rigs: [arpd3, arpd6], camera_rigs: [apriltag]}
los:
  rigs: [mpd, arpd3, arpd6, apriltag, aira]
  distances_m: [0.5, 1.0, 1.5]
  heights_m: [0.8, 1.2]
  bearings_per_point: 1
  seeds: [0]
  duration_s: 90.0
range:
  rigs: [mpd, arpd3, arpd6, apriltag, aira]
  height_m: 1.0
  distances_m: [0.3, 0.6, 1.2, 3.0, 6.0, 11.0]  # 0.3: inside the camera's view
  trials: 2
  duration_s: 75.0
  reliable_fraction: 0.8
nlos:
  rig: aira
  reflection_bounces: 3
  duration_s: 150.0
  examples_per_env: 1
  envs:
    - {scene: scenes/nlos_env1.yaml, starts: [p1, p5], seeds: [0]}
    - {scene: scenes/nlos_env2.yaml, starts: [north], seeds: [0, 1]}
    - {scene: scenes/nlos_env3.yaml, starts: [north], seeds: [0]}
    - {scene: scenes/nlos_env4.yaml, starts: [south], seeds: [0, 1]}
    - {scene: scenes/nlos_env5.yaml, starts: [far], seeds: [0, 1]}
beyond:   # issue 15: the DC chain against the lock-in receiver, side by side
  duration_s: 120.0
  range_height_m: 1.0
  range_scenarios: [scenes/scenarios/lockin_hall.yaml, scenes/scenarios/lockin_overcast.yaml,
                    scenes/scenarios/lockin_sun.yaml]
  cases:
    - {name: full sun, scenario: scenes/scenarios/lockin_sun.yaml, starts: [six_m], seeds: [1]}
    - {name: overcast, scenario: scenes/scenarios/lockin_overcast.yaml, starts: [six_m], seeds: [1]}
    - {name: lamp beside the pad, scenario: scenes/scenarios/lockin_lamp.yaml, starts: [lamp_side], seeds: [1]}
    - {name: env3 (lock-in with relays), scenario: scenes/scenarios/nlos_env3_relay.yaml,
       dc_scenario: scenes/scenarios/nlos_env3_dc.yaml, starts: [north, east, north_west], seeds: [1]}
    - {name: two pads (land on pad_a from beside pad_b), scenario: scenes/scenarios/two_pads.yaml,
       starts: [near_b], seeds: [1]}
