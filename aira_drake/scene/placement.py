"""Where the scene's things sit in the world frame W: the rotation of a file's
roll-pitch-yaw angles, a point-in-box test, a mesh obstacle posed in W, and the pose
of a named start.

Angles in degrees as the scene files give them; lengths m.
"""

import math
from pathlib import Path

import numpy as np

from aira_drake.scene.schema import Box, MeshObstacle, Scene
from aira_drake.typed_yaml import SceneError


def rotation_rpy_deg(rpy_deg) -> np.ndarray:
    """R_WB for extrinsic roll-pitch-yaw in degrees (Drake's RollPitchYaw convention)."""
    r, p, y = np.radians(rpy_deg)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def point_inside_box(box: Box, p_W) -> bool:
    """Whether p_W [m] lies strictly inside the box (its yaw included)."""
    R = rotation_rpy_deg([0.0, 0.0, box.yaw_deg])
    p_B = R.T @ (np.asarray(p_W, float) - np.asarray(box.center, float))
    return bool(np.all(np.abs(p_B) < 0.5 * np.asarray(box.size, float)))


def load_mesh_obstacle(mesh: MeshObstacle):
    """The obstacle's trimesh in the world frame (mesh.file already resolved)."""
    import trimesh

    loaded = trimesh.load(mesh.file, force="mesh")
    T = np.eye(4)
    T[:3, :3] = rotation_rpy_deg(mesh.rpy_deg) * mesh.scale
    T[:3, 3] = mesh.position
    loaded.apply_transform(T)
    return loaded


def start_pose(scene: Scene, name: str, file: str | Path = "<scene>"):
    """(p_W [m], yaw [rad]) of a named start point."""
    if name not in scene.starts:
        raise SceneError(file, f"starts.{name}", "no such start; known: "
                         + (", ".join(scene.starts) or "none"))
    values = scene.starts[name]
    yaw_deg = values[3] if len(values) == 4 else 0.0
    return np.asarray(values[:3], float), math.radians(yaw_deg)
