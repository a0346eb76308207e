"""Patches: the constant-radiosity surface elements of the diffuse reflections.

Every triangle of the scene's optical mesh is split into congruent sub-triangles no
longer than ``patch_size_m``, halved again near the emitters and across their shadow
edges (step 1 of the method in :mod:`aira_drake.light.reflections.model`). The
:class:`PatchTree` keeps how they were cut, so that the final gather finds the patch
under the point a ray hits by descending it.

Frames: world W, z up; lengths m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from typing import TYPE_CHECKING

import numpy as np

from aira_drake.light.reflections.settings import ReflectionSettings
from aira_drake.scene.geometry import SURFACE_EPSILON_M, SceneGeometry

if TYPE_CHECKING:
    import trimesh


@dataclasses.dataclass
class Patches:
    """Constant-radiosity surface elements (triangles), world frame."""

    vertices: np.ndarray  # (P, 3, 3) m, wound so that the normal faces free space
    reflectance: np.ndarray  # (P,) diffuse reflectance in [0, 1]
    face: np.ndarray  # (P,) index of the geometry triangle the patch lies on
    tree: "PatchTree | None" = None  # how they were cut (make_patches), for lookups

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


def template_index(s: np.ndarray, t: np.ndarray, n) -> np.ndarray:
    """Index in subdivision_template(n) of the sub-triangle holding the point with
    barycentric weights s (of vertex 1) and t (of vertex 2); points a rounding error
    outside the triangle go to the nearest sub-triangle."""
    n = np.asarray(n, np.int64)
    i = np.clip(np.floor(s * n), 0, n - 1).astype(np.int64)
    j = np.clip(np.floor(t * n), 0, n - 1 - i).astype(np.int64)
    upper = ((s * n - i) + (t * n - j) > 1.0) & (i + j <= n - 2)
    # Row i of the template holds 2 (n - i) - 1 sub-triangles, lower and upper
    # alternating from j = 0: rows before it hold i (2 n - i).
    return i * (2 * n - i) + 2 * j + upper


def barycentric_st(triangles: np.ndarray, points: np.ndarray) -> tuple[np.ndarray,
                                                                        np.ndarray]:
    """Weights (s, t) of vertices 1 and 2 of triangles (N, 3, 3) at points (N, 3),
    the points projected onto each triangle's plane."""
    a = triangles[:, 0]
    e1, e2, w = triangles[:, 1] - a, triangles[:, 2] - a, points - a
    d11, d12, d22 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
    w1, w2 = (w * e1).sum(1), (w * e2).sum(1)
    den = d11 * d22 - d12 * d12
    den = np.where(den > 0.0, den, 1.0)
    return (d22 * w1 - d12 * w2) / den, (d11 * w2 - d12 * w1) / den


@dataclasses.dataclass
class PatchTree:
    """How the patches were cut from the scene's triangles, for finding the patch
    under a point: face f is first split into face_n[f]^2 congruent cells (template
    order, nodes face_root[f] ...), a cell possibly into 4 children (node_child, the
    first of 4 consecutive nodes), and so on; a leaf node holds patch node_patch
    (-1 where a degenerate leaf was dropped)."""

    face_vertices: np.ndarray  # (F, 3, 3) m, the scene's triangles
    face_n: np.ndarray  # (F,) int
    face_root: np.ndarray  # (F,) int
    node_vertices: np.ndarray  # (T, 3, 3) m
    node_child: np.ndarray  # (T,) int, -1 at a leaf
    node_patch: np.ndarray  # (T,) int, -1 at an inner node

    _FIELDS = ("face_vertices", "face_n", "face_root", "node_vertices", "node_child",
               "node_patch")

    def locate(self, face, points_W, st=None) -> np.ndarray:
        """(N,) index of the patch under each point lying on scene triangle face[i]
        (-1 for none); one descent step per refinement level. st: the points'
        barycentric weights (s, t) in their triangles where already known."""
        face = np.asarray(face, np.int64)
        p = np.asarray(points_W, float).reshape(-1, 3)
        s, t = barycentric_st(self.face_vertices[face], p) if st is None else st
        node = self.face_root[face] + template_index(s, t, self.face_n[face])
        active = np.flatnonzero(self.node_child[node] >= 0)
        while len(active):
            here = node[active]
            s, t = barycentric_st(self.node_vertices[here], p[active])
            node[active] = self.node_child[here] + template_index(s, t, 2)
            active = active[self.node_child[node[active]] >= 0]
        return self.node_patch[node]

    def to_arrays(self) -> dict:
        return {k: getattr(self, k) for k in self._FIELDS}

    @classmethod
    def from_arrays(cls, a: dict) -> "PatchTree":
        return cls(**{k: np.asarray(a[k]) for k in cls._FIELDS})


def base_patch_size_m(triangles: np.ndarray, settings: ReflectionSettings) -> float:
    """m, patch_size_m, or larger where the scene would otherwise be cut into more than
    max_base_patches cells (the transfer matrix grows as the square of the count)."""
    edges = triangles[:, [1, 2, 0]] - triangles
    longest = np.sqrt((edges**2).sum(-1)).max(axis=1) if len(triangles) else np.zeros(0)
    size = settings.patch_size_m
    for _ in range(32):
        count = (np.ceil(longest / size - 1e-9) ** 2).sum()
        if count <= settings.max_base_patches:
            break
        size *= 1.02 * math.sqrt(count / settings.max_base_patches)
    return size


# Visibility test points of a patch for the shadow refinement: the centroids of its 16
# congruent sub-triangles (they also make the 16-point midpoint rule of the direct
# light on the patch, radiosity.patch_direct_irradiance).
SHADOW_TEST_BARYCENTRIC = subdivision_template(4).mean(axis=1)  # (16, 3)


def make_patches(geometry: SceneGeometry, emitters: Sequence,
                 settings: ReflectionSettings) -> Patches:
    """The geometry's triangles split to base_patch_size_m, refined near the emitters
    and across the emitters' shadow edges (step 1 of the method, model.py)."""
    tri = np.asarray(geometry.triangles, float).reshape(-1, 3, 3)
    size = base_patch_size_m(tri, settings)
    edges = tri[:, [1, 2, 0]] - tri
    longest = np.sqrt((edges**2).sum(-1)).max(axis=1) if len(tri) else np.zeros(0)
    face_n = np.maximum(1, np.ceil(longest / size - 1e-9)).astype(np.int64)
    verts, face = subdivide_triangles(tri, face_n)
    face_root = np.concatenate([[0], np.cumsum(face_n**2)[:-1]]).astype(np.int64)
    node_v, node_face = [verts], [face]
    child = [np.full(len(verts), -1, np.int64)]
    leaves = np.arange(len(verts))
    total = len(verts)
    sources = np.array([e.p_WS for e in emitters], float).reshape(-1, 3)
    for _ in range(64):  # each pass halves the edges; 64 passes is a safe cap
        if not len(sources) or not len(leaves):
            break
        all_v = np.concatenate(node_v)
        v = all_v[leaves]
        split = _near_emitter(v, sources, settings) | _across_shadow_edge(
            geometry, emitters, v, settings)
        if not split.any():
            break
        sub, parent = subdivide_triangles(v[split], 2)
        first = total + 4 * np.arange(int(split.sum()))
        all_child = np.concatenate(child)
        all_child[leaves[split]] = first
        child = [all_child, np.full(len(sub), -1, np.int64)]
        node_v = [all_v, sub]
        all_face = np.concatenate(node_face)
        node_face = [all_face, all_face[leaves[split]][parent]]
        leaves = np.concatenate([leaves[~split], total + np.arange(len(sub))])
        total += len(sub)
    node_v, child = np.concatenate(node_v), np.concatenate(child)
    node_face = np.concatenate(node_face)
    leaves = np.sort(leaves)
    patches = Patches(node_v[leaves], geometry.reflectance[node_face[leaves]]
                      if len(leaves) else np.zeros(0), node_face[leaves])
    good = patches.area > 0.0
    node_patch = np.full(len(node_v), -1, np.int64)
    node_patch[leaves[good]] = np.arange(int(good.sum()))
    tree = PatchTree(tri, face_n, face_root, node_v, child, node_patch)
    if not good.all():
        patches = Patches(patches.vertices[good], patches.reflectance[good],
                          patches.face[good])
    patches.tree = tree
    return patches


def _near_emitter(v: np.ndarray, sources: np.ndarray, settings) -> np.ndarray:
    """(P,) bool: longest edge > emitter_refinement x distance to the nearest emitter
    (the source's footprint on a nearby surface varies like 1/d^3)."""
    c = v.mean(axis=1)
    r = np.sqrt(((v - c[:, None, :]) ** 2).sum(-1)).max(axis=1)
    dist = np.sqrt(((c[:, None, :] - sources[None]) ** 2).sum(-1)).min(axis=1)
    e = v[:, [1, 2, 0]] - v
    edge = np.sqrt((e**2).sum(-1)).max(axis=1)
    return ((edge > settings.emitter_refinement * np.maximum(dist - r, 0.0))
            & (edge > settings.min_patch_m))


def _across_shadow_edge(geometry, emitters, v: np.ndarray, settings) -> np.ndarray:
    """(P,) bool: a shadow edge crosses the patch (of its 16 test points that face an
    emitter inside its pattern, some see it and some are blocked), and its longest
    edge is above shadow_patch_m. Where the light fades out smoothly (a Lambertian's
    horizon) nothing is refined."""
    e = v[:, [1, 2, 0]] - v
    big = np.sqrt((e**2).sum(-1)).max(axis=1) > settings.shadow_patch_m
    out = np.zeros(len(v), bool)
    idx = np.flatnonzero(big)
    if not len(idx) or len(geometry.faces) == 0:
        return out
    cross = np.cross(v[idx, 1] - v[idx, 0], v[idx, 2] - v[idx, 0])
    normal = cross / np.maximum(np.sqrt((cross**2).sum(-1)), 1e-300)[:, None]
    pts = np.einsum("qk,pkj->pqj", SHADOW_TEST_BARYCENTRIC, v[idx])  # (P, 16, 3)
    q = pts.shape[1]
    flat_p = pts.reshape(-1, 3)
    flat_n = np.repeat(normal, q, axis=0)
    for emitter in emitters:
        to_source = emitter.p_WS - flat_p
        dist = np.sqrt((to_source**2).sum(-1))
        u = -to_source / np.maximum(dist, 1e-300)[:, None]  # leaving the source
        candidate = ((to_source * flat_n).sum(-1) > 0.0) & (dist > 3 * SURFACE_EPSILON_M)
        candidate[candidate] = emitter.intensity_w_sr_unit(u[candidate]) > 0.0
        blocked = np.zeros(len(flat_p), bool)
        c = np.flatnonzero(candidate)
        blocked[c] = geometry.occluded(flat_p[c] + SURFACE_EPSILON_M * flat_n[c],
                                       np.tile(emitter.p_WS, (len(c), 1)))
        lit = (candidate & ~blocked).reshape(-1, q)
        dark = (candidate & blocked).reshape(-1, q)
        out[idx] |= lit.any(axis=1) & dark.any(axis=1)
    return out


def optical_geometry_from_mesh(mesh: trimesh.Trimesh, reflectance) -> SceneGeometry:
    """A SceneGeometry for the optics alone from any triangle mesh.

    For closed-form checks (an integrating sphere, a lone plane): the face normals must
    already face free space (e.g. ``mesh.invert()`` for the inside of a sphere), and
    ``reflectance`` is a scalar or (F,) per face. No station, no collision objects.
    """
    rho = np.broadcast_to(np.asarray(reflectance, float), (len(mesh.faces),)).copy()
    return SceneGeometry(mesh.vertices, mesh.faces, rho, np.zeros(len(mesh.faces), np.int64),
                         ["mesh"], None, [], mesh=mesh)
