# DJI Mini 2, the paper's demonstration platform, with the ArPD6 board under it. The
# same numbers as the shipped vehicle `mini2` (aira_drake/vehicle/airframe.py derives
# them; tests/core/test_vehicle_files.py holds this file to them). DJI publishes no
# inertia, thrust or motor numbers: those are estimates, explained in airframe.py.
# Frame: x forward, y left, z up, origin at the centre of mass; rotors in an X.
name: mini2
# kg, DJI spec: take-off weight < 249 g (the board's weight absorbed in it).
mass_kg: 0.249
# kg m^2: a 185 g fuselage box 140 x 60 x 50 mm plus 64 g of arms, motors and
# propellers at the rotors (component estimate).
inertia_kg_m2: [0.0004569936666666667, 0.0007036603333333334, 0.0010835706666666666]
# m, half of DJI's 213 mm diagonal.
arm_length_m: 0.1065
# N, thrust-to-weight 2 assumed (camera drones; the Mini 2 climbs at 5 m/s).
max_thrust_per_rotor_n: 1.2213450000000001
# N m per N: the Crazyflie's 0.00596 m scaled with the propeller diameter (119 / 45).
moment_ratio_m: 0.015772926399999998
# s, assumed for small brushless outrunners (PX4's SITL Iris: 12.5 ms up, 25 ms down).
motor_time_constant_s: 0.03
# m, DJI spec: 159 x 203 x 56 mm unfolded.
collision_box_m: [0.159, 0.203, 0.056]
# deg, assumed: an N-mode-like limit for indoor flight.
max_tilt_deg: 30.0
# m/s, DJI spec: Cine mode's top horizontal speed.
max_speed_m_s: 6.0
# m, DJI 4726F propellers (4.7 in).
propeller_diameter_m: 0.119
