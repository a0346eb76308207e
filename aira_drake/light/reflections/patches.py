"""Patches: the constant-radiosity surface elements of the diffuse reflections.

Every triangle of the scene's optical mesh is split into congruent sub-triangles no
longer than ``patch_size_m``, halved again near the emitters (step 1 of the method in
:mod:`aira_drake.light.reflections.model`). The triangle subdivision here also serves
the kernels, the transfer matrix and the irradiance volume's near patches.

Frames: world W, z up; lengths m.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import trimesh

from aira_drake.light.reflections.settings import ReflectionSettings
from aira_drake.scene.geometry import SceneGeometry


@dataclasses.dataclass
class Patches:
    """Constant-radiosity surface elements (triangles), world frame."""

    vertices: np.ndarray  # (P, 3, 3) m, wound so that the normal faces free space
    reflectance: np.ndarray  # (P,) diffuse reflectance in [0, 1]
    face: np.ndarray  # (P,) index of the geometry triangle the patch lies on

    def __post_init__(self):
        v = self.vertices
        cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        twice_area = np.sqrt(np.einsum("ij,ij->i", cross, cross))
        self.area = 0.5 * twice_area  # (P,) m^2
        self.normal = cross / np.where(twice_area > 0.0, twice_area, 1.0)[:, None]
        self.centroid = v.mean(axis=1)  # (P, 3) m
        # (P,) m, centroid to the farthest vertex
        self.radius = np.sqrt(((v - self.centroid[:, None, :]) ** 2).sum(-1)).max(axis=1)
        edges = v[:, [1, 2, 0]] - v
        self.longest_edge = np.sqrt((edges**2).sum(-1)).max(axis=1)  # (P,) m

    def __len__(self) -> int:
        return len(self.reflectance)

    def quadrature_points(self, barycentric: np.ndarray) -> np.ndarray:
        """(P, Q, 3) points at the given (Q, 3) barycentric coordinates of each patch."""
        return np.einsum("qk,pkj->pqj", barycentric, self.vertices)


def subdivision_template(n: int) -> np.ndarray:
    """(n^2, 3, 3) barycentric vertices of the n^2 congruent sub-triangles of a
    triangle, wound like the parent."""
    tris = []
    for i in range(n):
        for j in range(n - i):
            a = (i, j)
            tris.append([a, (i + 1, j), (i, j + 1)])
            if i + j <= n - 2:
                tris.append([(i + 1, j), (i + 1, j + 1), (i, j + 1)])
    st = np.asarray(tris, float) / n  # (n^2, 3, 2): weights of v1 and v2
    return np.concatenate([1.0 - st.sum(-1, keepdims=True), st], axis=-1)


def subdivide_triangles(vertices: np.ndarray, n) -> tuple[np.ndarray, np.ndarray]:
    """Split triangle t into n[t]^2 congruent sub-triangles.

    Returns ((M, 3, 3) sub-triangle vertices, (M,) parent index)."""
    vertices = np.asarray(vertices, float).reshape(-1, 3, 3)
    n = np.broadcast_to(np.asarray(n, np.int64), (len(vertices),))
    out_v, out_parent = [], []
    for level in np.unique(n):
        idx = np.flatnonzero(n == level)
        template = subdivision_template(int(level))  # (S, 3, 3)
        sub = np.einsum("skc,tcj->tskj", template, vertices[idx])  # (T, S, 3, 3)
        out_v.append(sub.reshape(-1, 3, 3))
        out_parent.append(np.repeat(idx, len(template)))
    if not out_v:
        return np.zeros((0, 3, 3)), np.zeros(0, np.int64)
    parent = np.concatenate(out_parent)
    order = np.argsort(parent, kind="stable")
    return np.concatenate(out_v)[order], parent[order]


def make_patches(geometry: SceneGeometry, emitters: Sequence,
                 settings: ReflectionSettings) -> Patches:
    """The geometry's triangles split to patch_size_m, refined near the emitters."""
    tri = np.asarray(geometry.mesh.triangles, float).reshape(-1, 3, 3)
    edges = tri[:, [1, 2, 0]] - tri
    longest = np.sqrt((edges**2).sum(-1)).max(axis=1) if len(tri) else np.zeros(0)
    n = np.maximum(1, np.ceil(longest / settings.patch_size_m - 1e-9)).astype(np.int64)
    verts, face = subdivide_triangles(tri, n)
    sources = np.array([e.p_WS for e in emitters], float).reshape(-1, 3)
    if len(sources) and len(verts):
        for _ in range(64):  # each pass halves the edges; 64 passes is a safe cap
            c = verts.mean(axis=1)
            r = np.sqrt(((verts - c[:, None, :]) ** 2).sum(-1)).max(axis=1)
            dist = np.sqrt(((c[:, None, :] - sources[None]) ** 2).sum(-1)).min(axis=1)
            e = verts[:, [1, 2, 0]] - verts
            edge = np.sqrt((e**2).sum(-1)).max(axis=1)
            split = ((edge > settings.emitter_refinement * np.maximum(dist - r, 0.0))
                     & (edge > settings.min_patch_m))
            if not split.any():
                break
            sub, parent = subdivide_triangles(verts[split], 2)
            keep = np.flatnonzero(~split)
            verts = np.concatenate([verts[keep], sub])
            face = np.concatenate([face[keep], face[np.flatnonzero(split)][parent]])
    patches = Patches(verts, geometry.reflectance[face] if len(face) else np.zeros(0),
                      face)
    good = patches.area > 0.0
    if not good.all():
        patches = Patches(verts[good], patches.reflectance[good], face[good])
    return patches


def optical_geometry_from_mesh(mesh: trimesh.Trimesh, reflectance) -> SceneGeometry:
    """A SceneGeometry for the optics alone from any triangle mesh.

    For closed-form checks (an integrating sphere, a lone plane): the face normals must
    already face free space (e.g. ``mesh.invert()`` for the inside of a sphere), and
    ``reflectance`` is a scalar or (F,) per face. No station, no collision objects.
    """
    rho = np.broadcast_to(np.asarray(reflectance, float), (len(mesh.faces),)).copy()
    return SceneGeometry(mesh, rho, np.zeros(len(mesh.faces), np.int64), ["mesh"], None,
                         [])
