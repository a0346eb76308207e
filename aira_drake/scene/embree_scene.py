"""The scene's ray engine: Embree (through embreex) on a triangle mesh, exactly as trimesh
would build and query it, without importing trimesh.

trimesh, with the scipy it imports, took 1.4-2 s of every run's start-up while a run
uses nothing of it but its Embree wrapper and its face normals. Both are reproduced
here operation for operation (trimesh 5.2: ``ray.ray_pyembree._EmbreeWrap`` and
``RayMeshIntersector(scale_to_box=True)``, ``triangles.normals``, ``util.unitize``), so
the hits, normals and cache keys are the ones trimesh gave (tests/core/test_geometry.py
compares them to the bit on every shipped scene).
"""

import numpy as np
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

# Below this a float is zero to trimesh (trimesh.constants.tol.zero,
# trimesh.util.TOL_ZERO).
_TRIMESH_ZERO = float(np.finfo(np.float64).resolution * 100)


def trimesh_unit_normals(triangles: np.ndarray) -> np.ndarray:
    """(F, 3) unit normals of triangles (F, 3, 3), zero where degenerate: trimesh's
    face_normals, operation for operation (triangles.cross, util.unitize), so that
    every ray query and cache key stays what it was when trimesh computed them."""
    if not len(triangles):
        return np.zeros((0, 3))
    edges = triangles[:, 1:, :] - triangles[:, :2, :]
    cross = np.cross(edges[:, 0], edges[:, 1])
    norm = np.sqrt(np.dot(cross * cross, [1.0, 1.0, 1.0]))
    valid = norm > _TRIMESH_ZERO
    norm[valid] **= -1
    unit = np.zeros((len(triangles), 3))
    unit[valid] = (cross * norm.reshape((-1, 1)))[valid]
    return unit


class EmbreeScene:
    """An Embree scene of the mesh in trimesh's scaled frame (its RayMeshIntersector
    with scale_to_box: vertices less their minimum, times 100 / the bounding box's
    diagonal, in float32): run(origins_W, directions) answers in that frame."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        used = vertices[np.unique(faces)]
        diagonal = float((np.ptp(np.array([used.min(axis=0), used.max(axis=0)]), axis=0)
                          ** 2).sum() ** 0.5)
        self.scale = 100.0 / (diagonal if diagonal >= _TRIMESH_ZERO else 1.0)
        self.origin = vertices.min(axis=0)
        self.scene = rtcore_scene.EmbreeScene()
        TriangleMesh(scene=self.scene,
                     vertices=((vertices - self.origin) * self.scale).astype(np.float32),
                     indices=faces.astype(np.int32))
        # Embree builds its hierarchy on the first query: do it now, not in a timed one.
        self.run(vertices[:1], np.array([[0.0, 0.0, 1.0]]))

    def run(self, origins_W, directions, **kwargs):
        scaled = (np.array(origins_W, dtype=np.float64) - self.origin) * self.scale
        return self.scene.run(scaled.astype(np.float32),
                              np.asarray(directions).astype(np.float32), **kwargs)
