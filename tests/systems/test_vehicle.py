"""Vehicle parameters, mixer, control law (plain numpy) and the Drake quadrotor + scene."""

import math

import numpy as np
import pytest
import trimesh
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.geometry import Box, HalfSpace, Role
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from aira_drake.scene import schema as scene_mod
from aira_drake.scene.loading import load_scene
from aira_drake.vehicle.airframe import (DJI_MINI_2, PALM_DRONE, body_wrench_from_thrusts,
                                         hover_thrust_per_rotor_n, mix_x, vehicle_params)
from aira_drake.vehicle.control import (MAX_LIFT_FRACTION, MIN_LIFT_G, FlightControllerGains,
                                        advance_yaw_setpoint, cascaded_control,
                                        rotor_thrusts_for_setpoint)
from systems.plant.quadrotor import (AddFlightPlant, AddQuadrotor, ConnectQuadrotorToPlant,
                               rest_height_m)
from systems.plant.scene_plant import AddSceneToPlant

G = 9.81
VEHICLES = ["palm", "mini2"]


# ----------------------------------------------------------------------------------
# Parameters.
# ----------------------------------------------------------------------------------


def test_vehicle_params_names_and_unknown():
    assert vehicle_params("palm").name == "palm"
    assert vehicle_params("mini2").name == "mini2"
    with pytest.raises(ValueError, match="palm, mini2"):
        vehicle_params("crazyflie")
    # A copy: changing it leaves the module's constants alone.
    p = vehicle_params("palm")
    p.mass_kg = 1.0
    p.inertia_kg_m2[0] = 1.0
    assert PALM_DRONE.mass_kg == pytest.approx(0.045)
    assert PALM_DRONE.inertia_kg_m2[0] < 1e-4


def test_palm_drone_is_crazyflie_plus_aira_board():
    # 27 g frame + 18 g board; board a 4.5 cm disc 15 mm under the frame's CoM.
    m1, m2, r, dz = 0.027, 0.018, 0.045, 0.015
    mu = m1 * m2 / (m1 + m2)  # two-body reduced mass for the parallel-axis shift
    assert PALM_DRONE.mass_kg == pytest.approx(m1 + m2)
    Ixx, Iyy, Izz = PALM_DRONE.inertia_kg_m2
    assert Ixx == pytest.approx(1.43e-5 + m2 * r**2 / 4 + mu * dz**2)
    assert Iyy == pytest.approx(Ixx)
    assert Izz == pytest.approx(2.89e-5 + m2 * r**2 / 2)
    # "Stronger motors": the stock Crazyflie's thrust-to-weight ratio is kept.
    ratio = 4 * PALM_DRONE.max_thrust_per_rotor_n / (PALM_DRONE.mass_kg * G)
    assert ratio == pytest.approx(4 * (0.0915 + 0.0677) / (0.027 * G))


def test_mini2_inertia_component_model():
    m, arm = DJI_MINI_2.mass_kg, DJI_MINI_2.arm_length_m
    assert m == pytest.approx(0.249) and arm == pytest.approx(0.1065)
    ring = (m - 0.185) * arm**2  # four rotor sets at 45 deg: r^2 / 2 about x, y
    box = 0.185 / 12 * np.array([0.06**2 + 0.05**2, 0.14**2 + 0.05**2, 0.14**2 + 0.06**2])
    np.testing.assert_allclose(DJI_MINI_2.inertia_kg_m2, box + [ring / 2, ring / 2, ring])
    # A flat quadrotor: Izz close to Ixx + Iyy (perpendicular-axis theorem, thin bodies).
    assert DJI_MINI_2.inertia_kg_m2[2] < sum(DJI_MINI_2.inertia_kg_m2[:2])


@pytest.mark.parametrize("name", VEHICLES)
def test_params_yaml_round_trip_and_sanity(name):
    p = vehicle_params(name)
    # Every field is a YAML-typed value: a dump loads back over the other vehicle.
    other = vehicle_params("mini2" if name == "palm" else "palm")
    again = yaml_load_typed(data=yaml_dump_typed(p), defaults=other)
    assert again == p
    # Can hover with margin, and the controller's lift ceiling is above hover.
    assert 4 * p.max_thrust_per_rotor_n > 1.5 * p.mass_kg * G
    assert MAX_LIFT_FRACTION * 4 * p.max_thrust_per_rotor_n > p.mass_kg * G


# ----------------------------------------------------------------------------------
# Mixer.
# ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", VEHICLES)
def test_mixer_hover_and_inverse(name):
    p = vehicle_params(name)
    np.testing.assert_allclose(mix_x(p, p.mass_kg * G, [0, 0, 0]),
                               np.full(4, p.mass_kg * G / 4))
    assert hover_thrust_per_rotor_n(p) == pytest.approx(p.mass_kg * G / 4)
    rng = np.random.default_rng(7)
    for _ in range(20):
        T = p.mass_kg * G * rng.uniform(0.8, 1.2)
        tau = rng.normal(size=3) * [1e-3 * p.mass_kg, 1e-3 * p.mass_kg, 1e-5 * p.mass_kg]
        f = mix_x(p, T, tau)
        assert np.all(f > 0) and np.all(f < p.max_thrust_per_rotor_n)  # unsaturated
        T2, tau2 = body_wrench_from_thrusts(p, f)
        assert T2 == pytest.approx(T)
        np.testing.assert_allclose(tau2, tau, atol=1e-15)


def test_mixer_sign_patterns():
    p = PALM_DRONE
    hover = p.mass_kg * G / 4
    # Rotors: 0 front-right, 1 rear-left, 2 front-left, 3 rear-right.
    d_roll = mix_x(p, p.mass_kg * G, [1e-3, 0, 0]) - hover
    np.testing.assert_array_equal(np.sign(d_roll), [-1, 1, 1, -1])  # left side up: +x roll
    lever = p.arm_length_m / math.sqrt(2)
    assert d_roll[1] == pytest.approx(1e-3 / (4 * lever))
    d_pitch = mix_x(p, p.mass_kg * G, [0, 1e-3, 0]) - hover
    np.testing.assert_array_equal(np.sign(d_pitch), [-1, 1, -1, 1])  # rear up: nose down
    d_yaw = mix_x(p, p.mass_kg * G, [0, 0, 1e-4]) - hover
    np.testing.assert_array_equal(np.sign(d_yaw), [-1, -1, 1, 1])  # clockwise rotors up
    assert d_yaw[2] == pytest.approx(1e-4 / (4 * p.moment_ratio_m))


def test_mixer_clipping_and_yaw_desaturation():
    p = PALM_DRONE
    f_max = p.max_thrust_per_rotor_n
    np.testing.assert_allclose(mix_x(p, 10 * f_max, [0, 0, 0]), np.full(4, f_max))
    np.testing.assert_allclose(mix_x(p, -1.0, [0, 0, 0]), np.zeros(4))
    # Near full collective, a big yaw demand is scaled down so no rotor saturates and
    # the collective thrust and zero roll/pitch survive.
    T = 3.6 * f_max
    f = mix_x(p, T, [0, 0, 1.0])
    assert np.all(f <= f_max + 1e-12) and np.all(f >= 0)
    T2, tau2 = body_wrench_from_thrusts(p, f)
    assert T2 == pytest.approx(T)
    np.testing.assert_allclose(tau2[:2], 0, atol=1e-15)
    assert tau2[2] == pytest.approx(p.moment_ratio_m * 4 * (f_max - T / 4))
    assert f.max() == pytest.approx(f_max)


# ----------------------------------------------------------------------------------
# Control law.
# ----------------------------------------------------------------------------------


def _law(p, R=np.eye(3), w=(0, 0, 0), v=(0, 0, 0), v_sp=(0, 0, 0), yaw_des=0.0,
         yaw_rate=0.0):
    return cascaded_control(p, FlightControllerGains.for_vehicle(p), R, w, v, v_sp,
                            yaw_des, yaw_rate, G)


@pytest.mark.parametrize("name", VEHICLES)
def test_law_hover_commands_weight_and_level(name):
    p = vehicle_params(name)
    yaw = 0.7
    cmd = _law(p, R=RotationMatrix.MakeZRotation(yaw).matrix(), yaw_des=yaw)
    assert cmd.collective_thrust_n == pytest.approx(p.mass_kg * G)
    np.testing.assert_allclose(cmd.torque_B, 0, atol=1e-15)
    np.testing.assert_allclose(cmd.R_WD, RotationMatrix.MakeZRotation(yaw).matrix(),
                               atol=1e-12)
    np.testing.assert_allclose(cmd.a_WB_W_des, 0, atol=1e-12)
    gains = FlightControllerGains.for_vehicle(p)
    f = rotor_thrusts_for_setpoint(p, gains, RotationMatrix.MakeZRotation(yaw).matrix()
                                   .tolist(), [0, 0, 0], [0, 0, 0], [0, 0, 0], yaw, 0, G)
    np.testing.assert_allclose(f, np.full(4, p.mass_kg * G / 4))


def test_law_attitude_error_torque_closed_form():
    # Rolled by theta about x with a level setpoint: e_R = (sin theta, 0, 0).
    p = PALM_DRONE
    gains = FlightControllerGains.for_vehicle(p)
    theta = 0.1
    cmd = _law(p, R=RotationMatrix.MakeXRotation(theta).matrix())
    assert cmd.torque_B[0] == pytest.approx(-p.inertia_kg_m2[0] * gains.attitude_gain_1_s2
                                            * math.sin(theta))
    assert abs(cmd.torque_B[1]) < 1e-12
    # Thrust is the vertical share the tilted rotor plane delivers.
    assert cmd.collective_thrust_n == pytest.approx(p.mass_kg * G * math.cos(theta))
    # Yaw-rate feedforward: spinning at the commanded rate gives no yaw torque, so a
    # wrong frame for w would show up here.
    spin = _law(p, w=(0, 0, 0.5), yaw_rate=0.5)
    assert abs(spin.torque_B[2]) < 1e-15
    still = _law(p, yaw_rate=0.5)
    assert still.torque_B[2] == pytest.approx(p.inertia_kg_m2[2] * gains.yaw_rate_gain_1_s
                                              * 0.5)


def test_law_velocity_in_heading_frame_and_limits():
    p = PALM_DRONE
    gains = FlightControllerGains.for_vehicle(p)
    # Facing +y (yaw 90 deg), "forward" is world +y: the thrust axis leans towards +y.
    R = RotationMatrix.MakeZRotation(math.pi / 2).matrix()
    cmd = _law(p, R=R, v_sp=(0.1, 0, 0), yaw_des=math.pi / 2)
    k = gains.velocity_xy_gain_1_s
    np.testing.assert_allclose(cmd.a_WB_W_des, [0, k * 0.1, 0], atol=1e-12)
    assert cmd.R_WD[1, 2] > 0 and abs(cmd.R_WD[0, 2]) < 1e-12
    # Speed limit: 10 m/s forward is clipped to max_speed.
    fast = _law(p, v_sp=(10.0, 0, 0))
    assert fast.a_WB_W_des[0] <= k * p.max_speed_m_s + 1e-12
    # Tilt limit: a huge error leans the thrust axis exactly max_tilt.
    far = _law(p, v=(-50.0, 0, 0), v_sp=(0, 0, 0))
    tilt = math.degrees(math.acos(far.R_WD[2, 2]))
    assert tilt == pytest.approx(p.max_tilt_deg)
    # A fast descent command never asks for less than MIN_LIFT_G g.
    drop = _law(p, v_sp=(0, 0, -50.0), v=(0, 0, 0))
    assert drop.collective_thrust_n >= MIN_LIFT_G * p.mass_kg * G - 1e-12


def test_advance_yaw_setpoint_integrates_clamps_and_wraps():
    assert advance_yaw_setpoint(0.1, 0.0, 0.5, 0.02, 0.5) == pytest.approx(0.11)
    # Held too far ahead of the heading: pulled back to max_error first.
    assert advance_yaw_setpoint(2.0, 0.0, 0.0, 0.02, 0.5) == pytest.approx(0.5)
    # Wraps across +-pi.
    assert advance_yaw_setpoint(math.pi - 0.01, math.pi - 0.01, 1.0, 0.02, 0.5) == \
        pytest.approx(-math.pi + 0.01)


def test_gains_follow_motor_lag():
    slow, fast = FlightControllerGains.for_vehicle(PALM_DRONE), \
        FlightControllerGains.for_vehicle(DJI_MINI_2)
    w = 1 / (2.5 * PALM_DRONE.motor_time_constant_s)
    assert slow.attitude_gain_1_s2 == pytest.approx(w**2)
    # Routh-Hurwitz of tau s^3 + s^2 + K_w s + K_R: K_w > tau K_R.
    for p, g in ((PALM_DRONE, slow), (DJI_MINI_2, fast)):
        assert g.attitude_rate_gain_1_s > p.motor_time_constant_s * g.attitude_gain_1_s2
    assert fast.velocity_xy_gain_1_s > slow.velocity_xy_gain_1_s  # faster motors


# ----------------------------------------------------------------------------------
# Drake: quadrotor and scene in a plant.
# ----------------------------------------------------------------------------------


def _quad_diagram(params, scene=None, thrust=None, time_step=0.01):
    builder = DiagramBuilder()
    plant, scene_graph = AddFlightPlant(builder, time_step)
    AddSceneToPlant(plant, scene if scene is not None else scene_mod.Scene())
    quad = AddQuadrotor(builder, plant, params)
    plant.Finalize()
    ConnectQuadrotorToPlant(builder, plant, quad)
    ConnectQuadrotorToPlant(builder, plant, quad)  # idempotent
    cmd = builder.AddSystem(ConstantVectorSource(
        np.full(4, hover_thrust_per_rotor_n(params) if thrust is None else thrust)))
    builder.Connect(cmd.get_output_port(), quad.rotor_command_input)
    return builder.Build(), plant, scene_graph, quad


def test_add_quadrotor_inertia_and_order_of_calls():
    p = DJI_MINI_2
    diagram, plant, _, quad = _quad_diagram(p)
    ctx = plant.CreateDefaultContext()
    M = plant.CalcSpatialInertia(ctx, quad.body.body_frame(), [quad.body.index()])
    assert M.get_mass() == pytest.approx(p.mass_kg)
    np.testing.assert_allclose(np.diag(M.CalcRotationalInertia().CopyToFullMatrix3()),
                               p.inertia_kg_m2, rtol=1e-12)
    assert quad.propellers.num_propellers() == 4
    assert plant.GetFloatingBaseBodies() == {quad.body.index()}
    with pytest.raises(RuntimeError, match="before plant.Finalize"):
        AddQuadrotor(DiagramBuilder(), plant, p, name="second")


def test_propellers_alone_thrust_and_drag_torque():
    p = PALM_DRONE
    _, plant, _, quad = _quad_diagram(p)
    prop = quad.propellers
    ctx = prop.CreateDefaultContext()
    f = np.array([0.10, 0.11, 0.12, 0.13])
    prop.get_command_input_port().FixValue(ctx, f)
    X_WB = RigidTransform(RollPitchYaw(0.2, -0.1, 0.5), [1.0, 2.0, 3.0])
    prop.get_body_poses_input_port().FixValue(ctx, [RigidTransform(), X_WB])
    forces = prop.get_spatial_forces_output_port().Eval(ctx)
    z_W = X_WB.rotation().matrix()[:, 2]
    total = sum(F.F_Bq_W.translational() for F in forces)
    np.testing.assert_allclose(total, f.sum() * z_W, atol=1e-15)
    # Reaction torques: counter-clockwise rotors 0, 1 push -z_B, clockwise 2, 3 +z_B.
    for F, fi, sign in zip(forces, f, (-1, -1, 1, 1)):
        np.testing.assert_allclose(F.F_Bq_W.rotational(), sign * p.moment_ratio_m * fi * z_W,
                                   atol=1e-15)
    # The same wrench about the CoM as body_wrench_from_thrusts (mixer inverse).
    tau_B = sum(np.cross(F.p_BoBq_B, X_WB.rotation().inverse() @ F.F_Bq_W.translational())
                + X_WB.rotation().inverse() @ F.F_Bq_W.rotational() for F in forces)
    np.testing.assert_allclose(tau_B, body_wrench_from_thrusts(p, f)[1], atol=1e-15)


@pytest.mark.parametrize("name", VEHICLES)
def test_motor_lag_alone_step_response(name):
    p = vehicle_params(name)
    h = 0.01
    _, _, _, quad = _quad_diagram(p, time_step=h)
    lag = quad.motor_lag
    ctx = lag.CreateDefaultContext()
    # Default state: the hover thrust, so a default context hovers.
    np.testing.assert_allclose(ctx.get_discrete_state_vector().value(),
                               np.full(4, hover_thrust_per_rotor_n(p)))
    ctx.SetDiscreteState(np.zeros(4))
    lag.get_input_port().FixValue(ctx, np.ones(4))
    tau = p.motor_time_constant_s
    steps = round(tau / h)
    assert steps * h == pytest.approx(tau)
    impulse = 0.0
    for _ in range(steps):
        impulse += lag.get_output_port().Eval(ctx)[0] * h
        ctx.SetDiscreteState(lag.EvalUniquePeriodicDiscreteUpdate(ctx).value())
    # Actual thrust reaches 1 - 1/e = 63 % at t = tau, exactly (exact discretisation).
    np.testing.assert_allclose(ctx.get_discrete_state_vector().value(), 1 - math.exp(-1))
    # The output is the step-averaged thrust: its impulse equals the continuous lag's,
    # integral of 1 - exp(-t / tau) over [0, tau] = tau / e.
    assert impulse == pytest.approx(tau / math.e, rel=1e-12)


def test_state_ordering_velocities_in_world():
    p = PALM_DRONE
    diagram, plant, _, quad = _quad_diagram(p)
    ctx = plant.CreateDefaultContext()
    R = RotationMatrix(RollPitchYaw(0.3, 0.2, 1.0))
    plant.SetFreeBodyPose(ctx, quad.body, RigidTransform(R, [1, 2, 3]))
    w_W, v_W = np.array([0.1, -0.2, 0.3]), np.array([1.0, 2.0, -3.0])
    plant.SetFreeBodySpatialVelocity(ctx, quad.body, SpatialVelocity(w_W, v_W))
    x = plant.get_state_output_port(quad.model_instance).Eval(ctx)
    np.testing.assert_allclose(x[0:4], R.ToQuaternion().wxyz())
    np.testing.assert_allclose(x[4:7], [1, 2, 3])
    np.testing.assert_allclose(x[7:10], w_W)
    np.testing.assert_allclose(x[10:13], v_W)


def test_open_loop_hover_command_holds_still():
    diagram, plant, _, quad = _quad_diagram(PALM_DRONE)
    sim = Simulator(diagram)
    sim.AdvanceTo(2.0)
    X = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(sim.get_context()), quad.body)
    np.testing.assert_allclose(X.translation(), [0, 0, 1], atol=1e-9)


def _drop(params, scene, p_start, duration=1.5):
    """Drops the unpowered drone; (heights over time, final pose, final speed)."""
    diagram, plant, _, quad = _quad_diagram(params, scene, thrust=0.0)
    sim = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetFreeBodyPose(ctx, quad.body, RigidTransform(p_start))
    lag_ctx = quad.motor_lag.GetMyMutableContextFromRoot(sim.get_mutable_context())
    lag_ctx.SetDiscreteState(np.zeros(4))  # motors already off
    z = []
    for k in range(1, int(duration / 0.01) + 1):
        sim.AdvanceTo(0.01 * k)
        z.append(plant.EvalBodyPoseInWorld(ctx, quad.body).translation()[2])
    v = plant.EvalBodySpatialVelocityInWorld(ctx, quad.body)
    return np.array(z), plant.EvalBodyPoseInWorld(ctx, quad.body), np.linalg.norm(
        v.translational())


@pytest.mark.parametrize("name", VEHICLES)
def test_drop_onto_floor_comes_to_rest(name):
    p = vehicle_params(name)
    rest = rest_height_m(p)
    z, X, speed = _drop(p, scene_mod.Scene(), [0, 0, rest + 0.05])
    first = int(np.argmax(z < rest + 1e-3))  # first contact sample
    assert z.min() > rest - 0.005  # penetrates less than 5 mm
    assert z[first:].max() < rest + 0.005  # does not bounce away
    assert z[-1] == pytest.approx(rest, abs=5e-4)
    assert speed < 1e-3
    np.testing.assert_allclose(X.rotation().matrix(), np.eye(3), atol=1e-4)


def test_drop_onto_station_pad_in_hall():
    scene = load_scene("scenes/los_hall.yaml")
    p = PALM_DRONE
    top = scene.station.position[2]
    z, X, speed = _drop(p, scene, [0.01, -0.02, top + rest_height_m(p) + 0.05])
    assert z[-1] == pytest.approx(top + rest_height_m(p), abs=5e-4)
    assert z.min() > top + rest_height_m(p) - 0.005
    assert speed < 1e-3


def test_scene_geometry_registered():
    scene = load_scene("scenes/los_hall.yaml")
    builder = DiagramBuilder()
    plant, scene_graph = AddFlightPlant(builder)
    AddSceneToPlant(plant, scene)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    ids = {inspector.GetName(g).split("::")[-1]: g
           for g in inspector.GetAllGeometryIds(Role.kProximity)}
    expected = {"floor", "ceiling", "wall_x_min", "wall_x_max", "wall_y_min", "wall_y_max",
                "station_glass"} | {f"station_leg_{i}" for i in range(4)}
    assert expected <= set(ids)
    glass = inspector.GetShape(ids["station_glass"])
    assert isinstance(glass, Box)
    np.testing.assert_allclose(glass.size(), [0.20, 0.25, scene.station.glass_thickness_m])
    X_WG = inspector.GetPoseInFrame(ids["station_glass"])
    assert X_WG.translation()[2] + 0.5 * glass.size()[2] == pytest.approx(
        scene.station.position[2])
    # Floor top at the room's min z; the legs reach from the floor to the glass.
    floor = inspector.GetShape(ids["floor"])
    assert inspector.GetPoseInFrame(ids["floor"]).translation()[2] + 0.5 * floor.size()[2] \
        == pytest.approx(scene.room.min[2])
    leg = inspector.GetShape(ids["station_leg_0"])
    assert leg.size()[2] == pytest.approx(scene.station.position[2]
                                          - scene.station.glass_thickness_m)
    # The ceiling is not drawn (a camera above sees in); the glass is translucent.
    illustrated = {inspector.GetName(g).split("::")[-1]
                   for g in inspector.GetAllGeometryIds(Role.kIllustration)}
    assert "ceiling" not in illustrated and "station_glass" in illustrated
    # No room: a half space is the ground.
    builder = DiagramBuilder()
    plant, scene_graph = AddFlightPlant(builder)
    AddSceneToPlant(plant, scene_mod.Scene())
    plant.Finalize()
    shapes = [scene_graph.model_inspector().GetShape(g) for g in
              scene_graph.model_inspector().GetAllGeometryIds(Role.kProximity)]
    assert any(isinstance(s, HalfSpace) for s in shapes)


def test_drop_onto_yawed_box_and_stl_mesh(tmp_path):
    # A mesh obstacle from an STL file (any trimesh format) and a yawed box: the drone
    # comes to rest on top of each.
    mesh_file = tmp_path / "block.stl"
    trimesh.creation.box(extents=[0.6, 0.6, 0.3]).export(mesh_file)
    scene = scene_mod.Scene(
        boxes=[scene_mod.Box(center=[2.0, 0.0, 0.25], size=[0.6, 0.4, 0.5], yaw_deg=30.0)],
        meshes=[scene_mod.MeshObstacle(file=str(mesh_file), position=[-2.0, 0.0, 0.3],
                                       scale=2.0)])
    p = PALM_DRONE
    rest = rest_height_m(p)
    z, _, speed = _drop(p, scene, [2.0, 0.0, 0.5 + rest + 0.05])
    assert z[-1] == pytest.approx(0.5 + rest, abs=5e-4) and speed < 1e-3
    # Mesh centred at z 0.3 with half height 0.15 * 2: top at 0.6.
    z, _, speed = _drop(p, scene, [-2.0, 0.0, 0.6 + rest + 0.05])
    assert z[-1] == pytest.approx(0.6 + rest, abs=5e-4) and speed < 1e-3


def test_motor_lag_on_a_continuous_plant():
    p = PALM_DRONE
    builder = DiagramBuilder()
    plant, _ = AddFlightPlant(builder, 0.0)
    quad = AddQuadrotor(builder, plant, p)
    lag = quad.motor_lag
    ctx = lag.CreateDefaultContext()
    assert ctx.num_continuous_states() == 4 and ctx.num_discrete_state_groups() == 0
    lag.get_input_port().FixValue(ctx, np.full(4, 0.2))
    x = ctx.get_continuous_state_vector().CopyToVector()
    np.testing.assert_allclose(lag.EvalTimeDerivatives(ctx).CopyToVector(),
                               (0.2 - x) / p.motor_time_constant_s)
    np.testing.assert_allclose(lag.get_output_port().Eval(ctx), x)
