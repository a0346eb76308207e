"""Meshcat drawings of the light itself: the reflected light map and the LOS jumps.

Static drawings (set once per episode), so they also appear in the HTML replay.
"""

import numpy as np

from aira_drake.scene.placement import point_inside_box

LIGHT_MAP_PATH = "/light/reflected"  # outside /aira, which the overlay clears at start
JUMPS_PATH = "/light/los_jumps"
# Drawn this far above the floor: visible, and never hiding the pad or the drone.
MAP_LIFT_M = 0.005  # m
JUMP_MARKER_RADIUS_M = 0.06  # m
JUMP_MARKER_RGBA = (1.0, 0.1, 0.1, 0.9)  # red: the drone stopped here to reorient


def reflected_light_grid(scene, reflections, height_m: float, cell_m: float = 0.25):
    """(xs, ys, E (ny, nx) W/m^2, free (ny, nx) bool) of the reflected irradiance on a
    downward-facing receiver at `height_m` over the room (all bounce orders summed).
    Cells inside obstacles are not free and hold 0."""
    lo, hi = np.asarray(scene.room.min, float), np.asarray(scene.room.max, float)
    xs = np.arange(lo[0] + cell_m / 2, hi[0], cell_m)
    ys = np.arange(lo[1] + cell_m / 2, hi[1], cell_m)
    X, Y = np.meshgrid(xs, ys)
    points = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, height_m)])
    free = np.array([not any(point_inside_box(b, p) for b in scene.boxes) for p in points])
    E = np.zeros(len(points))
    down = np.tile([0.0, 0.0, -1.0], (int(free.sum()), 1))
    E[free] = reflections.reflected_irradiance(points[free], down).sum(axis=0)
    return xs, ys, E.reshape(X.shape), free.reshape(X.shape)


def log_colors(E, free, decades: float = 3.0) -> np.ndarray:
    """(..., 3) RGB in [0, 1]: log10 E over `decades` below its maximum, viridis; cells
    that are not free are dark grey."""
    import matplotlib

    top = np.max(E[free]) if np.any(free & (E > 0)) else 1.0
    level = np.log10(np.maximum(E, top * 10.0**-decades) / top) / decades + 1.0
    rgb = matplotlib.colormaps["viridis"](np.clip(level, 0.0, 1.0))[..., :3]
    rgb[~free] = 0.2
    return rgb


def ShowReflectedLight(meshcat, scene, reflections, height_m: float,
                       cell_m: float = 0.25) -> None:
    """Draws the reflected light at `height_m` as a heat map on the floor (log scale,
    three decades, viridis): where the walls' re-emitted light is, and so where the
    lit openings that guide the drone out of sight of the bulb are."""
    xs, ys, E, free = reflected_light_grid(scene, reflections, height_m, cell_m)
    ny, nx = E.shape
    colors = log_colors(E, free).reshape(-1, 3)
    z = scene.room.min[2] + MAP_LIFT_M
    X, Y = np.meshgrid(xs, ys)
    vertices = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)])
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    faces = np.column_stack([np.r_[a, b], np.r_[b, d], np.r_[c, c]])
    meshcat.SetTriangleColorMesh(LIGHT_MAP_PATH, np.asfortranarray(vertices.T),
                                 np.asfortranarray(faces.T.astype(np.int32)),
                                 np.asfortranarray(colors.T))


def ShowLosJumps(meshcat, points_W, times_s=None) -> None:
    """Red spheres where guidance detected the line-of-sight jump and stopped.

    With `times_s` (s, one per point) each sphere appears at its detection time in a
    Meshcat recording (hidden before), so the replay shows the moment of the jump."""
    from pydrake.geometry import Rgba, Sphere
    from pydrake.math import RigidTransform

    times = [None] * len(points_W) if times_s is None else list(times_s)
    if len(times) != len(points_W):
        raise ValueError(f"{len(points_W)} jump points but {len(times)} times")
    for i, (p, t) in enumerate(zip(points_W, times)):
        path = f"{JUMPS_PATH}/{i}"
        meshcat.SetObject(path, Sphere(JUMP_MARKER_RADIUS_M), Rgba(*JUMP_MARKER_RGBA))
        meshcat.SetTransform(path, RigidTransform(np.asarray(p, float)))
        if t is not None:
            meshcat.SetProperty(path, "visible", False, 0.0)
            meshcat.SetProperty(path, "visible", True, float(t))
