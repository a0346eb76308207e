# The lock-in receiver (its defaults: the OPT101's 1 MOhm, 20 kSPS, a 20 ms window) on
# the overcast open ground, from six_m, where the paper's DC chain times out (issue 15):
#   python scripts/land.py --scenario scenes/scenarios/lockin_overcast.yaml
scene_file: ../outdoor_beacon.yaml   # relative to this file
rig: aira
start_name: six_m
seed: 1
receiver: !LockIn {}
