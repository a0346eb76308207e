"""Photodiode rigs: where each photodiode (PD) sits on the drone and where it points.

Frames: body B has x forward, y left, z up, origin at the centre of mass (CoM).
A fixed PD has a constant unit normal n_B. A motorized PD rides the tilt servo; its
normal sweeps the vertical plane through the CoM and the mount:

    n_B(tilt) = cos(tilt) * u + sin(tilt) * (-z_B),

where u is the unit horizontal direction from the CoM to the mount, so tilt 0 faces
sideways (outwards, forwards for a front mount) and tilt pi/2 faces straight down,
the paper's 0 deg ("side facing") to 90 deg ("downward facing") convention
(section "Angle of Photodiodes and Operating Range").

Rigs (the paper's configurations, sections "Photodiode Sensing Configurations" and
"Implementation"):

- ``aira``: a motorized PD at the front plus two downward PDs, the three on an
  equilateral triangle 4 cm from the centre ("Three PDs are placed 4cm from the center
  of the drone as equilateral triangle"; "One Motorized PD is attached at the front").
- ``aira3d``: the same photodiodes; its law descends along the approach once the bulb
  is in sight below (the paper's future work, "descending while travelling").
- ``arpdN`` (``arpd3``, ``arpd6``, any N >= 2): N downward PDs evenly on a 4 cm circle,
  the first at the front.
- ``spd``: one fixed off-centre PD 4 cm forward, tilted 45 deg down (see make_rig).
- ``mpd``: one motorized off-centre PD 4 cm forward (the paper's MPD baseline).
- ``apriltag``: no photodiodes; the paper's camera baseline, a downward RGB camera and
  an AprilTag on the pad (aira_drake.sensing.camera, aira_drake.guidance.apriltag_law).
"""

import dataclasses
import math
import re

import numpy as np

from aira_drake.typed_yaml import resolve_named_or_typed

LAWS = ("arpd", "spd", "mpd", "aira", "apriltag")  # guidance law a rig is flown with

# m, height of the PDs below the CoM: the sensing board hangs under the frame (paper,
# "Hardware Platform": "attached to the underside of a small drone"); the paper gives no
# number, 2 cm is the thickness of a palm drone's battery and board stack.
MOUNT_Z_B_M = -0.02

# rad, fixed tilt of the SPD below the horizontal; the choice is argued in make_rig.
SPD_TILT_RAD = math.radians(45.0)

_DOWN_B = [0.0, 0.0, -1.0]


@dataclasses.dataclass
class PhotodiodeMount:
    """One photodiode on the drone."""

    name: str = ""
    p_BP: list[float] = dataclasses.field(default_factory=list)  # m, PD position in B
    # unit normal in B for a fixed PD (ignored if motorized)
    n_B: list[float] = dataclasses.field(default_factory=list)
    # Rides the tilt servo: n_B(tilt) = cos(tilt) u + sin(tilt) (-z_B), u = unit
    # horizontal direction from the CoM to the mount (front mount: u = +x_B).
    motorized: bool = False


@dataclasses.dataclass
class Rig:
    """A set of photodiodes and the guidance law that flies them."""

    name: str = ""
    law: str = ""  # one of LAWS
    mounts: list[PhotodiodeMount] = dataclasses.field(default_factory=list)
    # Law aira only: descend along the approach once the bulb is in sight below, rather
    # than advance at constant altitude and descend over the pad (rig aira3d;
    # AdvanceParams.glide_*).
    descend_on_approach: bool = False


def _circle_point(radius_m: float, azimuth_rad: float) -> list[float]:
    return [radius_m * math.cos(azimuth_rad), radius_m * math.sin(azimuth_rad), MOUNT_Z_B_M]


def valid_rig_names() -> str:
    return "aira, aira3d, spd, mpd, arpd3, arpd6, arpdN (any N >= 2), apriltag"


def make_rig(name: str, radius_m: float = 0.04) -> Rig:
    """The rig called `name`; PDs `radius_m` (m, paper: 4 cm) from the centre.

    ``spd`` tilt: the paper only says "a single off-centered PD" sweeping the yaw. We
    tilt it 45 deg down. Side-facing (0 deg) it would see the bulb far away but its yaw
    sweep looks the same at every distance, so it could not tell when it is above the
    station; downward (90 deg) its yaw sweep has almost no contrast (only the 4 cm
    lever arm moves). At 45 deg the sweep keeps contrast from the far field (the bulb
    near the horizon is 45 deg off the normal) down to overhead, and, for a cosine
    receiver, the ratio of the sweep's first harmonic to its mean equals
    cot(elevation of the bulb) = r / h (ground distance over height) while the bulb is
    less than 45 deg off the normal: the law uses that as its range estimate and
    stopping rule (aira_drake.guidance.yaw_search).
    """
    if radius_m <= 0:
        raise ValueError(f"radius_m must be > 0, got {radius_m}")
    if name in ("aira", "aira3d"):
        mounts = [PhotodiodeMount("motorized_front", _circle_point(radius_m, 0.0),
                                  [1.0, 0.0, 0.0], motorized=True)]
        for label, az in (("down_left", 2 * math.pi / 3), ("down_right", -2 * math.pi / 3)):
            mounts.append(PhotodiodeMount(label, _circle_point(radius_m, az), list(_DOWN_B)))
        return Rig(name, "aira", mounts, descend_on_approach=name == "aira3d")
    if name == "mpd":
        return Rig(name, "mpd", [PhotodiodeMount(
            "motorized_front", _circle_point(radius_m, 0.0), [1.0, 0.0, 0.0], motorized=True)])
    if name == "spd":
        c, s = math.cos(SPD_TILT_RAD), math.sin(SPD_TILT_RAD)
        return Rig(name, "spd", [PhotodiodeMount(
            "fixed_front", _circle_point(radius_m, 0.0), [c, 0.0, -s])])
    if name == "apriltag":
        return Rig(name, "apriltag", [])
    match = re.fullmatch(r"arpd(\d+)", name)
    if match and int(match.group(1)) >= 2:
        n = int(match.group(1))
        mounts = [PhotodiodeMount(f"down_{i}", _circle_point(radius_m, 2 * math.pi * i / n),
                                  list(_DOWN_B)) for i in range(n)]
        return Rig(name, "arpd", mounts)
    raise ValueError(f"unknown rig '{name}'; valid rigs: {valid_rig_names()}")


def horizontal_direction_B(mount: PhotodiodeMount) -> np.ndarray:
    """u: unit horizontal direction from the CoM to the mount, in B (front: +x)."""
    u = np.array([mount.p_BP[0], mount.p_BP[1], 0.0], float)
    norm = np.linalg.norm(u)
    if norm < 1e-9:
        raise ValueError(f"mount '{mount.name}' sits on the z axis: no outward direction")
    return u / norm


class RigFrames:
    """A rig's photodiode positions and normals in B, precomputed once.

    Only the motorized photodiodes' normals depend on the servo tilt; the light
    transport asks for them at every sample, so everything else is computed here once.
    """

    def __init__(self, rig: Rig):
        self.p_BP = np.array([m.p_BP for m in rig.mounts], float).reshape(-1, 3)
        self._fixed_n_B = np.empty_like(self.p_BP)
        self._motorized = np.array([m.motorized for m in rig.mounts], bool)
        self._u_B = np.zeros_like(self.p_BP)
        for i, mount in enumerate(rig.mounts):
            if mount.motorized:
                self._u_B[i] = horizontal_direction_B(mount)
                continue
            n = np.asarray(mount.n_B, float)
            norm = np.linalg.norm(n)
            if norm < 1e-12:
                raise ValueError(f"mount '{mount.name}' has a zero normal")
            self._fixed_n_B[i] = n / norm
        self._any_motorized = bool(self._motorized.any())
        self._motorized_u = [(int(i), (float(self._u_B[i, 0]), float(self._u_B[i, 1])))
                             for i in np.flatnonzero(self._motorized)]

    def normals_B(self, tilt_rad: float) -> np.ndarray:
        """(N, 3) unit normals with the servo at `tilt_rad` (0 side, pi/2 down)."""
        n_B = self._fixed_n_B.copy()
        if self._any_motorized:  # u is horizontal: n = (c u_x, c u_y, -s); row by row,
            c, s = math.cos(tilt_rad), math.sin(tilt_rad)  # as this runs every sample
            for i, (ux, uy) in self._motorized_u:
                n_B[i] = (c * ux, c * uy, -s)
        return n_B


def photodiode_frames_B(rig: Rig, tilt_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """(p_BP (N, 3) m, n_B (N, 3) unit normals) with the servo at `tilt_rad`."""
    frames = RigFrames(rig)
    return frames.p_BP.copy(), frames.normals_B(tilt_rad)


# rad: a fixed PD of an array law (arpd, aira) must face this close to straight down.
# The centring reads the array's gradient as that of downward receivers
# (light_estimates.arpd_gradient_H); 30 deg off, cos and the lever arms still hold it
# within 15 %, further off the law would centre on a tilted field.
DOWNWARD_TOLERANCE_RAD = math.radians(30.0)


def rig_problems(rig: Rig) -> list[tuple[str, str]]:
    """(key, problem) for each part of `rig` its law cannot fly; empty when it can."""
    problems = []
    if not rig.name:
        problems.append(("name", "missing: a non-empty label for the results"))
    if rig.law not in LAWS:
        what = f"unknown law '{rig.law}'" if rig.law else "missing"
        return problems + [("law", f"{what}; expected one of " + ", ".join(LAWS))]
    names = [m.name for m in rig.mounts]
    for i, mount in enumerate(rig.mounts):
        where = f"mounts[{i}]"
        if not mount.name or names.index(mount.name) != i:
            problems.append((f"{where}.name", f"'{mount.name}': each photodiode needs its "
                             "own non-empty name (results label readings by it)"))
        if len(mount.p_BP) != 3 or not all(math.isfinite(v) for v in mount.p_BP):
            problems.append((f"{where}.p_BP", f"expected [x, y, z] in m, got {mount.p_BP}"))
            continue
        if mount.motorized:
            if math.hypot(mount.p_BP[0], mount.p_BP[1]) < 1e-3:
                problems.append((f"{where}.p_BP", "a motorized PD tilts in the vertical "
                                 "plane through the centre and its mount: it must sit at "
                                 "least 1 mm off the body's z axis"))
            continue
        n = np.asarray(mount.n_B, float)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-9:
            problems.append((f"{where}.n_B", f"expected a non-zero [x, y, z] normal, got "
                             f"{mount.n_B}"))
            continue
        if (rig.law in ("arpd", "aira")
                and -n[2] / np.linalg.norm(n) < math.cos(DOWNWARD_TOLERANCE_RAD)):
            problems.append((f"{where}.n_B", f"{mount.n_B}: law {rig.law} reads its fixed "
                             "PDs as a downward array; each must face within "
                             f"{math.degrees(DOWNWARD_TOLERANCE_RAD):.0f} deg of "
                             "[0, 0, -1]"))
    motorized = [m for m in rig.mounts if m.motorized]
    fixed = len(rig.mounts) - len(motorized)
    law_problem = {
        "aira": (len(motorized) != 1 or fixed < 2,
                 "law aira needs one motorized PD and at least two fixed downward PDs"),
        "mpd": (len(rig.mounts) != 1 or not motorized,
                "law mpd flies exactly one PD, a motorized one"),
        "spd": (len(rig.mounts) != 1 or bool(motorized),
                "law spd flies exactly one PD, a fixed one"),
        "apriltag": (bool(rig.mounts), "law apriltag flies a camera, no photodiodes"),
        "arpd": (fixed < 2 or bool(motorized),
                 "law arpd needs at least two fixed downward PDs and no motorized one"),
    }[rig.law]
    if law_problem[0]:
        problems.append(("mounts", f"{law_problem[1]}; got {fixed} fixed and "
                                   f"{len(motorized)} motorized"))
    if rig.descend_on_approach and rig.law != "aira":
        problems.append(("descend_on_approach", f"only law aira descends on its approach, "
                                                f"not {rig.law}"))
    return problems


def validate_rig(rig: Rig) -> None:
    """Raises ValueError when `rig` cannot be flown with its law."""
    for key, problem in rig_problems(rig):
        raise ValueError(f"rig '{rig.name}': {key}: {problem}")


def resolve_rig(spec: "str | Rig", where="<scenario>", key: str = "rig") -> Rig:
    """The rig `spec` stands for: a shipped rig's name, a rig file (scenes/rigs/*.yaml)
    or a Rig written inline. Raises SceneError naming the key of the first problem."""
    return resolve_named_or_typed(spec, Rig, make_rig, rig_problems, "rig", where, key)


def rig_label(spec: "str | Rig") -> str:
    """What results call the rig: its name, the file as given, or an inline one's name."""
    return spec.name if isinstance(spec, Rig) else spec
