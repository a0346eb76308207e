"""The two vehicles of the AIRA paper and their low-level flight control law, plain numpy.

Frames (Drake monogram notation): world W, z up. Body B: x forward, y left, z up, origin
at the centre of mass. Heading frame H: yaw-aligned with B, z along world z. A setpoint
[vx_H, vy_H, vz_H, yaw_rate] is what the paper's drones accept over MAVLink (body-frame
velocity and yaw rate, "Rosetta Drone" on the DJI Mini 2).

Rotors, X configuration, numbered as PX4's quad X (viewed from above):

    index  position          spin (viewed from above)   reaction torque on B
    0      front-right +x -y  counter-clockwise          -z
    1      rear-left   -x +y  counter-clockwise          -z
    2      front-left  +x +y  clockwise                  +z
    3      rear-right  -x -y  clockwise                  +z

Everything here is a plain function or dataclass: the Drake systems in
``systems/plant/quadrotor.py`` and ``systems/plant/flight_controller.py`` wrap it.
"""

import copy
import dataclasses
import math

import numpy as np

from aira_drake.frames import wrap_angle

# Drake's UniformGravityFieldElement default strength, m/s^2.
GRAVITY_M_S2 = 9.81

# Unit rotor positions in B (times arm_length / sqrt(2) gives metres) and the sign of
# each rotor's reaction torque about z_B (+1: clockwise rotor), see the table above.
ROTOR_X_SIGNS = np.array([1.0, -1.0, 1.0, -1.0])
ROTOR_Y_SIGNS = np.array([-1.0, 1.0, 1.0, -1.0])
ROTOR_YAW_SIGNS = np.array([-1.0, -1.0, 1.0, 1.0])


@dataclasses.dataclass
class VehicleParams:
    """A quadrotor's rigid body, rotors and controller limits (SI units)."""

    name: str  # short label, "palm" | "mini2"
    mass_kg: float  # kg, take-off mass including the AIRA sensor board
    inertia_kg_m2: list[float]  # kg m^2, [Ixx, Iyy, Izz] about the CoM, in B
    arm_length_m: float  # m, CoM to each rotor axis (half the diagonal motor distance)
    max_thrust_per_rotor_n: float  # N, thrust of one rotor at full command
    moment_ratio_m: float  # N m / N, rotor drag torque per unit thrust
    motor_time_constant_s: float  # s, first-order lag from commanded to actual thrust
    collision_box_m: list[float]  # m, [sx, sy, sz] of the collision box (gear included)
    max_tilt_deg: float  # deg, controller limit on the thrust axis' angle off vertical
    max_speed_m_s: float  # m/s, controller limit on the commanded speed
    propeller_diameter_m: float  # m, for the illustration and the moment-ratio scaling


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


def vehicle_params(name: str) -> VehicleParams:
    """A copy of the named vehicle's parameters: "palm" | "mini2"."""
    if name not in _VEHICLES:
        raise ValueError(f"unknown vehicle '{name}'; expected one of: "
                         + ", ".join(_VEHICLES))
    return copy.deepcopy(_VEHICLES[name])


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


# ----------------------------------------------------------------------------------
# Cascaded control law: velocity -> acceleration -> thrust vector -> attitude -> torque.
# ----------------------------------------------------------------------------------


@dataclasses.dataclass
class FlightControllerGains:
    """Gains of the cascaded controller; FlightControllerGains.for_vehicle derives them."""

    velocity_xy_gain_1_s: float  # 1/s, a_H = k (v_sp - v): velocity loop bandwidth
    velocity_z_gain_1_s: float  # 1/s, same for the vertical axis
    attitude_gain_1_s2: float  # 1/s^2, roll/pitch: angular accel per rad of error
    attitude_rate_gain_1_s: float  # 1/s, roll/pitch: angular accel per rad/s of error
    yaw_gain_1_s2: float  # 1/s^2, yaw: angular accel per rad of heading error
    yaw_rate_gain_1_s: float  # 1/s, yaw: angular accel per rad/s of yaw-rate error
    max_yaw_error_rad: float  # rad, the yaw setpoint is held within this of the heading
    # 1/s^3, integral action on the attitude error (roll/pitch, yaw): angular accel per
    # rad s of accumulated error. It trims out constant torques (mismatched motors, a
    # CoM off the rotor centre), as the I term of PX4's and the Crazyflie's attitude-rate
    # PIDs does; 0 turns it off.
    attitude_integral_gain_1_s3: float = 0.0
    yaw_integral_gain_1_s3: float = 0.0
    # 1/s^2, integral action on the vertical velocity error: trims out a collective
    # thrust error (motors stronger or weaker than the model, battery sag), as PX4's
    # MPC_Z_VEL_I_ACC does; 0 turns it off.
    velocity_z_integral_gain_1_s2: float = 0.0

    @classmethod
    def for_vehicle(cls, params: VehicleParams) -> "FlightControllerGains":
        """Gains from bandwidths that the vehicle's motor lag allows.

        Roll/pitch: J theta'' = tau acts through the motor lag 1 / (tau_m s + 1). A PD
        law of natural frequency w and damping z gives tau_m s^3 + s^2 + 2 z w s + w^2,
        stable for w < 2 z / tau_m; we take w = 1 / (2.5 tau_m), under a third of that
        bound, which leaves phase margin for the controller's sample-and-hold too.
        Yaw (rotor drag torque only, little authority): half that frequency.
        Velocity: a first-order loop four times slower than attitude, so the inner loop
        looks instantaneous to it (classic cascade separation).
        Integral: k_I = 0.1 w^3 (roll, pitch; yaw likewise with its w). With the lag,
        tau_m s^4 + s^3 + 2 z w s^2 + w^2 s + k_I has its slowest root at -0.12 w (1.1 s
        for the palm drone, 0.64 s for the Mini 2): a constant torque is trimmed out in
        a few seconds while the 50 Hz step response still matches 100 Hz within 2 %
        (w^3 / 4 trims 2.5x faster but breaks that).
        Vertical integral: k_vi = k_v^2 / 4 makes the PI velocity loop s^2 + k_v s + k_vi
        critically damped.
        """
        w_att = 1.0 / (2.5 * params.motor_time_constant_s)
        z_att = 0.7  # damping ratio, ~5 % overshoot
        w_yaw = 0.5 * w_att
        z_yaw = 0.9  # heavier damping: yaw torque saturates first
        k_v = w_att / 4.0
        return cls(
            velocity_xy_gain_1_s=k_v,
            velocity_z_gain_1_s=k_v,
            attitude_gain_1_s2=w_att**2,
            attitude_rate_gain_1_s=2 * z_att * w_att,
            yaw_gain_1_s2=w_yaw**2,
            yaw_rate_gain_1_s=2 * z_yaw * w_yaw,
            max_yaw_error_rad=0.5,
            attitude_integral_gain_1_s3=0.1 * w_att**3,
            yaw_integral_gain_1_s3=0.1 * w_yaw**3,
            velocity_z_integral_gain_1_s2=0.25 * k_v**2,
        )


@dataclasses.dataclass
class FlightCommand:
    """One evaluation of the control law."""

    collective_thrust_n: float  # N, along +z_B
    torque_B: np.ndarray  # (3,) N m, about the CoM, in B
    R_WD: np.ndarray  # (3, 3) desired attitude D in W
    a_WB_W_des: np.ndarray  # (3,) m/s^2 desired acceleration (gravity excluded)


# Vertical specific force (thrust / mass) is kept within [MIN_LIFT_G g, MAX_LIFT_FRACTION
# of the full thrust]: a fast descent command cannot make the vehicle free-fall (and lose
# attitude authority with all rotors at 0), and a climb leaves rotor headroom for
# attitude control.
MIN_LIFT_G = 0.3  # in units of g
MAX_LIFT_FRACTION = 0.85  # of 4 max_thrust_per_rotor_n / mass


def yaw_of(R_WB) -> float:
    """rad, heading of the body x axis about world z (R_WB: array or nested lists)."""
    return math.atan2(R_WB[1][0], R_WB[0][0])


def advance_yaw_setpoint(yaw_des: float, yaw: float, yaw_rate_sp: float, dt: float,
                         max_error: float) -> float:
    """Next yaw setpoint: the held one (kept within max_error of yaw) + rate * dt."""
    err = min(max(wrap_angle(yaw_des - yaw), -max_error), max_error)
    return wrap_angle(yaw + err + yaw_rate_sp * dt)


def cascaded_control(params: VehicleParams, gains: FlightControllerGains, R_WB, w_WB_W,
                     v_WB_W, v_sp_H, yaw_des: float, yaw_rate_sp: float,
                     gravity_m_s2: float = GRAVITY_M_S2) -> FlightCommand:
    """The control law: velocity setpoint in H and heading setpoint -> thrust, torques.

    R_WB: attitude; w_WB_W [rad/s] and v_WB_W [m/s]: angular and linear velocity in W
    (as Drake's free-body state holds them); v_sp_H [m/s]: velocity setpoint in the
    heading frame; yaw_des [rad]: heading setpoint (advance_yaw_setpoint integrates the
    yaw-rate setpoint into it); yaw_rate_sp [rad/s]: its feedforward.

    1. v_W_des = R_WH v_sp_H, clipped to max_speed.
    2. a_des = K_v (v_W_des - v_WB_W); specific thrust f = a_des + g z_W, its vertical
       part kept in [MIN_LIFT_G g, MAX_LIFT_FRACTION T_max / m] and its tilt below
       max_tilt (vertical first).
    3. Collective thrust = m f . z_B (the share the current attitude can deliver).
    4. Desired attitude D: z_D along f, x_D as close to the heading setpoint as z_D
       allows (Lee, Leok, McClamroch 2010).
    5. tau_B = J (-K_R e_R - K_w e_w) + w x J w with e_R = vee(R_D^T R - R^T R_D) / 2 and
       e_w = w_B - R^T w_D (w_D = yaw-rate feedforward about z_W).
    """
    out = _cascade(params, gains, np.asarray(R_WB, float).tolist(),
                   np.asarray(w_WB_W, float).tolist(), np.asarray(v_WB_W, float).tolist(),
                   np.asarray(v_sp_H, float).tolist(), float(yaw_des), float(yaw_rate_sp),
                   float(gravity_m_s2))
    thrust, torque, x_D, y_D, z_D, a, _ = out
    return FlightCommand(collective_thrust_n=thrust, torque_B=np.array(torque),
                         R_WD=np.array([x_D, y_D, z_D]).T, a_WB_W_des=np.array(a))


def rotor_thrusts_for_setpoint(params: VehicleParams, gains: FlightControllerGains, R_WB,
                               w_WB_W, v_WB_W, v_sp_H, yaw_des: float, yaw_rate_sp: float,
                               gravity_m_s2: float = GRAVITY_M_S2) -> np.ndarray:
    """(4,) N: mix_x of cascaded_control's thrust and torques, for the controller's
    inner loop (R_WB as nested lists, vectors as lists of floats: no conversions)."""
    thrust, torque, _, _, _, _, _ = _cascade(params, gains, R_WB, w_WB_W, v_WB_W, v_sp_H,
                                             yaw_des, yaw_rate_sp, gravity_m_s2)
    return mix_x(params, thrust, torque)


# rad s, bound of each axis' integrated attitude error (anti-windup): the integral term
# then supplies at most the torque of MAX_INTEGRAL_RAD_S * k_I / k_R = 0.1 w *
# MAX_INTEGRAL_RAD_S (0.8 rad for the palm drone) of attitude error: a 3 % (1 sigma)
# motor mismatch needs ~0.15 rad on the palm drone, so this covers 5 sigma, and it
# cannot wind up further while resting on the ground.
MAX_INTEGRAL_RAD_S = 1.0
# Bound of the vertical integral's acceleration, in g: a 20 % collective thrust error.
MAX_VZ_INTEGRAL_G = 0.2


def rotor_thrusts_with_integral(params: VehicleParams, gains: FlightControllerGains, R_WB,
                                w_WB_W, v_WB_W, v_sp_H, yaw_des: float, yaw_rate_sp: float,
                                gravity_m_s2: float, integral, dt: float):
    """((4,) N rotor thrusts, next integral (4,)): rotor_thrusts_for_setpoint plus the
    integral action. integral = [attitude error accumulated so far (3, rad s, body
    axes), vertical velocity error accumulated (m)], advanced by dt and clipped to
    +-MAX_INTEGRAL_RAD_S and +-MAX_VZ_INTEGRAL_G g / k_vi."""
    thrust, torque, _, _, _, _, errors = _cascade(params, gains, R_WB, w_WB_W, v_WB_W,
                                                  v_sp_H, yaw_des, yaw_rate_sp,
                                                  gravity_m_s2, integral)
    k_vi = gains.velocity_z_integral_gain_1_s2
    lims = [MAX_INTEGRAL_RAD_S] * 3 + [MAX_VZ_INTEGRAL_G * gravity_m_s2 / k_vi
                                       if k_vi > 0 else 0.0]
    nxt = [min(max(i + e * dt, -lim), lim) for i, e, lim in zip(integral, errors, lims)]
    return mix_x(params, thrust, torque), nxt


def hover_trim_integral(params: VehicleParams, gains: FlightControllerGains, motor_thrust_scales,
                        gravity_m_s2: float = GRAVITY_M_S2) -> list[float]:
    """(4,) the integral state (rotor_thrusts_with_integral) of a controller that has
    hovered level long enough to trim out mismatched motors (thrust per command
    motor_thrust_scales): the integral commands exactly the collective thrust and the
    torques that make the actual wrench (m g, 0, 0, 0). Episodes start from such a
    hover, as the paper's flights did."""
    k = np.asarray(motor_thrust_scales, float)
    if np.all(k == 1.0) or gains.attitude_integral_gain_1_s3 == 0.0:
        return [0.0, 0.0, 0.0, 0.0]
    # Actual wrench per commanded wrench: M diag(k) M^-1 (M: body_wrench_from_thrusts;
    # M^-1 is the mixer away from its clipping).
    lever = params.arm_length_m / math.sqrt(2.0)
    M = np.stack([np.ones(4), lever * ROTOR_Y_SIGNS, -lever * ROTOR_X_SIGNS,
                  params.moment_ratio_m * ROTOR_YAW_SIGNS])
    A = (M * k) @ np.linalg.inv(M)
    thrust_cmd, tx_cmd, ty_cmd, tz_cmd = np.linalg.solve(
        A, [params.mass_kg * gravity_m_s2, 0.0, 0.0, 0.0])
    Jx, Jy, Jz = params.inertia_kg_m2
    kI, kIz = gains.attitude_integral_gain_1_s3, gains.yaw_integral_gain_1_s3
    k_vi = gains.velocity_z_integral_gain_1_s2
    i_z = (thrust_cmd / params.mass_kg - gravity_m_s2) / k_vi if k_vi > 0 else 0.0
    i_yaw = -tz_cmd / (Jz * kIz) if kIz > 0 else 0.0
    return [float(-tx_cmd / (Jx * kI)), float(-ty_cmd / (Jy * kI)), float(i_yaw), float(i_z)]


def _cascade(params, gains, R_WB, w_WB_W, v_WB_W, v_sp_H, yaw_des, yaw_rate_sp, g,
             integral=(0.0, 0.0, 0.0, 0.0)):
    # cascaded_control on Python floats and lists: it runs at the controller rate in the
    # simulation, where numpy's per-call overhead on 3-vectors would dominate (~10x).
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R_WB
    m = params.mass_kg
    # 1. Velocity setpoint in W (H is the current heading).
    n = math.hypot(r00, r10)
    c, s = (r00 / n, r10 / n) if n > 1e-9 else (1.0, 0.0)
    vx = c * v_sp_H[0] - s * v_sp_H[1]
    vy = s * v_sp_H[0] + c * v_sp_H[1]
    vz = v_sp_H[2]
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    if speed > params.max_speed_m_s:
        k = params.max_speed_m_s / speed
        vx, vy, vz = k * vx, k * vy, k * vz
    # 2. Acceleration and specific thrust, limited.
    k_xy, k_z = gains.velocity_xy_gain_1_s, gains.velocity_z_gain_1_s
    ax = k_xy * (vx - v_WB_W[0])
    ay = k_xy * (vy - v_WB_W[1])
    ez = vz - v_WB_W[2]
    az = k_z * ez + gains.velocity_z_integral_gain_1_s2 * integral[3]
    max_lift = MAX_LIFT_FRACTION * 4.0 * params.max_thrust_per_rotor_n / m
    fz = min(max(az + g, MIN_LIFT_G * g), max_lift)
    horiz = math.hypot(ax, ay)
    max_horiz = fz * math.tan(math.radians(params.max_tilt_deg))
    if horiz > max_horiz:
        ax, ay = ax * max_horiz / horiz, ay * max_horiz / horiz
    # 3. Collective thrust along the current z_B = (r02, r12, r22).
    thrust = max(m * (ax * r02 + ay * r12 + fz * r22), 0.0)
    # 4. Desired attitude.
    fn = math.sqrt(ax * ax + ay * ay + fz * fz)
    zx, zy, zz = ax / fn, ay / fn, fz / fn
    cx, cy = math.cos(yaw_des), math.sin(yaw_des)
    yx, yy, yz = -zz * cy, zz * cx, zx * cy - zy * cx  # z_D x (cos, sin, 0)
    yn = math.sqrt(yx * yx + yy * yy + yz * yz)
    yx, yy, yz = yx / yn, yy / yn, yz / yn
    xx, xy, xz = yy * zz - yz * zy, yz * zx - yx * zz, yx * zy - yy * zx  # y_D x z_D
    # 5. Attitude error: E = R_D^T R, e_R = vee(E - E^T) / 2.
    e01 = xx * r01 + xy * r11 + xz * r21
    e02 = xx * r02 + xy * r12 + xz * r22
    e10 = yx * r00 + yy * r10 + yz * r20
    e12 = yx * r02 + yy * r12 + yz * r22
    e20 = zx * r00 + zy * r10 + zz * r20
    e21 = zx * r01 + zy * r11 + zz * r21
    eRx, eRy, eRz = 0.5 * (e21 - e12), 0.5 * (e02 - e20), 0.5 * (e10 - e01)
    wx, wy, wz = w_WB_W
    wbx = r00 * wx + r10 * wy + r20 * wz  # w_B = R^T w_W
    wby = r01 * wx + r11 * wy + r21 * wz
    wbz = r02 * wx + r12 * wy + r22 * wz
    ewx = wbx - yaw_rate_sp * r20  # R^T (0, 0, yaw_rate)
    ewy = wby - yaw_rate_sp * r21
    ewz = wbz - yaw_rate_sp * r22
    Jx, Jy, Jz = params.inertia_kg_m2
    kR, kw = gains.attitude_gain_1_s2, gains.attitude_rate_gain_1_s
    kRz, kwz = gains.yaw_gain_1_s2, gains.yaw_rate_gain_1_s
    # w x J w, the gyroscopic term.
    tx = Jx * (-kR * eRx - kw * ewx) + (wby * Jz * wbz - wbz * Jy * wby)
    ty = Jy * (-kR * eRy - kw * ewy) + (wbz * Jx * wbx - wbx * Jz * wbz)
    tz = Jz * (-kRz * eRz - kwz * ewz) + (wbx * Jy * wby - wby * Jx * wbx)
    # Integral action on the accumulated attitude error (zero without it).
    kI, kIz = gains.attitude_integral_gain_1_s3, gains.yaw_integral_gain_1_s3
    tx -= Jx * kI * integral[0]
    ty -= Jy * kI * integral[1]
    tz -= Jz * kIz * integral[2]
    return (thrust, (tx, ty, tz), (xx, xy, xz), (yx, yy, yz), (zx, zy, zz),
            (ax, ay, fz - g), (eRx, eRy, eRz, ez))
