"""Meshcat marker of the opening the drone is making for (aira_drake.scene.openings).

While guidance flies the drone horizontally, the marker stands where the drone's path
first comes into direct sight of the bulb: the door or corner it is heading for out of
sight of the bulb, or, once in sight, the drone's own position (the marker then rides
along with it). A thin line joins the drone to it. The scene and the bulb's position
are the viewer's knowledge; guidance never reads this system.

Every change is sent with time_in_recording, so the HTML replay shows it.
"""

import math

import numpy as np
from pydrake.geometry import Box, Cylinder, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem

from aira_drake import frames
from aira_drake.scene.openings import opening_ahead

OPENING_PATH = "/light/heading_for"  # outside /aira, which the overlay clears at start
MARKER_RGBA = (0.1, 0.9, 1.0, 0.55)  # cyan, translucent: a target, not an object
MARKER_RADIUS_M = 0.12  # m, about a palm drone's size
MARKER_HEIGHT_M = 0.02  # m, a flat disc at the drone's height
LINE_WIDTH_M = 0.01  # m
# m/s, the horizontal setpoint below which the drone is not going anywhere (sweeps,
# turns, hover): the marker is hidden then.
MOVING_SETPOINT_M_S = 0.05
PUBLISH_PERIOD_S = 0.2  # s, 5 Hz: one visibility march (~100 rays) per publish


class OpeningMarker(LeafSystem):
    """Draws the target opening of the drone's current horizontal heading.

    .. pydrake_system::

        name: OpeningMarker
        input_ports:
        - drone_state
        - setpoint

    drone_state: (13,) free-body state (aira_drake.frames). setpoint: (4,) guidance's
    velocity setpoint in the heading frame H [m/s] and yaw rate [rad/s].
    """

    def __init__(self, meshcat, geometry, light_positions_W,
                 publish_period_s: float = PUBLISH_PERIOD_S):
        super().__init__()
        self._meshcat = meshcat
        self._geometry = geometry
        self._lights = np.asarray(light_positions_W, float).reshape(-1, 3)
        self._state_port = self.DeclareVectorInputPort("drone_state", frames.STATE_SIZE)
        self._setpoint_port = self.DeclareVectorInputPort("setpoint", 4)
        self.DeclareInitializationPublishEvent(self._on_initialize)
        self.DeclarePeriodicPublishEvent(publish_period_s, 0.0, self._publish)

    def get_drone_state_input_port(self):
        return self._state_port

    def get_setpoint_input_port(self):
        return self._setpoint_port

    def _on_initialize(self, context):
        m = self._meshcat
        m.SetObject(f"{OPENING_PATH}/disc", Cylinder(MARKER_RADIUS_M, MARKER_HEIGHT_M),
                    Rgba(*MARKER_RGBA))
        # A unit-length box along x, stretched to the distance by its "scale" property.
        m.SetObject(f"{OPENING_PATH}/line/box", Box(1.0, LINE_WIDTH_M, LINE_WIDTH_M),
                    Rgba(*MARKER_RGBA))
        m.SetTransform(f"{OPENING_PATH}/line/box", RigidTransform([0.5, 0.0, 0.0]))
        m.SetProperty(OPENING_PATH, "visible", False, 0.0)
        return self._publish(context)

    def target(self, drone_state, setpoint):
        """(p_WB, heading_W, OpeningAhead) the marker draws for these inputs, or None
        when the drone is not flying horizontally or its path never sees a light."""
        state = np.asarray(drone_state, float)
        v_H = np.asarray(setpoint, float)[:2]
        if np.hypot(*v_H) < MOVING_SETPOINT_M_S:
            return None
        yaw = frames.yaw_from_quaternion_wxyz(state[frames.QUATERNION_WXYZ])
        c, s = math.cos(yaw), math.sin(yaw)
        heading_W = np.array([c * v_H[0] - s * v_H[1], s * v_H[0] + c * v_H[1], 0.0])
        ahead = opening_ahead(self._geometry, self._lights, state[frames.POSITION],
                              heading_W)
        return None if ahead.point_W is None else (state[frames.POSITION], heading_W, ahead)

    def _publish(self, context):
        t = context.get_time()
        m = self._meshcat
        found = self.target(self._state_port.Eval(context), self._setpoint_port.Eval(context))
        if found is None:
            m.SetProperty(OPENING_PATH, "visible", False, t)
            return EventStatus.Succeeded()
        p_WB, heading_W, ahead = found
        m.SetTransform(f"{OPENING_PATH}/disc", RigidTransform(ahead.point_W), t)
        m.SetTransform(f"{OPENING_PATH}/line", RigidTransform(
            RotationMatrix.MakeZRotation(math.atan2(heading_W[1], heading_W[0])), p_WB), t)
        m.SetProperty(f"{OPENING_PATH}/line", "scale",
                      [max(ahead.distance_m, 1e-3), 1.0, 1.0], t)
        m.SetProperty(OPENING_PATH, "visible", True, t)
        return EventStatus.Succeeded()
