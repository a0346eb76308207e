# The lock-in receiver in the hall with the bare 100 W lamp 0.8 m from the pad and the
# bulb a 1050 Hz beacon, approached over the lamp, where the lamp captures the paper's
# DC chain (issue 15; tests/scenarios/test_lamp.py, test_lockin_landing.py):
#   python scripts/land.py --scenario scenes/scenarios/lockin_lamp.yaml
scene_file: ../los_hall_lamp_beacon.yaml   # relative to this file
rig: aira
start_name: lamp_side
seed: 1
duration_s: 90.0
receiver: !LockIn {}
