"""Which photodiode does what under a rig's law, and the levels read off each role.

A rig's mounts do not change during an episode, so its roles are worked out once, where
the law is set up (``rig_roles``; the Guidance system does it in its constructor), and
passed to every step.
"""

import dataclasses
import math

import numpy as np

from aira_drake.guidance import rigs
from aira_drake.guidance.rigs import Rig, horizontal_direction_B, validate_rig
from aira_drake.guidance.state import DOWNWARD_TILT_RAD


@dataclasses.dataclass(frozen=True)
class RigRoles:
    """Which PD does what under the rig's law."""

    rig: Rig
    law: str
    single: int | None  # the PD the sweeps and the advance read
    down: tuple  # fixed downward PDs
    array: tuple  # PDs used as an array in arpd/descend
    single_az_rad: float  # rad, azimuth in B of the single PD's outward direction
    motorized: bool  # the single PD rides the servo
    frames: rigs.RigFrames  # the PDs' positions and tilt-dependent normals in B
    glide: bool = False  # descend along the approach (rig.descend_on_approach)


def rig_roles(rig: Rig) -> RigRoles:
    """The roles of `rig`'s photodiodes; ValueError when the rig cannot be flown."""
    validate_rig(rig)
    if rig.law == "apriltag":
        raise ValueError(f"rig '{rig.name}' flies a camera: its law has no photodiode roles")
    n = len(rig.mounts)
    frames = rigs.RigFrames(rig)
    if rig.law == "arpd":
        return RigRoles(rig, "arpd", None, tuple(range(n)), tuple(range(n)), 0.0, False,
                        frames)
    single = next((i for i, m in enumerate(rig.mounts) if m.motorized), 0)
    u = horizontal_direction_B(rig.mounts[single])
    az = math.atan2(u[1], u[0])
    down = tuple(i for i in range(n) if i != single) if rig.law == "aira" else ()
    array = tuple(range(n)) if rig.law == "aira" else ()
    return RigRoles(rig, rig.law, single, down, array, az, rig.mounts[single].motorized,
                    frames, glide=rig.descend_on_approach)


def array_ready(roles: RigRoles, tilt_rad: float, tilt_tolerance_rad: float) -> bool:
    """The motorized PD of AIRA must face down before it joins the array."""
    return roles.law != "aira" or tilt_rad >= DOWNWARD_TILT_RAD - tilt_tolerance_rad


def backgrounds_v(roles: RigRoles, state, obs) -> np.ndarray:
    """(N,) V, each PD's reading without the light's direct path: background_v, or in
    daylight the fitted a + b (n . up) for its normal now (tilt and attitude)."""
    if not (state.ambient_mode and state.ambient_ab_v):
        return np.full(len(roles.frames.p_BP), state.background_v)
    a, b = state.ambient_ab_v
    return a + b * (roles.frames.normals_B(obs.tilt) @ obs.est.up_B)


def single_and_down_levels(roles: RigRoles, state, background_v) -> tuple[float, float]:
    """(V, V): the single PD's and the downward PDs' mean filtered levels above their
    backgrounds."""
    f = state.filtered_v - background_v
    return float(f[roles.single]), float(np.mean(f[list(roles.down)]))
