# The paper's env3 (scenes/nlos_env3.yaml: one steady bulb, no relays) read by the
# paper's DC chain: the DC side of the paper report's env3 row, beside
# scenes/scenarios/nlos_env3_relay.yaml (issue 15). AIRA ends lost here, as in the paper.
scene_file: ../nlos_env3.yaml   # relative to this file
rig: aira
start_name: north
seed: 1
