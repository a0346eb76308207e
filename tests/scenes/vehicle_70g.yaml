# A made-up 70 g quadrotor with 65 mm propellers, for the test that a vehicle written
# only in YAML flies. The numbers are plausible, not a product's: the palm drone's
# thrust-to-weight (about 2.4), moment ratio scaled with the propeller, inertia of a
# 70 g frame about 1.5 times the palm's size.
name: vehicle_70g
mass_kg: 0.07
inertia_kg_m2: [6.0e-5, 6.0e-5, 1.1e-4]
arm_length_m: 0.06
max_thrust_per_rotor_n: 0.42
moment_ratio_m: 0.0086
motor_time_constant_s: 0.04
collision_box_m: [0.15, 0.15, 0.045]
max_tilt_deg: 25.0
max_speed_m_s: 1.0
propeller_diameter_m: 0.065
