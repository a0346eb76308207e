"""The two vehicles of the AIRA paper: rigid body, rotors and mixer, plain numpy.

Frames (Drake monogram notation): world W, z up. Body B: x forward, y left, z up, origin
at the centre of mass.

Rotors, X configuration, numbered as PX4's quad X (viewed from above):

    index  position          spin (viewed from above)   reaction torque on B
    0      front-right +x -y  counter-clockwise          -z
    1      rear-left   -x +y  counter-clockwise          -z
    2      front-left  +x +y  clockwise                  +z
    3      rear-right  -x -y  clockwise                  +z

Everything here is a plain function or dataclass: ``systems/plant/quadrotor.py`` wraps
it, and the flight control law (:mod:`aira_drake.vehicle.control`) commands it.
"""

import copy
import dataclasses
import math

import numpy as np

from aira_drake.typed_yaml import resolve_named_or_typed


# Drake's UniformGravityFieldElement default strength, m/s^2.
GRAVITY_M_S2 = 9.81

# Unit rotor positions in B (times arm_length / sqrt(2) gives metres) and the sign of
# each rotor's reaction torque about z_B (+1: clockwise rotor), see the table above.
ROTOR_X_SIGNS = np.array([1.0, -1.0, 1.0, -1.0])
ROTOR_Y_SIGNS = np.array([-1.0, 1.0, 1.0, -1.0])
ROTOR_YAW_SIGNS = np.array([-1.0, -1.0, 1.0, 1.0])


@dataclasses.dataclass
class VehicleParams:
    """A quadrotor's rigid body, rotors and controller limits (SI units).

    No field has a usable default: a vehicle file gives every one (scenes/vehicles/
    holds the shipped two), and vehicle_problems names any left out (NaN, "" or []).
    """

    name: str = ""  # short label, "palm" | "mini2"
    mass_kg: float = math.nan  # kg, take-off mass including the AIRA sensor board
    # kg m^2, [Ixx, Iyy, Izz] about the CoM, in B
    inertia_kg_m2: list[float] = dataclasses.field(default_factory=list)
    arm_length_m: float = math.nan  # m, CoM to each rotor axis (half the motor diagonal)
    max_thrust_per_rotor_n: float = math.nan  # N, thrust of one rotor at full command
    moment_ratio_m: float = math.nan  # N m / N, rotor drag torque per unit thrust
    motor_time_constant_s: float = math.nan  # s, first-order lag, commanded to actual thrust
    # m, [sx, sy, sz] of the collision box (gear included)
    collision_box_m: list[float] = dataclasses.field(default_factory=list)
    max_tilt_deg: float = math.nan  # deg, controller limit on the thrust axis' tilt
    max_speed_m_s: float = math.nan  # m/s, controller limit on the commanded speed
    propeller_diameter_m: float = math.nan  # m, for the illustration and the moment ratio


def hover_thrust_per_rotor_n(params: VehicleParams, gravity_m_s2: float = GRAVITY_M_S2):
    """N, the thrust each rotor gives in a level hover: m g / 4."""
    return params.mass_kg * gravity_m_s2 / 4.0


def rotor_positions_B(params: VehicleParams) -> np.ndarray:
    """(4, 3) m, p_BR of the rotor centres (in the CoM plane), PX4 quad-X order."""
    d = params.arm_length_m / math.sqrt(2.0)
    return np.stack([d * ROTOR_X_SIGNS, d * ROTOR_Y_SIGNS, np.zeros(4)], axis=1)


def _composite_inertia(parts) -> tuple[float, list[float], float]:
    """(mass, [Ixx, Iyy, Izz] about the composite CoM, CoM height) of axisymmetric parts.

    Each part is (mass kg, [Ixx, Iyy, Izz] about its own CoM, z offset m, radial
    offset m for a ring of four identical point-like parts, 0 otherwise). Parts lie on
    the body z axis or, for a ring, symmetrically at 45 deg about it, so the composite
    inertia stays diagonal.
    """
    m = sum(p[0] for p in parts)
    z_cm = sum(p[0] * p[2] for p in parts) / m
    inertia = np.zeros(3)
    for mass, I, z, r in parts:
        dz = z - z_cm
        # Parallel axis theorem; a ring of 4 masses at radius r, 45 deg: each contributes
        # (r^2 / 2) about x and y and r^2 about z.
        inertia += np.asarray(I, float) + mass * np.array([dz**2 + r**2 / 2,
                                                           dz**2 + r**2 / 2, r**2])
    return m, [float(v) for v in inertia], z_cm


def _palm_drone() -> VehicleParams:
    # The paper's custom palm-sized drone (Fig. "AIRA implementation" c): a
    # Crazyflie-class frame carrying the AIRA board. The frame numbers are facts about
    # the Crazyflie 2.1; the board placement and the motor upgrade are assumptions.
    frame_mass = 0.027  # kg, Crazyflie 2.1 datasheet ("Weight: 27 g")
    frame_inertia = [1.43e-5, 1.43e-5, 2.89e-5]  # kg m^2, rotorpy crazyflie_params.py
    # Paper: the AIRA board weighs "less than 18g"; we take the bound. Three PDs sit 4 cm
    # from the centre, so the board is modelled as a uniform disc of radius 4.5 cm
    # (I = m r^2 / 4 about x, y; m r^2 / 2 about z), mounted 15 mm below the frame's CoM
    # (its underside; the Crazyflie is 29 mm tall).
    board_mass, board_radius, board_drop = 0.018, 0.045, -0.015
    board_inertia = [board_mass * board_radius**2 / 4] * 2 + [board_mass * board_radius**2 / 2]
    mass, inertia, _ = _composite_inertia([(frame_mass, frame_inertia, 0.0, 0.0),
                                           (board_mass, board_inertia, board_drop, 0.0)])
    # Stock Crazyflie: full-PWM thrust 0.0915 + 0.0677 = 0.159 N per rotor (firmware
    # pwmToThrustA/B, Foerster 2015), a thrust-to-weight ratio of 2.4 at 27 g. The paper's
    # drone has "stronger motors": we size them to keep that ratio at 45 g.
    stock_max_thrust, stock_mass = 0.0915 + 0.0677, frame_mass
    return VehicleParams(
        name="palm",
        mass_kg=mass,  # 0.045 kg
        inertia_kg_m2=inertia,  # [2.58e-5, 2.58e-5, 4.71e-5] kg m^2
        arm_length_m=0.046,  # m, Crazyflie firmware ARM_LENGTH (92 mm motor diagonal)
        max_thrust_per_rotor_n=stock_max_thrust * mass / stock_mass,  # 0.265 N
        moment_ratio_m=0.005964552,  # N m/N, Crazyflie firmware thrustToTorque (Foerster)
        # Assumption: rotorpy identifies 0.072 s for the stock brushed 7 mm motors; the
        # stronger (higher-torque) motors spin the same 45 mm props up faster.
        motor_time_constant_s=0.05,
        # 92 x 92 mm between motor-mount feet plus 45 mm props (rotor tips reach
        # 32.5 + 22.5 = 55 mm from the centre on each axis), 29 mm tall frame
        # (datasheet) plus ~11 mm for the AIRA board and its PDs underneath.
        collision_box_m=[0.11, 0.11, 0.04],
        max_tilt_deg=20.0,  # deg, Crazyflie firmware position controller rpLimit
        max_speed_m_s=1.0,  # m/s, Crazyflie firmware xyVelMax / zVelMax
        propeller_diameter_m=0.045,  # m, Crazyflie 45 mm propellers (datasheet)
    )


def _dji_mini_2() -> VehicleParams:
    # DJI Mini 2 (paper's demonstration platform, ArPD6 board under it). Facts from DJI's
    # published specs; DJI publishes no inertia, thrust or motor numbers, so those are
    # estimated below from a component model.
    mass = 0.249  # kg, DJI spec: take-off weight < 249 g (board weight absorbed in it)
    arm = 0.213 / 2  # m, DJI spec: diagonal distance 213 mm
    # Inertia: the fuselage (battery 86.2 g per DJI spec, gimbal, electronics, shell) as
    # a 185 g solid box 140 x 60 x 50 mm (the folded size 138 x 81 x 58 mm less the
    # folded arms), the rest (64 g) as four arm + motor + propeller sets at the rotors.
    body_mass, sx, sy, sz = 0.185, 0.14, 0.06, 0.05
    body_inertia = [body_mass / 12 * (sy**2 + sz**2), body_mass / 12 * (sx**2 + sz**2),
                    body_mass / 12 * (sx**2 + sy**2)]
    _, inertia, _ = _composite_inertia([(body_mass, body_inertia, 0.0, 0.0),
                                        (mass - body_mass, [0.0, 0.0, 0.0], 0.0, arm)])
    prop_diameter = 0.119  # m, DJI 4726F propellers (4.7 in)
    # Thrust-to-weight 2 assumed (typical for camera drones; the Mini 2 climbs at 5 m/s
    # and flies 16 m/s in Sport mode, which needs well above 1.2).
    max_thrust = 2.0 * mass * GRAVITY_M_S2 / 4
    return VehicleParams(
        name="mini2",
        mass_kg=mass,
        inertia_kg_m2=inertia,  # [4.57e-4, 7.04e-4, 1.08e-3] kg m^2
        arm_length_m=arm,
        max_thrust_per_rotor_n=max_thrust,  # 1.22 N
        # For geometrically similar propellers torque / thrust scales with diameter
        # (C_Q / C_T * D): the Crazyflie's measured 0.00596 m scaled by 119 / 45.
        moment_ratio_m=0.005964552 * prop_diameter / 0.045,  # 0.0158 m
        # Assumption: small brushless outrunners on 4.7 in props respond in tens of ms
        # (PX4's SITL Iris model uses 12.5 ms up / 25 ms down); 30 ms.
        motor_time_constant_s=0.03,
        collision_box_m=[0.159, 0.203, 0.056],  # m, DJI spec: unfolded 159x203x56 mm
        max_tilt_deg=30.0,  # deg, assumed; N-mode-like limit for indoor flight
        max_speed_m_s=6.0,  # m/s, DJI spec: Cine mode max horizontal speed
        propeller_diameter_m=prop_diameter,
    )


PALM_DRONE = _palm_drone()
DJI_MINI_2 = _dji_mini_2()
_VEHICLES = {"palm": PALM_DRONE, "mini2": DJI_MINI_2}


VEHICLE_NAMES = tuple(_VEHICLES)


def vehicle_params(name: str) -> VehicleParams:
    """A copy of the named vehicle's parameters: "palm" | "mini2"."""
    if name not in _VEHICLES:
        raise ValueError(f"unknown vehicle '{name}'; expected one of: "
                         + ", ".join(_VEHICLES) + ", or a vehicle file (.yaml)")
    return copy.deepcopy(_VEHICLES[name])


def resolve_vehicle(spec: "str | VehicleParams", where="<scenario>",
                    key: str = "vehicle") -> VehicleParams:
    """A copy of the parameters `spec` stands for: a shipped vehicle's name, a vehicle
    file (scenes/vehicles/*.yaml), or a VehicleParams written inline. Raises SceneError
    naming the key of the first parameter no quadrotor could fly with."""
    return resolve_named_or_typed(spec, VehicleParams, vehicle_params, vehicle_problems,
                                  "vehicle", where, key)


def vehicle_label(spec: "str | VehicleParams") -> str:
    """What results call the vehicle: its name, the file as given, or an inline one's
    name."""
    return spec.name if isinstance(spec, VehicleParams) else spec


def vehicle_problems(params: VehicleParams) -> list[tuple[str, str]]:
    """(key, problem) for each parameter that no quadrotor could fly with; empty when
    the airframe can hover and hold its tilt limit."""
    problems = []

    def positive(key, value, unit):
        if math.isnan(value):  # the default: a typed YAML file cannot write NaN
            problems.append((key, f"missing: every airframe gives it (> 0 {unit})"))
        elif not (math.isfinite(value) and value > 0):
            problems.append((key, f"must be a finite number > 0 {unit}, got {value}"))

    if not params.name:
        problems.append(("name", "missing: a non-empty label for the results"))
    positive("mass_kg", params.mass_kg, "kg")
    for key in ("inertia_kg_m2", "collision_box_m"):
        values = getattr(params, key)
        if not values:
            problems.append((key, "missing: every airframe gives three numbers > 0"))
        elif len(values) != 3 or not all(math.isfinite(v) and v > 0 for v in values):
            problems.append((key, f"expected three finite numbers > 0, got {values}"))
    if not any(k == "inertia_kg_m2" for k, _ in problems):
        # Principal moments of any rigid body obey the triangle inequality
        # (I_a + I_b >= I_c); a set that breaks it is a typo, not a drone.
        i = sorted(params.inertia_kg_m2)
        if i[0] + i[1] < i[2] * (1.0 - 1e-9):
            problems.append(("inertia_kg_m2", f"{params.inertia_kg_m2}: no rigid body has "
                             "these moments (the two smaller must sum to at least the "
                             "largest)"))
    positive("arm_length_m", params.arm_length_m, "m")
    positive("max_thrust_per_rotor_n", params.max_thrust_per_rotor_n, "N")
    positive("moment_ratio_m", params.moment_ratio_m, "m")
    positive("motor_time_constant_s", params.motor_time_constant_s, "s")
    positive("max_speed_m_s", params.max_speed_m_s, "m/s")
    positive("propeller_diameter_m", params.propeller_diameter_m, "m")
    if math.isnan(params.max_tilt_deg):
        problems.append(("max_tilt_deg", "missing: every airframe gives it (0 .. 90 deg)"))
    elif not (math.isfinite(params.max_tilt_deg) and 0 < params.max_tilt_deg < 90):
        problems.append(("max_tilt_deg", f"must lie in (0, 90) deg, got "
                         f"{params.max_tilt_deg}"))
    if problems:
        return problems
    # Holding altitude at the controller's tilt limit needs m g / cos(tilt) of thrust.
    needed = hover_thrust_per_rotor_n(params) / math.cos(math.radians(params.max_tilt_deg))
    if params.max_thrust_per_rotor_n < needed:
        problems.append(("max_thrust_per_rotor_n", f"{params.max_thrust_per_rotor_n:.4g} N "
                         f"per rotor cannot hold {params.mass_kg:.4g} kg up at the "
                         f"{params.max_tilt_deg:g} deg tilt limit: needs at least "
                         f"{needed:.4g} N"))
    # Adjacent rotors of an X frame sit arm * sqrt(2) apart.
    spacing = params.arm_length_m * math.sqrt(2.0)
    if params.propeller_diameter_m > spacing:
        problems.append(("propeller_diameter_m", f"{params.propeller_diameter_m} m "
                         f"propellers overlap: adjacent rotors are {spacing:.4g} m apart "
                         f"(arm_length_m {params.arm_length_m} m)"))
    return problems


# ----------------------------------------------------------------------------------
# Mixer.
# ----------------------------------------------------------------------------------


def mix_x(params: VehicleParams, collective_thrust_n: float, torque_B) -> np.ndarray:
    """(4,) N rotor thrusts for a collective thrust [N] and body torques tau_B [N m].

    The allocation [T, tau_x, tau_y, tau_z] = M f of the X layout has orthogonal rows
    (each a +-1 pattern, see ROTOR_*_SIGNS), so its inverse is closed form. When a rotor
    would leave [0, max], the yaw part is scaled down first (yaw authority is the
    weakest, and roll/pitch keep the vehicle upright), then every rotor is clipped to
    [0, max]. Scalar code: it runs at the controller rate, ~4x faster than numpy on
    4-vectors.
    """
    inv_lever = math.sqrt(2.0) / (4.0 * params.arm_length_m)
    f_max = params.max_thrust_per_rotor_n
    t4 = 0.25 * collective_thrust_n
    rx, ry = torque_B[0] * inv_lever, torque_B[1] * inv_lever
    yz = torque_B[2] / (4.0 * params.moment_ratio_m)
    # Rows of ROTOR_Y_SIGNS, -ROTOR_X_SIGNS and ROTOR_YAW_SIGNS written out.
    f_rp = (t4 - rx - ry, t4 + rx + ry, t4 + rx - ry, t4 - rx + ry)
    f_yaw = (-yz, -yz, yz, yz)
    f = [a + b for a, b in zip(f_rp, f_yaw)]
    if min(f) < 0.0 or max(f) > f_max:
        # Largest s in [0, 1] with 0 <= f_rp + s f_yaw <= f_max on every rotor.
        s = 1.0
        for a, b in zip(f_rp, f_yaw):
            if b > 0.0:
                s = min(s, (f_max - a) / b)
            elif b < 0.0:
                s = min(s, a / -b)
        s = max(s, 0.0)
        f = [min(max(a + s * b, 0.0), f_max) for a, b in zip(f_rp, f_yaw)]
    return np.array(f)


def body_wrench_from_thrusts(params: VehicleParams, thrusts) -> tuple[float, np.ndarray]:
    """(collective thrust N, tau_B N m) that rotor thrusts f produce: M f (mixer inverse)."""
    f = np.asarray(thrusts, float)
    lever = params.arm_length_m / math.sqrt(2.0)
    tau = np.array([lever * ROTOR_Y_SIGNS @ f, -lever * ROTOR_X_SIGNS @ f,
                    params.moment_ratio_m * ROTOR_YAW_SIGNS @ f])
    return float(f.sum()), tau
