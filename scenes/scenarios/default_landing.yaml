# The `make demo` landing as a scenario file: python scripts/land.py --scenario THIS
# Any field of aira_drake.scenario.Scenario may be set; unknown keys are errors.
scene_file: ../los_hall.yaml   # relative to this file
vehicle: palm
rig: aira
start: [3.0, 0.0, 1.1]
start_yaw_deg: 120.0
seed: 1
duration_s: 120.0
