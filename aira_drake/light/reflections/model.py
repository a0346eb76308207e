"""Diffuse (Lambertian) multi-bounce wall reflections: patch radiosity, final gather.

Method (Goral et al. 1984 radiosity, with Barry et al. 1993's bounce-by-bounce
recursion; see ``../shared/reference/optics.md``, "Diffuse reflection"):

1. Patches. Every triangle of the scene's optical mesh (:class:`SceneGeometry`) is split
   into congruent sub-triangles whose longest edge is at most ``patch_size_m``; patches
   near an emitter are halved again until their longest edge is at most
   ``emitter_refinement`` times their distance to it (the source's footprint on a
   nearby floor varies like 1/d^3). Radiosity is constant on a patch.
2. Bounce 0 (direct light on the patches): the patch mean of
   :func:`transport.direct_irradiance` (occlusion and the pad glass included) by the
   degree-2 three-point rule on each patch, once per emitter at its nominal power.
3. Transfer: E_j = sum_i G[j, i] B_i, with B = rho E the exitance (W/m^2) and G[j, i]
   the form factor from patch j to patch i. Far pairs use the point-to-point kernel
   A_i cos(beta_j) cos(beta_i) / (pi d^2); pairs closer than ``near_factor`` (r_i + r_j)
   (r: centroid-to-vertex radius) use the exact point-to-polygon form factor
   (:func:`point_to_triangle_form_factor`, Lambert's contour formula) averaged over 16
   points of patch j. A_j G[j, i] is then made symmetric (reciprocity), and one Embree
   ray between the two centroids gives the visibility.
4. Bounces: E^(k) = G (rho E^(k-1)), k = 1 .. K-1, per emitter (power enters linearly,
   so an emitter's power scale multiplies its results at query time).
5. Final gather at a receiver at p with normal n: bounce k is
   sum_i (B_i^(k-1) / pi) * integral_i cos(beta) r(cos psi) / d^2 dA * V_i, with the
   receiver's angular response r (cosine by default) and FOV cut-off, V_i one Embree
   ray from p to the patch. :meth:`ReflectionModel.reflected_irradiance_reference`
   evaluates it over every patch with the exact polygon form factor (the brute-force
   reference); :meth:`ReflectionModel.reflected_irradiance` interpolates the
   precomputed irradiance volume of :mod:`aira_drake.light.reflections.volume` (the fast path
   the landing simulation calls at 50 Hz).

The station glass attenuates the source-to-patch leg only (T = 0.98 on a 0.05 m^2
pad: a < 2 % effect on the few reflected legs that cross it, ignored).

Error against cost (tests/test_reflections.py; one core):
- closed forms: first bounce over a plane -0.9 % at emitter_refinement 0.5 (-3 % at
  1.0, -0.3 % at 0.25); integrating sphere (1280 patches) every order within 2 %;
  Howell C-11 / C-14 within 1.3 % at 4 x 4 cells per square, 0.1 % / 0.2 % at 16 x 16;
  closed-room energy per order within 1 %.
- los_hall with the defaults: 6530 patches, precomputation ~50 s (transfer ~12 s,
  irradiance volume ~35 s), cache file ~40 MB; the reference gather ~4 ms per
  receiver, the volume ~0.15 ms per call for 3 receivers with 2.4 % rms (11 % max,
  over the bright floor under the bulb, where the direct light is 13x larger) error
  against the reference on random receivers. Patches of 1.0 m instead of 1.5 m (12058
  patches, transfer 30 s) change the los_hall reference by < 1 % per order.

The per-scene precomputation is cached on disk (``cache_dir``), keyed by a SHA-256 over
the optical mesh, the reflectances, the emitters (pose, power, sampled pattern), the
station glass, the settings, this module's format version and the caller's scene hash,
so a changed scene never reuses a stale cache.

Frames: world W, z up; lengths m, irradiance W/m^2.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import trimesh

from aira_drake.paths import REFLECTIONS_CACHE_DIR
from aira_drake.scene.geometry import SURFACE_EPSILON_M, SceneGeometry
from aira_drake.light.direct import direct_irradiance

# Bump when the cache content or the method changes: old cache files are then ignored.
CACHE_FORMAT_VERSION = 1

# Degree-2 three-point rule on a triangle (Strang and Fix 1973): barycentric points
# (2/3, 1/6, 1/6) and permutations, weight 1/3 each. Exact for quadratic integrands.
_STRANG_FIX_3 = np.array([[2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6],
                          [1 / 6, 1 / 6, 2 / 3]])

# Receiving points per patch for near pairs in the transfer: the centroids of the
# 4^2 = 16 sub-triangles of a twice-halved patch.
_NEAR_RECEIVER_LEVEL = 2


@dataclasses.dataclass(frozen=True)
class ReflectionSettings:
    """Discretisation of the diffuse reflections; every field enters the cache key."""

    bounces: int = 3  # K: reflection orders computed (issue 4: default 3)
    # m, longest patch edge away from the emitters. 1.5 m keeps los_hall (2160 m^2)
    # near 5000 patches: the transfer matrix then builds in well under 60 s.
    patch_size_m: float = 1.5
    # Patches near an emitter: longest edge <= this x distance to the emitter.
    emitter_refinement: float = 0.5
    min_patch_m: float = 0.01  # m, the emitter refinement stops at this edge length
    # Transfer pairs closer than near_factor x (r_i + r_j) use the exact polygon kernel.
    near_factor: float = 2.0
    # Fast path (reflection_volume): irradiance volume node spacing, m. 0.5 m keeps
    # los_hall at 21600 nodes (7 MB of float32 probes per emitter-bounce).
    volume_spacing_m: float = 0.5
    # Cluster cut for the node gathers: a cluster is one element when its radius is at
    # most volume_theta x distance (volume_theta_patch for a single patch) ...
    volume_theta: float = 0.3
    volume_theta_patch: float = 0.45
    # ... and the remaining near patches are split until each piece's radius is at most
    # volume_sub_theta x distance.
    volume_sub_theta: float = 0.3
    # Receiver normals per node: a side x side octahedral grid (reflection_volume), odd
    # so that +-x, +-y, +-z (down- and side-facing photodiodes) are samples; 13 x 13 =
    # 169 normals ~0.13 rad apart halve the error of 9 x 9 (measured, los_hall).
    volume_normal_side: int = 13
    # Non-cosine angular response or FOV < 90 deg: near patches are split into 4^L
    # sub-triangles, each weighted by response(c) / c at its centroid direction.
    response_subdivision: int = 2

    def __post_init__(self):
        if self.bounces < 0:
            raise ValueError(f"bounces must be >= 0, got {self.bounces}")
        if self.volume_normal_side < 3 or self.volume_normal_side % 2 == 0:
            raise ValueError("volume_normal_side must be odd and >= 3, got "
                             f"{self.volume_normal_side}")
        for name in ("patch_size_m", "emitter_refinement", "min_patch_m", "near_factor",
                     "volume_spacing_m", "volume_theta", "volume_theta_patch",
                     "volume_sub_theta"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")


# ----------------------------------------------------------------------------------
# Patches.
# ----------------------------------------------------------------------------------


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


def _subdivision_template(n: int) -> np.ndarray:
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
        template = _subdivision_template(int(level))  # (S, 3, 3)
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


# ----------------------------------------------------------------------------------
# Kernels.
# ----------------------------------------------------------------------------------


def point_to_triangle_form_factor(points_W, normals_W, triangles_W) -> np.ndarray:
    """(M,) exact form factor from a differential area at points_W[m] (unit normal
    normals_W[m]) to the triangle triangles_W[m] (3, 3), i.e.

        F = integral_triangle cos(psi) cos(beta) / (pi d^2) dA,

    the irradiance an ideal cosine receiver gets from the triangle emitting unit
    exitance (radiance 1/pi) from its front side (the side its winding's normal faces).
    Lambert's contour integral (e.g. Howell's catalog, "differential element to
    polygon"): F = -(1/2pi) sum_edges gamma_k n . (R_k x R_k+1) / |R_k x R_k+1|, over
    the part of the triangle in front of the receiver's plane (clipped here); 0 when
    the point is not in front of the triangle.
    """
    x = np.asarray(points_W, float).reshape(-1, 3)
    n = np.asarray(normals_W, float).reshape(-1, 3)
    tri = np.asarray(triangles_W, float).reshape(-1, 3, 3)
    R = tri - x[:, None, :]  # (M, 3, 3) point -> vertices
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    tri_n = _cross(e1, e2)
    front = np.einsum("ij,ij->i", R[:, 0], tri_n) < 0.0  # point in front of the triangle
    h = np.einsum("mkj,mj->mk", R, n)  # vertex heights above the receiver plane
    above = front & (h >= 0.0).all(axis=1)
    F = np.zeros(len(x))
    if above.any():  # the common case: the whole triangle in front of the receiver
        F[above] = _contour_sum(R[above], n[above])
    straddle = np.flatnonzero(front & ~above & (h > 0.0).any(axis=1))
    if len(straddle):
        F[straddle] = _clipped_contour_sum(R[straddle], n[straddle], h[straddle])
    return np.maximum(F, 0.0)


def _cross(a, b):
    """a x b over the last axis (faster than np.cross on small arrays)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _contour_sum(poly, n):
    """-(1/2pi) sum_k gamma_k n.(u_k x u_k+1)/|u_k x u_k+1| over the closed polygon
    poly (M, V, 3) (vectors from the receiver); zero-length edges add nothing."""
    norm = np.sqrt((poly * poly).sum(-1))
    u = poly / np.maximum(norm, 1e-300)[..., None]
    v = np.roll(u, -1, axis=1)
    cr = _cross(u, v)
    s = np.sqrt((cr * cr).sum(-1))
    gamma = np.arctan2(s, (u * v).sum(-1))
    ok = s > 1e-15
    term = np.where(ok, gamma * (cr * n[:, None, :]).sum(-1) / np.where(ok, s, 1.0), 0.0)
    return -term.sum(axis=1) / (2.0 * math.pi)


def _clipped_contour_sum(R, n, h):
    """_contour_sum of the triangles R (M, 3, 3) clipped to h >= 0 (Sutherland-Hodgman
    against the receiver's plane: per edge its start vertex if inside and the crossing
    point if it crosses; at most 4 vertices survive, padded with the first)."""
    inside = h >= 0.0
    nxt = [1, 2, 0]
    crosses = inside != inside[:, nxt]
    t = h / np.where(crosses, h - h[:, nxt], 1.0)
    cut = R + t[..., None] * (R[:, nxt] - R)
    slots = np.stack([R[:, 0], cut[:, 0], R[:, 1], cut[:, 1], R[:, 2], cut[:, 2]], axis=1)
    valid = np.stack([inside[:, 0], crosses[:, 0], inside[:, 1], crosses[:, 1],
                      inside[:, 2], crosses[:, 2]], axis=1)
    order = np.argsort(~valid, axis=1, kind="stable")[:, :4]
    poly = np.take_along_axis(slots, order[..., None], axis=1)  # (M, 4, 3)
    used = np.take_along_axis(valid, order, axis=1)
    poly = np.where(used[..., None], poly, poly[:, :1])
    return np.where(used.sum(axis=1) >= 3, _contour_sum(poly, n), 0.0)


def _near_receiver_points(patches: Patches, idx) -> np.ndarray:
    """(len(idx), 16, 3) centroids of the 16 sub-triangles of patches idx."""
    template = _subdivision_template(2 ** _NEAR_RECEIVER_LEVEL).mean(axis=1)  # (16, 3)
    return np.einsum("qk,pkj->pqj", template, patches.vertices[idx])


def transfer_matrix(geometry: SceneGeometry, patches: Patches,
                    settings: ReflectionSettings, *, block_rows: int = 256) -> np.ndarray:
    """(P, P) float32 G with E_j = sum_i G[j, i] B_i (see the module docstring, step 3).

    G[j, i] is the form factor from patch j to patch i with visibility; A_j G[j, i] is
    symmetric.
    """
    P = len(patches)
    C, Nrm, A, r = patches.centroid, patches.normal, patches.area, patches.radius
    S = np.zeros((P, P), np.float32)  # A_j F_ji, before symmetrising
    near_j, near_i = [], []
    for start in range(0, P, block_rows):
        rows = np.arange(start, min(P, start + block_rows))
        D = C[None, :, :] - C[rows, None, :]  # (b, P, 3) from j to i
        d2 = np.einsum("bpk,bpk->bp", D, D)
        cj = np.maximum(np.einsum("bpk,bk->bp", D, Nrm[rows]), 0.0)
        ci = np.maximum(-np.einsum("bpk,pk->bp", D, Nrm), 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            K = cj * ci / (math.pi * d2 * d2) * A[None, :]
        reach = settings.near_factor * (r[None, :] + r[rows, None])
        near = d2 < reach * reach
        K[near] = 0.0
        near[np.arange(len(rows)), rows] = False  # a flat patch does not see itself
        jj, ii = np.nonzero(near)
        near_j.append(rows[jj])
        near_i.append(ii)
        S[rows] = (K * A[rows, None]).astype(np.float32)
    nj, ni = np.concatenate(near_j), np.concatenate(near_i)
    if len(nj):
        F = np.zeros(len(nj))
        for s in range(0, len(nj), 20000):
            j, i = nj[s:s + 20000], ni[s:s + 20000]
            pts = _near_receiver_points(patches, j)  # (m, Q, 3)
            q = pts.shape[1]
            f = point_to_triangle_form_factor(
                pts.reshape(-1, 3), np.repeat(Nrm[j], q, axis=0),
                np.repeat(patches.vertices[i], q, axis=0)).reshape(-1, q)
            F[s:s + 20000] = f.mean(axis=1)
        S[nj, ni] = (A[nj] * F).astype(np.float32)
    # Reciprocity: A_j F_ji = A_i F_ij. Symmetrise in blocks to bound the memory.
    for a in range(0, P, 2048):
        for b in range(a, P, 2048):
            X = S[a:a + 2048, b:b + 2048]
            Y = S[b:b + 2048, a:a + 2048]
            M = 0.5 * (X + Y.T)
            S[a:a + 2048, b:b + 2048] = M
            S[b:b + 2048, a:a + 2048] = M.T
    _apply_pair_visibility(geometry, patches, S)
    S /= A[:, None].astype(np.float32)
    return S


def _apply_pair_visibility(geometry: SceneGeometry, patches: Patches, S: np.ndarray,
                           chunk: int = 2_000_000) -> None:
    """Zero S[j, i] and S[i, j] where the centroid-to-centroid segment is blocked."""
    if len(geometry.mesh.faces) == 0:
        return
    C = patches.centroid
    jj, ii = np.nonzero(np.triu(S > 0.0, k=1))
    for s in range(0, len(jj), chunk):
        j, i = jj[s:s + chunk], ii[s:s + chunk]
        blocked = geometry.occluded(C[j], C[i])
        S[j[blocked], i[blocked]] = 0.0
        S[i[blocked], j[blocked]] = 0.0


def patch_direct_irradiance(geometry: SceneGeometry, emitter, patches: Patches
                            ) -> np.ndarray:
    """(P,) W/m^2, patch mean of the emitter's direct irradiance (three-point rule)."""
    if len(patches) == 0:
        return np.zeros(0)
    pts = patches.quadrature_points(_STRANG_FIX_3)  # (P, 3, 3)
    q = pts.shape[1]
    E = direct_irradiance(geometry, [emitter], pts.reshape(-1, 3),
                          np.repeat(patches.normal, q, axis=0))
    return E.reshape(-1, q).mean(axis=1)


def bounce_irradiance(G: np.ndarray, reflectance: np.ndarray, direct: np.ndarray,
                      orders: int) -> np.ndarray:
    """(orders, P): incident irradiance after 0, 1, ... orders-1 reflections."""
    out = np.zeros((orders, len(direct)))
    if orders == 0:
        return out
    out[0] = direct
    for k in range(1, orders):
        out[k] = G @ (reflectance * out[k - 1]).astype(np.float32)
    return out


# ----------------------------------------------------------------------------------
# Final gather over individual patches (reference; near patches of the fast path).
# ----------------------------------------------------------------------------------


def _unit(v):
    v = np.asarray(v, float).reshape(-1, 3)
    return v / np.sqrt(np.einsum("ij,ij->i", v, v))[:, None]


def patch_gather_factors(patches: Patches, patch_idx, points_W, normals_W, *,
                         fov_deg: float = 90.0,
                         angular_response: Callable | None = None,
                         subdivision: int = 2) -> np.ndarray:
    """(M,) receiver irradiance per unit patch exitance, before visibility.

    Pair m is patch patch_idx[m] seen by the receiver at points_W[m] with unit normal
    normals_W[m]. The ideal cosine receiver with FOV >= 90 deg gets the exact polygon
    form factor; otherwise the patch is split into 4^subdivision sub-triangles, each
    weighted by response(c) / c at its centroid direction (0 outside the FOV).
    """
    idx = np.asarray(patch_idx, np.int64)
    x = np.asarray(points_W, float).reshape(-1, 3)
    n = np.asarray(normals_W, float).reshape(-1, 3)
    if angular_response is None and fov_deg >= 90.0:
        return point_to_triangle_form_factor(x, n, patches.vertices[idx])
    template = _subdivision_template(2 ** subdivision)  # (S, 3, 3)
    sub = np.einsum("skc,mcj->mskj", template, patches.vertices[idx])  # (M, S, 3, 3)
    s = sub.shape[1]
    xs = np.repeat(x, s, axis=0)
    ns = np.repeat(n, s, axis=0)
    F = point_to_triangle_form_factor(xs, ns, sub.reshape(-1, 3, 3))
    v = sub.reshape(-1, 3, 3).mean(axis=1) - xs
    c = np.einsum("ij,ij->i", v, ns) / np.sqrt(np.einsum("ij,ij->i", v, v))
    cos_fov = math.cos(math.radians(min(max(fov_deg, 0.0), 180.0)))
    ok = (c > 1e-9) & (c >= cos_fov)
    c_safe = np.where(ok, c, 1.0)
    response = c_safe if angular_response is None else np.asarray(
        angular_response(c_safe), float)
    weight = np.where(ok, response / c_safe, 0.0)
    return (F * weight).reshape(-1, s).sum(axis=1)


def receiver_to_points_visible(geometry: SceneGeometry, points_W, normals_W,
                               targets_W) -> np.ndarray:
    """(M,) bool: nothing blocks the segment from each receiver (started
    SURFACE_EPSILON_M off it along its normal, as in transport.direct_irradiance) to
    its target point on a surface."""
    start = np.asarray(points_W, float) + SURFACE_EPSILON_M * np.asarray(normals_W, float)
    return ~geometry.occluded(start, targets_W)


# ----------------------------------------------------------------------------------
# The model.
# ----------------------------------------------------------------------------------


def _hash_inputs(geometry: SceneGeometry, emitters, settings: ReflectionSettings,
                 scene_hash: str | None) -> str:
    h = hashlib.sha256()
    h.update(f"aira_drake.reflections v{CACHE_FORMAT_VERSION}".encode())
    h.update(json.dumps(dataclasses.asdict(settings), sort_keys=True).encode())
    h.update(np.ascontiguousarray(geometry.mesh.vertices, np.float64).tobytes())
    h.update(np.ascontiguousarray(geometry.mesh.faces, np.int64).tobytes())
    h.update(np.ascontiguousarray(geometry.reflectance, np.float64).tobytes())
    st = geometry.station
    if st is not None:
        h.update(repr((list(st.position), list(st.pad_size), st.glass_transmittance,
                       st.yaw_deg)).encode())
    theta = np.linspace(0.0, math.pi, 721)  # rad, 0.25 deg steps
    for e in emitters:
        h.update(np.ascontiguousarray(np.concatenate(
            [e.p_WS, e.axis_W, [e.radiant_power_w]]), np.float64).tobytes())
        # the pattern, sampled: any pattern class hashes by what it radiates
        h.update(np.ascontiguousarray(e.pattern.intensity_per_watt(theta),
                                      np.float64).tobytes())
    h.update(str(scene_hash).encode())
    return h.hexdigest()


def default_cache_dir() -> Path:
    """``.cache/reflections`` under the repository root (ignored by git)."""
    return REFLECTIONS_CACHE_DIR


class ReflectionModel:
    """Per-unit-power reflection results for one scene, and their final gather.

    Build with :meth:`build`. Attributes:
        settings: the ReflectionSettings used.
        patches: the Patches.
        incident_w_m2: (n_emitters, K, P) W/m^2 at nominal emitter power, incident on
            the patches after 0 .. K-1 reflections (order 0 is the direct light).
        exitance_w_m2: (n_emitters, K, P) W/m^2, reflectance x incident_w_m2: what
            lights bounce order 1 .. K at a receiver.
        volume: the reflection_volume.IrradianceVolume of the fast path.
        build_seconds: s, how long the precomputation took when it was computed.
        from_cache: whether this instance was read from the disk cache.
        cache_key: the SHA-256 hex digest the cache file is named by.
    """

    def __init__(self, geometry, emitters, settings, patches, incident, volume,
                 build_seconds, from_cache, cache_key):
        self.geometry = geometry
        self.emitters = list(emitters)
        self.settings = settings
        self.patches = patches
        self.incident_w_m2 = np.asarray(incident, float)
        self.exitance_w_m2 = self.incident_w_m2 * patches.reflectance[None, None, :]
        self.volume = volume
        self.build_seconds = float(build_seconds)
        self.from_cache = bool(from_cache)
        self.cache_key = cache_key

    @property
    def bounces(self) -> int:
        return self.settings.bounces

    # ------------------------------------------------------------------ build / cache
    @classmethod
    def build(cls, geometry: SceneGeometry, emitters: Sequence,
              settings: ReflectionSettings = ReflectionSettings(), *,
              cache_dir: str | Path | None = None, scene_hash: str | None = None
              ) -> "ReflectionModel":
        """Precompute (or read from ``cache_dir``) everything receiver-independent.

        Args:
            geometry: the scene's optical mesh.
            emitters: emitters.PointEmitter list (nominal powers).
            settings: the discretisation.
            cache_dir: directory for the cache file; None: no disk cache.
            scene_hash: e.g. scene.scene_content_hash(path); enters the key.
        """
        from aira_drake.light.reflections.volume import IrradianceVolume

        key = _hash_inputs(geometry, emitters, settings, scene_hash)
        path = None
        if cache_dir is not None:
            path = Path(cache_dir) / f"reflections-{key[:32]}.npz"
            if path.is_file():
                model = cls._load(path, key, geometry, emitters, settings)
                if model is not None:
                    return model
        t0 = time.perf_counter()
        patches = make_patches(geometry, emitters, settings)
        K = settings.bounces
        incident = np.zeros((len(emitters), K, len(patches)))
        if K > 0 and len(patches) and len(emitters):
            direct = np.stack([patch_direct_irradiance(geometry, e, patches)
                               for e in emitters])
            G = transfer_matrix(geometry, patches, settings) if K > 1 else None
            for e in range(len(emitters)):
                incident[e] = bounce_irradiance(G, patches.reflectance, direct[e], K)
            del G
        exitance = incident * patches.reflectance[None, None, :]
        volume = IrradianceVolume.build(geometry, patches, exitance, settings)
        seconds = time.perf_counter() - t0
        model = cls(geometry, emitters, settings, patches, incident, volume, seconds,
                    False, key)
        if path is not None:
            model._save(path)
        return model

    def _save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.stem + f".{time.monotonic_ns()}.tmp.npz")
        arrays = {"key": np.array(self.cache_key), "vertices": self.patches.vertices,
                  "reflectance": self.patches.reflectance, "face": self.patches.face,
                  "incident": self.incident_w_m2,
                  "build_seconds": np.array(self.build_seconds)}
        arrays.update({f"volume_{k}": v for k, v in self.volume.to_arrays().items()})
        np.savez_compressed(tmp, **arrays)
        tmp.replace(path)  # atomic: a reader never sees a half-written file

    @classmethod
    def _load(cls, path, key, geometry, emitters, settings):
        from aira_drake.light.reflections.volume import IrradianceVolume

        try:
            with np.load(path, allow_pickle=False) as data:
                if str(data["key"]) != key:
                    return None
                patches = Patches(data["vertices"], data["reflectance"], data["face"])
                volume = IrradianceVolume.from_arrays(
                    {k[len("volume_"):]: data[k] for k in data.files
                     if k.startswith("volume_")})
                return cls(geometry, emitters, settings, patches, data["incident"],
                           volume, float(data["build_seconds"]), True, key)
        except (OSError, KeyError, ValueError):
            return None  # unreadable or from another layout: rebuild

    # ------------------------------------------------------------------ queries
    def _scaled(self, per_emitter: np.ndarray, emitter_power_scale) -> np.ndarray:
        """(E, K, N) -> (K, N), emitter powers scaled."""
        if emitter_power_scale is None:
            return per_emitter.sum(axis=0)
        k = np.asarray(emitter_power_scale, float).reshape(-1)
        return np.einsum("e,ekn->kn", k, per_emitter)

    def _empty(self, n_points: int) -> bool:
        return (self.settings.bounces == 0 or n_points == 0 or len(self.patches) == 0
                or not self.emitters)

    def reflected_irradiance(self, points_W, normals_W, *, fov_deg: float = 90.0,
                             angular_response: Callable | None = None,
                             emitter_power_scale=None) -> np.ndarray:
        """(K, N) W/m^2, reflected irradiance per bounce order 1..K (fast path).

        Interpolated from the irradiance volume (reflection_volume) for the ideal
        cosine receiver with FOV >= 90 deg; other responses, receivers outside the
        volume and receivers that see none of its valid nodes get the reference gather.
        Args as in transport.direct_irradiance.
        """
        p = np.asarray(points_W, float).reshape(-1, 3)
        n = _unit(normals_W) if len(p) else np.zeros((0, 3))
        E, K = len(self.emitters), self.settings.bounces
        if self._empty(len(p)):
            return np.zeros((K, len(p)))
        if angular_response is None and fov_deg >= 90.0:
            flat, fallback = self.volume.irradiance(self.geometry, p, n)
        else:  # the volume holds the cosine receiver only
            flat, fallback = np.zeros((E * K, len(p))), np.ones(len(p), bool)
        per_emitter = flat.reshape(E, K, len(p))
        if fallback.any():
            per_emitter[:, :, fallback] = self._reference(
                p[fallback], n[fallback], fov_deg, angular_response)
        return self._scaled(per_emitter, emitter_power_scale)

    def reflected_total(self, points_W, normals_W, *, fov_deg: float = 90.0,
                        angular_response: Callable | None = None,
                        emitter_power_scale=None) -> np.ndarray:
        """(N,) W/m^2, reflected_irradiance summed over the bounce orders.

        A simulation step's few photodiodes in clear cells are answered straight from
        the irradiance volume's stencil (the octahedral map needs only the normals'
        directions), without the per-order arrays."""
        p = np.asarray(points_W, float).reshape(-1, 3)
        if (angular_response is None and fov_deg >= 90.0 and not self._empty(len(p))
                and len(p) <= self.volume.FEW_RECEIVERS):
            volume = self.volume
            side = int(round(math.sqrt(volume.probes.shape[-1])))
            flat = volume._irradiance_few(p, np.asarray(normals_W, float).reshape(-1, 3),
                                          side)
            if flat is not None:  # (E K, N), emitter-major
                K = self.settings.bounces
                scale = (np.ones(len(self.emitters)) if emitter_power_scale is None
                         else np.asarray(emitter_power_scale, float).reshape(-1))
                return np.repeat(scale, K) @ flat
        return self.reflected_irradiance(
            p, normals_W, fov_deg=fov_deg, angular_response=angular_response,
            emitter_power_scale=emitter_power_scale).sum(axis=0)

    def reflected_irradiance_reference(self, points_W, normals_W, *, fov_deg: float = 90.0,
                                       angular_response: Callable | None = None,
                                       emitter_power_scale=None) -> np.ndarray:
        """(K, N) W/m^2 like reflected_irradiance, gathering from every patch with the
        exact polygon kernel and one visibility ray per patch (brute force)."""
        p = np.asarray(points_W, float).reshape(-1, 3)
        n = _unit(normals_W) if len(p) else np.zeros((0, 3))
        if self._empty(len(p)):
            return np.zeros((self.settings.bounces, len(p)))
        return self._scaled(self._reference(p, n, fov_deg, angular_response),
                            emitter_power_scale)

    def _reference(self, p, n, fov_deg, angular_response) -> np.ndarray:
        """(E, K, N) per emitter at nominal power."""
        P = len(self.patches)
        E, K = self.exitance_w_m2.shape[:2]
        out = np.zeros((E, K, len(p)))
        idx = np.arange(P)
        for r in range(len(p)):
            f = patch_gather_factors(self.patches, idx, np.tile(p[r], (P, 1)),
                                     np.tile(n[r], (P, 1)), fov_deg=fov_deg,
                                     angular_response=angular_response,
                                     subdivision=self.settings.response_subdivision)
            lit = np.flatnonzero(f > 0.0)
            vis = receiver_to_points_visible(self.geometry, np.tile(p[r], (len(lit), 1)),
                                             np.tile(n[r], (len(lit), 1)),
                                             self.patches.centroid[lit])
            out[:, :, r] = self.exitance_w_m2[:, :, lit] @ np.where(vis, f[lit], 0.0)
        return out
