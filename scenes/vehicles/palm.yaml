# The paper's palm-sized drone: a Crazyflie 2.1-class frame carrying the 18 g AIRA
# board ("less than 18g"). The same numbers as the shipped vehicle `palm`
# (aira_drake/vehicle/airframe.py derives them; tests/core/test_vehicle_files.py holds
# this file to them). Copy it to describe your own airframe: `vehicle: my_drone.yaml`
# in a scenario, or `scripts/land.py --vehicle my_drone.yaml`.
# Frame: x forward, y left, z up, origin at the centre of mass; rotors in an X.
name: palm
# kg, take-off mass with the sensing board (and camera, if any): 27 g frame (Crazyflie
# 2.1 datasheet) + 18 g board.
mass_kg: 0.045
# kg m^2, principal moments about the CoM: the frame's (rotorpy crazyflie_params) plus
# the board as a 4.5 cm disc 15 mm below, by the parallel-axis theorem.
inertia_kg_m2: [2.58425e-05, 2.58425e-05, 4.7125e-05]
# m, CoM to each rotor axis (Crazyflie firmware ARM_LENGTH, 92 mm motor diagonal).
arm_length_m: 0.046
# N, one rotor at full command: the stock Crazyflie's 0.159 N (firmware pwmToThrust,
# Foerster 2015) scaled to keep its thrust-to-weight ratio of 2.4 at 45 g.
max_thrust_per_rotor_n: 0.26533333333333337
# N m per N, rotor drag torque per unit thrust (Crazyflie firmware thrustToTorque).
moment_ratio_m: 0.005964552
# s, first-order lag of the thrust (assumed: stronger than the stock motors' 0.072 s).
motor_time_constant_s: 0.05
# m, [sx, sy, sz] of the collision box: motor feet plus props, frame plus board.
collision_box_m: [0.11, 0.11, 0.04]
# deg, the controller's limit on the thrust axis' tilt (Crazyflie firmware rpLimit).
max_tilt_deg: 20.0
# m/s, the controller's speed limit (Crazyflie firmware xyVelMax / zVelMax).
max_speed_m_s: 1.0
# m, Crazyflie 45 mm propellers (datasheet).
propeller_diameter_m: 0.045
