# The lock-in receiver (its defaults: the OPT101's 1 MOhm, 20 kSPS, a 20 ms window) in
# the hall with the bulb a 1050 Hz beacon (issue 15):
#   python scripts/land.py --scenario scenes/scenarios/lockin_hall.yaml
scene_file: ../los_hall_beacon.yaml   # relative to this file
rig: aira
start_name: ten_m
seed: 1
receiver: !LockIn {}
