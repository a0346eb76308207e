"""The low-level flight control law of the paper's drones, plain numpy: a cascade from
a velocity setpoint to rotor thrusts, with integral action and yaw setpoint handling.

Frames (Drake monogram notation): world W, z up. Body B: x forward, y left, z up, origin
at the centre of mass. Heading frame H: yaw-aligned with B, z along world z. A setpoint
[vx_H, vy_H, vz_H, yaw_rate] is what the paper's drones accept over MAVLink (body-frame
velocity and yaw rate, "Rosetta Drone" on the DJI Mini 2).

The vehicles it flies and their mixer are in :mod:`aira_drake.vehicle.airframe`;
``systems/plant/flight_controller.py`` samples this law.
"""

import dataclasses
import math

import numpy as np

from aira_drake.frames import wrap_angle
from aira_drake.vehicle.airframe import (GRAVITY_M_S2, ROTOR_X_SIGNS, ROTOR_Y_SIGNS,
                                         ROTOR_YAW_SIGNS, VehicleParams, mix_x)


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
                                gravity_m_s2: float, integral, dt: float,
                                horizontal: bool = True):
    """((4,) N rotor thrusts, next integral (4,)): rotor_thrusts_for_setpoint plus the
    integral action. integral = [attitude error accumulated so far (3, rad s, body
    axes), vertical velocity error accumulated (m)], advanced by dt and clipped to
    +-MAX_INTEGRAL_RAD_S and +-MAX_VZ_INTEGRAL_G g / k_vi. horizontal=False commands no
    horizontal acceleration (attitude level; the land detector's ground contact)."""
    thrust, torque, _, _, _, _, errors = _cascade(params, gains, R_WB, w_WB_W, v_WB_W,
                                                  v_sp_H, yaw_des, yaw_rate_sp,
                                                  gravity_m_s2, integral, horizontal)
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
             integral=(0.0, 0.0, 0.0, 0.0), horizontal=True):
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
    if horizontal:
        ax = k_xy * (vx - v_WB_W[0])
        ay = k_xy * (vy - v_WB_W[1])
    else:
        ax = ay = 0.0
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
