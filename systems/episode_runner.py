"""Runs one landing episode and turns its logs into an EpisodeResult."""

import time
from pathlib import Path

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from aira_drake import episode, frames, guidance, vehicle
from aira_drake.geometry import SceneGeometry
from aira_drake.scenario import Scenario, load_scenario_scene, resolved_start
from systems import diagram as names
from systems.diagram import MakeLandingDiagram

# The drone counts as resting on a surface when its underside is within this height of
# it and it moves slower than REST_SPEED_M_S for REST_DURATION_S.
REST_GAP_M = 0.02  # m, above the collision box's half height (contact settles to ~mm)
REST_SPEED_M_S = 0.05  # m/s
REST_DURATION_S = 0.25  # s, rules out a bounce passing through zero speed


def run_episode(scenario: Scenario, **kwargs) -> episode.EpisodeResult:
    """Simulates `scenario` to touchdown, loss or timeout (as fast as possible)."""
    return simulate_episode(scenario, **kwargs)[0]


def simulate_episode(scenario: Scenario, *, meshcat=None, html_path=None, scene=None,
                     geometry=None, realtime_rate: float = 0.0):
    """(EpisodeResult, logs) of one episode; logs as returned by episode_logs."""
    setup_start = time.perf_counter()
    scene = scene if scene is not None else load_scenario_scene(scenario)
    geometry = geometry if geometry is not None else SceneGeometry.from_scene(scene)
    diagram = MakeLandingDiagram(scenario, meshcat, scene=scene, geometry=geometry)
    plant = diagram.GetSubsystemByName(names.PLANT)
    guide = diagram.GetSubsystemByName(names.GUIDANCE)
    params = vehicle.vehicle_params(scenario.vehicle)

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(scenario.seed))
    plant_context = plant.GetMyMutableContextFromRoot(context)
    guide_context = guide.GetMyContextFromRoot(context)
    (body_index,) = plant.GetFloatingBaseBodies()
    body = plant.get_body(body_index)
    p_W0, yaw0 = resolved_start(scenario, scene)
    plant.SetFreeBodyPose(plant_context, body,
                          RigidTransform(RotationMatrix.MakeZRotation(yaw0), p_W0))
    state_port = plant.get_state_output_port(body.model_instance())
    phase_port = guide.get_phase_output_port()
    lost_index = guidance.PHASES.index("lost")
    floor_z = scene.room.min[2] if scene.room is not None else 0.0
    half_height = 0.5 * params.collision_box_m[2]

    # Above the highest support the drone cannot be resting: a cheap test every step.
    highest_rest_z = half_height + REST_GAP_M + max(
        floor_z, scene.station.position[2] if scene.station is not None else floor_z)
    rest = {"since": None, "touchdown": None}
    # Crashes: the collision box against walls, ceiling and obstacles at the flight
    # controller's rate (the rate at which the drone could react), not every plant step.
    watch = episode.CrashWatch(geometry, params.collision_box_m)
    control_period = 1.0 / scenario.controller_rate_hz
    crash = {"next_check": 0.0, "point": None}

    def monitor(root_context):
        if phase_port.Eval(guide_context)[0] == lost_index:
            return EventStatus.ReachedTermination(diagram, "lost")
        x = state_port.Eval(plant_context)
        t = root_context.get_time()
        if t >= crash["next_check"] - 1e-9:
            crash["next_check"] = t + control_period
            if watch.may_touch(x[4:7]):
                point = watch.contact_point(frames.rotation_from_quaternion_wxyz(x[0:4]),
                                            x[4:7])
                if point is not None:
                    crash["point"] = point
                    return EventStatus.ReachedTermination(diagram, "crashed")
        if x[6] > highest_rest_z:
            rest["since"] = None
            return EventStatus.Succeeded()
        p_WB, v_WB = x[4:7], x[10:13]
        support_z = floor_z
        if episode.on_pad(p_WB, scene.station):
            support_z = scene.station.position[2]
        resting = (p_WB[2] - half_height - support_z < REST_GAP_M
                   and np.linalg.norm(v_WB) < REST_SPEED_M_S)
        if not resting:
            rest["since"] = None
        elif rest["since"] is None:
            rest["since"] = (t, np.array(p_WB))
        elif t - rest["since"][0] >= REST_DURATION_S:
            rest["touchdown"] = rest["since"]
            return EventStatus.ReachedTermination(diagram, "touchdown")
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    simulator.set_target_realtime_rate(realtime_rate)  # 0: as fast as possible
    simulator.Initialize()
    if meshcat is not None and html_path is not None:
        # Record for the HTML replay; keep drawing live too when someone is watching.
        meshcat.StartRecording(set_visualizations_while_recording=realtime_rate > 0)
    setup_time = time.perf_counter() - setup_start

    loop_start = time.perf_counter()
    if crash["point"] is None:  # Initialize runs the monitor but ignores a termination
        simulator.AdvanceTo(scenario.duration_s)
    wall_time = time.perf_counter() - loop_start
    sim_time = context.get_time()

    if meshcat is not None and html_path is not None:
        from systems.visualization import SaveHtmlReplay

        SaveHtmlReplay(meshcat, html_path)

    phase_log = diagram.GetSubsystemByName(names.LOG_PHASE).FindLog(context)
    phases = episode.phase_changes(phase_log.sample_times(), phase_log.data()[0],
                                   guidance.PHASES)
    _, p_end, _, _ = frames.split_drone_state(state_port.Eval(plant_context))
    touchdown = rest["touchdown"]
    lost = int(phase_port.Eval(guide_context)[0]) == lost_index
    outcome = episode.classify_outcome(
        touched_down=touchdown is not None,
        p_touchdown_W=None if touchdown is None else touchdown[1],
        station=scene.station, lost=lost, crash_point=crash["point"])
    result = episode.EpisodeResult(
        outcome=outcome,
        landing_error_m=(None if touchdown is None
                         else episode.landing_error_m(touchdown[1], scene.station)),
        landing_time_s=None if touchdown is None else float(touchdown[0]),
        sim_time_s=float(sim_time), wall_time_s=float(wall_time),
        setup_time_s=float(setup_time), phases=phases,
        final_position_m=[float(v) for v in p_end],
        start_position_m=[float(v) for v in p_W0],
        scene=str(Path(scenario.scene_file).name), rig=scenario.rig,
        vehicle=scenario.vehicle, seed=int(scenario.seed),
        crash_point_m=None if crash["point"] is None else [float(v) for v in crash["point"]],
        los_jumps_s=[float(t) for t in guide.law_state(guide_context).los_jumps])
    return result, episode_logs(diagram, context)


def episode_logs(diagram, context) -> dict:
    """The logged signals of a finished episode, as numpy arrays keyed by name."""
    logs = {}
    for name in (names.LOG_STATE, names.LOG_READINGS, names.LOG_PHASE, names.LOG_TILT):
        log = diagram.GetSubsystemByName(name).FindLog(context)
        logs[name] = (log.sample_times().copy(), log.data().copy())
    return logs
