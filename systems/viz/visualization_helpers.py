"""Pure numpy helpers of the landing visualisation: bar heights, phase colours,
rotations, the pad outline, the phase label texture and the camera poses.

No Drake systems and no Meshcat here: systems/viz/visualization.py draws with these. The
display constants they need (bar spacing and height, the saturation fraction, the pad
outline lift, the phase palette, the cameras) live here too.

Frames: W world (z up), H the head-up display (origin at the drone, axes turned so its
labels face the camera), P a photodiode (z along its normal).
"""

from __future__ import annotations

import colorsys
import io
import math

import numpy as np

from aira_drake.scene.schema import Scene

# Display sizes (metres in the world), not physical properties of the hardware.
PAD_OUTLINE_LIFT_M = 0.001  # m, above the glass top so the line is not hidden in it
BAR_SPACING_M = 0.035  # m, centre to centre
BAR_FULL_HEIGHT_M = 0.25  # m, drawn height of a full-scale reading

# Cameras. Meshcat's viewer camera is a three.js PerspectiveCamera(75, aspect, 0.01, 100):
# 75 deg vertical field of view (meshcat's viewer source, embedded in every replay).
MESHCAT_VERTICAL_FOV_RAD = math.radians(75.0)
# Camera placed this far from the landing pad (W frame), looking at it; picked by eye for
# the default start 3 m along +x: from the -x -y side, atan(1.3 / 2.72) = 25 deg up.
DEFAULT_CAMERA_OFFSET_W = (-1.6, -2.2, 1.3)  # m
# flight_camera_pose_W: the flight's half extent fills at most this fraction of the half
# view height (the rest is margin for perspective and the phase label's width).
FLIGHT_FILL_FRACTION = 0.8
FLIGHT_CAMERA_MIN_DISTANCE_M = 0.5  # m, a start on the pad still shows the drone whole

# A reading at or above this fraction of full scale is drawn as saturated: the OPT101
# output stops rising as it nears its swing limit (optics.md: V_S - 1.3 V minimum).
SATURATION_FRACTION = 0.99

# Guidance phase colours, in phase order. Hues are spread far apart so a phase can be
# told from its neighbours (and found in a screenshot): blue, orange, green, magenta,
# cyan, red, yellow, violet. More phases get further hues by the golden angle.
PHASE_PALETTE = np.array([
    (0.15, 0.45, 0.95, 1.0),
    (1.00, 0.55, 0.00, 1.0),
    (0.10, 0.75, 0.20, 1.0),
    (0.85, 0.20, 0.75, 1.0),
    (0.00, 0.80, 0.80, 1.0),
    (0.90, 0.10, 0.10, 1.0),
    (0.95, 0.85, 0.10, 1.0),
    (0.50, 0.30, 0.90, 1.0),
])
UNKNOWN_PHASE_RGBA = (0.55, 0.55, 0.55, 1.0)


def bar_heights(readings_v, full_scale_v: float, full_height_m: float = BAR_FULL_HEIGHT_M,
                min_fraction: float = 1e-3) -> np.ndarray:
    """Drawn bar heights [m]: reading / full scale, clipped to [min_fraction, 1].

    The lower clip keeps a bar's scale non-zero (a zero scale makes a singular
    transform in three.js); negative or NaN readings draw as empty bars.
    """
    if full_scale_v <= 0:
        raise ValueError(f"full_scale_v must be > 0 V, got {full_scale_v}")
    fraction = np.asarray(readings_v, float) / full_scale_v
    fraction = np.nan_to_num(fraction, nan=0.0)
    return full_height_m * np.clip(fraction, min_fraction, 1.0)


def saturated(readings_v, full_scale_v: float) -> np.ndarray:
    """Boolean per reading: at or above SATURATION_FRACTION of full scale."""
    return np.asarray(readings_v, float) >= SATURATION_FRACTION * full_scale_v


def phase_slot(phase_value: float, num_phases: int) -> int:
    """Index of the phase drawn for a phase-port value; num_phases means "unknown".

    The port carries the phase index as a float; it is rounded. NaN or an index outside
    [0, num_phases) maps to the extra "unknown" slot.
    """
    if not math.isfinite(phase_value):
        return num_phases
    index = int(round(phase_value))
    return index if 0 <= index < num_phases else num_phases


def phase_colors(num_phases: int) -> np.ndarray:
    """(num_phases + 1, 4) RGBA rows: one per phase, then the "unknown" grey."""
    rows = [PHASE_PALETTE[i] for i in range(min(num_phases, len(PHASE_PALETTE)))]
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    for k in range(len(PHASE_PALETTE), num_phases):
        hue = (0.13 + k * golden) % 1.0
        rows.append((*colorsys.hsv_to_rgb(hue, 0.85, 0.9), 1.0))
    rows.append(UNKNOWN_PHASE_RGBA)
    return np.array(rows, float)


def rotation_z_to(n) -> np.ndarray:
    """R (3x3) with R @ z = n / |n|, the smallest rotation doing so (Rodrigues)."""
    n = np.asarray(n, float)
    norm = np.linalg.norm(n)
    if not norm > 0:
        raise ValueError(f"normal must be non-zero, got {n}")
    n = n / norm
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s, c = np.linalg.norm(axis), float(n[2])
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])  # pi about x
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def hud_rotation(camera_offset_W) -> np.ndarray:
    """R_WH: H's -y axis points (horizontally) at the camera, z stays up.

    Labels lie in H's x-z plane facing -y, so they face a camera placed at
    ``camera_offset_W`` from the drone.
    """
    d = np.array([camera_offset_W[0], camera_offset_W[1], 0.0], float)
    if np.linalg.norm(d) < 1e-9:
        d = np.array([0.0, -1.0, 0.0])
    y_H = -d / np.linalg.norm(d)
    z_H = np.array([0.0, 0.0, 1.0])
    x_H = np.cross(y_H, z_H)
    return np.column_stack([x_H, y_H, z_H])


def bar_offsets_H(num_bars: int, spacing_m: float = BAR_SPACING_M) -> np.ndarray:
    """x positions [m] of the bars in H, centred on the drone."""
    return (np.arange(num_bars) - 0.5 * (num_bars - 1)) * spacing_m


def pad_outline_W(station) -> np.ndarray:
    """(3, 5) closed loop around the pad glass, PAD_OUTLINE_LIFT_M above its top face."""
    hx, hy = 0.5 * np.asarray(station.pad_size, float)
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
    yaw = math.radians(station.yaw_deg)
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    xy = corners @ R.T + np.asarray(station.position[:2], float)
    z = np.full((5, 1), station.position[2] + PAD_OUTLINE_LIFT_M)
    return np.hstack([xy, z]).T


def label_texture_png(text: str, background_rgba, pixels_per_char: int = 28,
                      height_px: int = 64) -> bytes:
    """PNG bytes of ``text`` in black on an opaque ``background_rgba`` rectangle."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    width_px = max(4, len(text) + 2) * pixels_per_char
    dpi = 100
    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    fig.patch.set_facecolor(tuple(background_rgba[:3]))
    fig.text(0.5, 0.5, text, ha="center", va="center", color="black",
             fontsize=0.55 * height_px * 72 / dpi, family="DejaVu Sans")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, facecolor=fig.get_facecolor())
    return buffer.getvalue()


def landing_point_W(scene: Scene) -> np.ndarray:
    """(3,) m in W, what the cameras look at: the pad, else the first emitter, else the
    origin."""
    if scene.station is not None:
        return np.asarray(scene.station.position, float)
    if scene.emitters:
        return np.asarray(scene.emitters[0].position, float)
    return np.zeros(3)


def camera_pose_W(scene: Scene, camera_offset_W) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, target) [m] in W: the target is the pad, else the first
    emitter, else the origin; the camera sits ``camera_offset_W`` from it."""
    target = landing_point_W(scene)
    return target + np.asarray(camera_offset_W, float), target


def flight_camera_pose_W(scene: Scene, p_start_W, height_above_drone_m: float = 0.0
                         ) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, target) [m] in W that frame the whole flight: the landing point
    (see landing_point_W) and the drone at its start ``p_start_W`` with what is drawn
    up to ``height_above_drone_m`` above it (the head-up display).

    The target is the midpoint of the landing point and that top point. The camera
    looks at it from DEFAULT_CAMERA_OFFSET_W's direction turned about z by the azimuth
    of the approach (landing point -> start), so every approach is seen as the default
    one along +x is: from the right of the line landing point -> start, turned
    atan(1.6 / 2.2) = 36 deg back towards the landing point, 25 deg above the horizon;
    a start straight above the landing point keeps the default direction. The distance
    d makes the half extent e (half the landing point -> top distance) fill
    FLIGHT_FILL_FRACTION of the half view height, d = e / (FLIGHT_FILL_FRACTION
    tan(fov / 2)), so it grows in proportion to the separation; at least
    FLIGHT_CAMERA_MIN_DISTANCE_M.
    """
    pad = landing_point_W(scene)
    top = np.asarray(p_start_W, float).reshape(3) + np.array([0.0, 0.0, height_above_drone_m])
    span = top - pad
    azimuth = math.atan2(span[1], span[0]) if math.hypot(span[0], span[1]) > 1e-6 else 0.0
    c, s = math.cos(azimuth), math.sin(azimuth)
    offset = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.asarray(
        DEFAULT_CAMERA_OFFSET_W, float)
    half_extent = 0.5 * float(np.linalg.norm(span))
    distance = max(half_extent / (FLIGHT_FILL_FRACTION
                                  * math.tan(0.5 * MESHCAT_VERTICAL_FOV_RAD)),
                   FLIGHT_CAMERA_MIN_DISTANCE_M)
    target = 0.5 * (pad + top)
    return target + distance * offset / np.linalg.norm(offset), target
