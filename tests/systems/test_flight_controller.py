"""FlightController alone, and the closed loop (plant + propellers + lag + controller)."""

import math

import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator

from aira_drake.scene.loading import load_scene
from aira_drake.frames import wrap_angle
from aira_drake.vehicle.airframe import hover_thrust_per_rotor_n, vehicle_params
from aira_drake.vehicle import land_detector
from aira_drake.vehicle.control import FlightControllerGains, yaw_of
from aira_drake.vehicle.land_detector import LandDetectorParams
from systems.plant.flight_controller import FlightController, MakeFlightDiagram
from systems.plant.quadrotor import rest_height_m

G = 9.81
VEHICLES = ["palm", "mini2"]


def _state(R=RotationMatrix(), p=(0, 0, 1), w=(0, 0, 0), v=(0, 0, 0)):
    return np.concatenate([R.ToQuaternion().wxyz(), p, w, v])


# ----------------------------------------------------------------------------------
# The system alone.
# ----------------------------------------------------------------------------------


def test_controller_alone_ports_and_hover_update():
    p = vehicle_params("palm")
    rate = 50.0
    ctrl = FlightController(p, rate_hz=rate, gravity_m_s2=G)
    ctx = ctrl.CreateDefaultContext()
    assert ctrl.get_drone_state_input_port().get_name() == "drone_state"
    assert ctrl.get_setpoint_input_port().get_name() == "setpoint"
    out = ctrl.get_rotor_thrust_command_output_port()
    assert out.get_name() == "rotor_thrust_command"
    # Default state: hover thrust held.
    np.testing.assert_allclose(out.Eval(ctx), np.full(4, hover_thrust_per_rotor_n(p, G)))
    yaw = 0.4
    ctrl.get_drone_state_input_port().FixValue(ctx, _state(RotationMatrix.MakeZRotation(yaw)))
    ctrl.get_setpoint_input_port().FixValue(ctx, [0, 0, 0, 0.5])
    ctrl.ExecuteInitializationEvents(ctx)  # heading setpoint := current heading
    assert ctx.get_discrete_state(1).GetAtIndex(0) == pytest.approx(yaw)
    update = ctrl.EvalUniquePeriodicDiscreteUpdate(ctx)
    # Level at the setpoint heading: weight shared equally, plus the yaw-rate damping
    # term (the vehicle is not yet turning): clockwise rotors 2, 3 speed up.
    f = update.get_vector(0).value()
    assert f.sum() == pytest.approx(p.mass_kg * G)
    assert f[2] == pytest.approx(f[3]) and f[0] == pytest.approx(f[1]) and f[2] > f[0]
    # Heading setpoint integrates the yaw-rate setpoint over one period.
    assert update.get_vector(1).GetAtIndex(0) == pytest.approx(yaw + 0.5 / rate)


def test_controller_alone_levels_a_rolled_vehicle():
    p = vehicle_params("mini2")
    ctrl = FlightController(p)
    ctx = ctrl.CreateDefaultContext()
    # Rolled +0.1 rad about x: left side (+y) up, right side down. Levelling needs a
    # -x torque, i.e. the right-hand rotors pushing harder.
    ctrl.get_drone_state_input_port().FixValue(ctx, _state(RotationMatrix.MakeXRotation(0.1)))
    ctrl.get_setpoint_input_port().FixValue(ctx, np.zeros(4))
    f = ctrl.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).value()
    # Rotors 0 (front-right) and 3 (rear-right) above 1 and 2 (left side).
    assert min(f[0], f[3]) > max(f[1], f[2])


# ----------------------------------------------------------------------------------
# Closed loop.
# ----------------------------------------------------------------------------------


class _Flight:
    """A MakeFlightDiagram simulation with helpers to set the start and read the state."""

    def __init__(self, name, *, p_W=(0, 0, 1), rpy=(0, 0, 0), rate_hz=None, scene=None):
        self.params = vehicle_params(name)
        kw = {} if rate_hz is None else {"rate_hz": rate_hz}
        self.diagram = MakeFlightDiagram(self.params, scene, **kw)
        self.sim = Simulator(self.diagram)
        self.ctx = self.sim.get_mutable_context()
        plant = self.diagram.GetSubsystemByName("plant")
        plant.SetFreeBodyPose(plant.GetMyMutableContextFromRoot(self.ctx),
                              plant.GetBodyByName("body"),
                              RigidTransform(RollPitchYaw(rpy), p_W))
        self.setpoint([0, 0, 0, 0])
        self.sim.Initialize()

    def setpoint(self, sp):
        self.diagram.GetInputPort("setpoint").FixValue(self.ctx, np.asarray(sp, float))

    def state(self):
        x = self.diagram.GetOutputPort("drone_state").Eval(self.ctx)
        R = RotationMatrix(Quaternion(x[0:4] / np.linalg.norm(x[0:4]))).matrix()
        return R, x[4:7].copy(), x[7:10].copy(), x[10:13].copy()

    def run(self, duration, every=0.05):
        """Advances by duration; returns the positions at every `every` s."""
        t0 = self.ctx.get_time()
        out = []
        for k in range(1, int(round(duration / every)) + 1):
            self.sim.AdvanceTo(t0 + k * every)
            out.append(self.state()[1])
        return np.array(out)


@pytest.mark.parametrize("name", VEHICLES)
def test_hover_recovers_from_a_tilt_and_stays_put(name):
    flight = _Flight(name, p_W=(0.5, -0.3, 1.0), rpy=(math.radians(1.0), 0, 0.3))
    p = flight.run(5.0)
    assert np.max(np.linalg.norm(p - [0.5, -0.3, 1.0], axis=1)) < 0.02
    R, _, w, v = flight.state()
    assert np.linalg.norm(v) < 1e-3 and np.linalg.norm(w) < 1e-3
    assert R[2, 2] == pytest.approx(1.0, abs=1e-6)  # level
    assert yaw_of(R) == pytest.approx(0.3, abs=1e-3)  # heading held


@pytest.mark.parametrize("name", VEHICLES)
def test_yaw_then_forward_in_heading_frame(name):
    flight = _Flight(name)
    flight.setpoint([0, 0, 0, 0.5])
    flight.run(1.0)
    flight.setpoint([0, 0, 0, 0])
    flight.run(0.5)
    R, _, _, _ = flight.state()
    yaw = yaw_of(R)
    assert wrap_angle(yaw) == pytest.approx(0.5, abs=0.035)  # ~0.5 rad, small overshoot
    flight.setpoint([0.5, 0, 0, 0])
    flight.run(2.0)
    R, _, _, v = flight.state()
    # The heading settles on the integrated yaw-rate setpoint, 0.5 rad/s x 1 s.
    yaw = yaw_of(R)
    assert yaw == pytest.approx(0.5, abs=0.005)
    expected = 0.5 * np.array([math.cos(yaw), math.sin(yaw), 0.0])  # H's x in W
    assert np.linalg.norm(v - expected) < 0.05  # within 10 % of 0.5 m/s


@pytest.mark.parametrize("name", VEHICLES)
def test_descent_ends_resting_on_the_floor(name):
    flight = _Flight(name, p_W=(0, 0, 0.4))
    flight.setpoint([0, 0, -0.3, 0])
    z = flight.run(2.5, every=0.01)[:, 2]
    rest = rest_height_m(flight.params)
    R, p_W, w, v = flight.state()
    assert z.min() > rest - 0.005  # no penetration beyond 5 mm
    assert p_W[2] == pytest.approx(rest, abs=1e-3)
    assert p_W[2] == pytest.approx(0.5 * flight.params.collision_box_m[2], abs=2e-3)
    assert np.linalg.norm(v) < 1e-3 and R[2, 2] == pytest.approx(1.0, abs=1e-6)


def test_descent_onto_the_station_pad():
    scene = load_scene("scenes/los_hall.yaml")
    flight = _Flight("palm", p_W=(0.02, 0.03, 0.5), scene=scene)
    flight.setpoint([0, 0, -0.3, 0])
    flight.run(2.5)
    _, p_W, _, v = flight.state()
    assert p_W[2] == pytest.approx(scene.station.position[2] + rest_height_m(flight.params),
                                   abs=1e-3)
    assert np.linalg.norm(v) < 1e-3


def _land_stage(flight):
    controller = flight.diagram.GetSubsystemByName("flight_controller")
    return int(controller.GetMyContextFromRoot(flight.ctx).get_discrete_state(3).GetAtIndex(0))


@pytest.mark.parametrize("name", VEHICLES)
def test_the_land_detector_stops_the_motors_after_touchdown_and_never_in_the_air(name):
    """A descent commanded from hover at 1 m flies on (the start of a descent is the
    longest the drone spends with a descent commanded and no vertical speed); on the
    floor, ground contact holds and the motors stop within the detector's trigger
    times (PX4's 350 + 250 ms), the drone resting level where it touched."""
    flight = _Flight(name, p_W=(0, 0, 1.0))
    flight.setpoint([0, 0, -0.25, 0])
    stages, speeds = [], []
    for _ in range(int(2.0 / 0.02)):  # 1 m at 0.25 m/s: still 0.5 m up at 2 s
        flight.run(0.02, every=0.02)
        stages.append(_land_stage(flight))
        speeds.append(flight.state()[3][2])
    assert max(stages) == land_detector.FLYING
    assert min(speeds) < -0.2
    thrusts = flight.diagram.GetOutputPort("rotor_thrust")
    t_contact = None
    while flight.ctx.get_time() < 8.0 and _land_stage(flight) != land_detector.MOTORS_OFF:
        flight.run(0.02, every=0.02)
        if t_contact is None and flight.state()[1][2] < rest_height_m(flight.params) + 2e-3:
            t_contact = flight.ctx.get_time()
    assert _land_stage(flight) == land_detector.MOTORS_OFF
    params = LandDetectorParams()
    # the trigger times, and up to 0.5 s of bounce after the first contact (a bounce
    # restarts the timer)
    assert flight.ctx.get_time() - t_contact < (params.ground_contact_s
                                                + params.motors_off_after_s + 0.5)
    flight.run(0.5)
    R, p_W, _, v = flight.state()
    assert np.all(thrusts.Eval(flight.ctx) < 1e-3 * flight.params.mass_kg * G)
    assert p_W[2] == pytest.approx(rest_height_m(flight.params), abs=1e-3)
    assert np.linalg.norm(v) < 1e-3 and R[2, 2] == pytest.approx(1.0, abs=1e-6)


def test_the_land_detector_stages():
    params = LandDetectorParams()
    weight = 1.0
    assert land_detector.on_ground(params, -0.25, 0.0, 0.9 * weight, weight)
    assert not land_detector.on_ground(params, -0.25, -0.2, 0.9 * weight, weight)  # sinking
    assert not land_detector.on_ground(params, 0.0, 0.0, 0.9 * weight, weight)  # hovering
    assert not land_detector.on_ground(params, -0.25, 0.0, 1.1 * weight, weight)
    # a slow glide tracked with a little lag is not a stop
    assert not land_detector.on_ground(params, -0.12, -0.09, 0.99 * weight, weight)
    stage, held, dt = land_detector.FLYING, 0.0, 0.02
    seen = []
    for contact in [True] * 10 + [False] + [True] * 40:
        stage, held = land_detector.next_stage(params, stage, held, contact, dt)
        seen.append(stage)
    # the break at the 11th sample restarts the timer: contact after 0.35 s more, the
    # motors off 0.25 s after that, and latched
    assert seen[:11] == [land_detector.FLYING] * 11
    assert seen.index(land_detector.GROUND_CONTACT) == 11 + 17
    assert seen.index(land_detector.MOTORS_OFF) == 11 + 29
    assert land_detector.next_stage(params, land_detector.MOTORS_OFF, 1.0, False, dt)[0] \
        == land_detector.MOTORS_OFF
    assert LandDetectorParams(ground_contact_s=0.0).problems() == [
        "ground_contact_s: must be > 0, got 0.0"]
    with pytest.raises(ValueError, match="land_detector.ground_contact_s"):
        FlightController(vehicle_params("palm"),
                         land_detector=LandDetectorParams(ground_contact_s=-1.0))


@pytest.mark.parametrize("name", VEHICLES)
def test_default_rate_tracks_like_double_rate(name):
    # The claim behind DEFAULT_CONTROLLER_RATE_HZ: 50 Hz tracks a velocity step like
    # 100 Hz does (within 2 % of the step) at 0.5 s, mid-transient.
    v = []
    for rate in (50.0, 100.0):
        flight = _Flight(name, rate_hz=rate)
        flight.setpoint([0.5, 0, 0, 0])
        flight.run(0.5)
        v.append(flight.state()[3][0])
    assert 0.2 < v[0] < 0.5
    assert v[0] == pytest.approx(v[1], abs=0.01)


def test_custom_gains_change_the_response():
    # Gains are used (not just stored): a 4x slower velocity loop lags further behind.
    p = vehicle_params("palm")
    slow = FlightControllerGains.for_vehicle(p)
    slow.velocity_xy_gain_1_s /= 4
    diagram = MakeFlightDiagram(p, gains=slow)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.GetInputPort("setpoint").FixValue(ctx, [0.5, 0, 0, 0])
    sim.AdvanceTo(1.0)
    v_slow = diagram.GetOutputPort("drone_state").Eval(ctx)[10]
    fast = _Flight("palm")
    fast.setpoint([0.5, 0, 0, 0])
    fast.run(1.0)
    assert v_slow < 0.6 * fast.state()[3][0]
