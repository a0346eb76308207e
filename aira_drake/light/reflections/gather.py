"""The final gather of the diffuse reflections: rays from a receiver read the surface
radiance where they land (step 5 of the method in :mod:`.model`).

A receiver at p with normal n gets, from bounce order k,

    E_k = integral over the hemisphere of L_k(first hit along w) r(cos psi) dw,

with r the angular response (cos psi for the ideal receiver). :class:`SurfaceLight`
gives the radiance L_k = rho / pi x E^(k-1) of a Lambertian surface at the point a ray
hits first:

- k = 1: E^(0) is the direct light at that very point (its shadow ray traced, the pad
  glass included: :func:`aira_drake.light.direct.direct_irradiance`), so shadow edges
  through doors and around corners are exact whatever the patch size;
- k >= 2: E^(k-1) is the radiosity solve's value on the patch under the hit point
  (:meth:`.patches.PatchTree.locate`), constant per patch.

Visibility is that of the rays themselves: a wall seen partly through a door is seen
exactly as far as each ray can see. The integral is a low-discrepancy quadrature
(deterministic, so a result is reproducible and a cache is valid):

- :func:`gather` (the reference): M cosine-distributed directions about n (Malley's
  method on a sunflower disk), weight pi / M x r(c) / c each;
- :func:`sphere_gather` (the irradiance volume's nodes): M directions spread evenly
  over the sphere (a spherical Fibonacci set), weight 4 pi / M, projected onto any
  number of receiver normals at once.

Frames: world W, z up; lengths m, irradiance W/m^2, radiance W/(m^2 sr).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from aira_drake.light.direct import direct_irradiance
from aira_drake.light.reflections.patches import Patches
from aira_drake.scene.geometry import SURFACE_EPSILON_M, SceneGeometry

_GOLDEN_ANGLE_RAD = math.pi * (3.0 - math.sqrt(5.0))

# Rays traced per call to the ray engine: bounds the memory of the (E, K, rays) arrays.
_RAY_BATCH = 1 << 17


def cosine_directions(m: int) -> np.ndarray:
    """(m, 3) unit directions about +z, distributed as cos(psi) / pi: a sunflower set
    on the unit disk (equal-area rings of the golden angle) lifted to the hemisphere."""
    k = np.arange(m) + 0.5
    r = np.sqrt(k / m)
    phi = k * _GOLDEN_ANGLE_RAD
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1.0 - r * r)], axis=1)


def sphere_directions(m: int) -> np.ndarray:
    """(m, 3) unit directions spread evenly over the sphere (spherical Fibonacci)."""
    k = np.arange(m) + 0.5
    z = 1.0 - 2.0 * k / m
    r = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    phi = k * _GOLDEN_ANGLE_RAD
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def normal_frames(normals: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations whose third column is each unit normal (Duff et al. 2017's
    branchless orthonormal basis)."""
    n = np.asarray(normals, float).reshape(-1, 3)
    sign = np.where(n[:, 2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    t = np.stack([1.0 + sign * n[:, 0] ** 2 * a, sign * b, -sign * n[:, 0]], axis=1)
    s = np.stack([b, sign + n[:, 1] ** 2 * a, -n[:, 1]], axis=1)
    return np.stack([t, s, n], axis=2)


class SurfaceLight:
    """The radiance of the scene's Lambertian surfaces per emitter and bounce order.

    Args:
        geometry: the scene's optical mesh.
        emitters: emitters.PointEmitter list at nominal power.
        patches: the Patches (with their tree) of the radiosity solve.
        incident_w_m2: (E, K, P) W/m^2 incident on the patches after 0 .. K-1
            reflections (order 0 is only used where no exact value is traced).
    """

    def __init__(self, geometry: SceneGeometry, emitters: Sequence, patches: Patches,
                 incident_w_m2: np.ndarray):
        self.geometry = geometry
        self.emitters = list(emitters)
        self.patches = patches
        self.incident_w_m2 = np.asarray(incident_w_m2, float)
        self.bounces = self.incident_w_m2.shape[1]
        self._face_normal = np.asarray(geometry.mesh.face_normals, float).reshape(-1, 3)

    def radiance(self, origins_W, directions_W) -> np.ndarray:
        """(E, K, M) W/(m^2 sr) leaving the first surface hit by each ray (unit
        directions) towards its origin, bounce order 1 .. K; 0 where a ray escapes or
        meets a surface's back."""
        o = np.asarray(origins_W, float).reshape(-1, 3)
        d = np.asarray(directions_W, float).reshape(-1, 3)
        E, K = len(self.emitters), self.bounces
        out = np.zeros((E, K, len(o)))
        if K == 0 or not len(o):
            return out
        tri, dist, u, v = self.geometry.first_hit_barycentric(o, d)
        normal = self._face_normal[np.where(tri >= 0, tri, 0)]
        front = np.flatnonzero((tri >= 0) & ((d * normal).sum(axis=1) < 0.0))
        if not len(front):
            return out
        face, normal = tri[front], normal[front]
        point = o[front] + d[front] * dist[front, None]
        rho_pi = self.geometry.reflectance[face] / math.pi
        for e, emitter in enumerate(self.emitters):
            out[e, 0, front] = rho_pi * direct_irradiance(self.geometry, [emitter], point,
                                                          normal)
        if K > 1:
            patch = self.patches.tree.locate(face, point, (u[front], v[front]))
            on = patch >= 0
            out[:, 1:, front[on]] = (rho_pi[on]
                                     * self.incident_w_m2[:, 1:K, patch[on]])
        return out


def gather(light: SurfaceLight, points_W, normals_W, n_rays: int, *,
           fov_deg: float = 90.0,
           angular_response: Callable[[np.ndarray], np.ndarray] | None = None
           ) -> np.ndarray:
    """(E, K, N) W/m^2 reflected irradiance at receivers (unit normals), bounce orders
    1 .. K, from n_rays cosine-distributed rays each."""
    p = np.asarray(points_W, float).reshape(-1, 3)
    n = np.asarray(normals_W, float).reshape(-1, 3)
    E, K = len(light.emitters), light.bounces
    out = np.zeros((E, K, len(p)))
    local = cosine_directions(n_rays)
    c = local[:, 2]
    cos_fov = math.cos(math.radians(min(max(fov_deg, 0.0), 180.0)))
    ratio = np.ones_like(c) if angular_response is None else (
        np.asarray(angular_response(c), float) / c)
    weight = math.pi / n_rays * np.where(c >= cos_fov, ratio, 0.0)  # (M,)
    keep = weight != 0.0
    local, weight = local[keep], weight[keep]
    if not len(local):
        return out
    per_batch = max(1, _RAY_BATCH // len(local))
    for s in range(0, len(p), per_batch):
        idx = np.arange(s, min(len(p), s + per_batch))
        dirs = np.einsum("nij,mj->nmi", normal_frames(n[idx]), local).reshape(-1, 3)
        start = np.repeat(p[idx] + SURFACE_EPSILON_M * n[idx], len(local), axis=0)
        L = light.radiance(start, dirs).reshape(E, K, len(idx), len(local))
        out[:, :, idx] = L @ weight
    return out


def sphere_gather(light: SurfaceLight, points_W, normals: np.ndarray, n_rays: int
                  ) -> np.ndarray:
    """(N, E K, S) float32 W/m^2: the irradiance of ideal cosine receivers at each
    point, for every one of the S unit normals (S, 3), bounce orders 1 .. K, from one
    set of n_rays directions spread over the sphere."""
    p = np.asarray(points_W, float).reshape(-1, 3)
    E, K = len(light.emitters), light.bounces
    dirs = sphere_directions(n_rays)
    # (M, S): each ray's cosine weight for each receiver normal, x its solid angle
    project = (np.maximum(dirs @ np.asarray(normals, float).T, 0.0)
               * (4.0 * math.pi / n_rays))
    out = np.zeros((len(p), E * K, len(normals)), np.float32)
    per_batch = max(1, _RAY_BATCH // n_rays)
    for s in range(0, len(p), per_batch):
        idx = np.arange(s, min(len(p), s + per_batch))
        L = light.radiance(np.repeat(p[idx], n_rays, axis=0), np.tile(dirs, (len(idx), 1)))
        # one (EK B, M) x (M, S) product: a contiguous 2-D matmul runs in BLAS
        out[idx] = (L.reshape(E * K * len(idx), n_rays) @ project).reshape(
            E * K, len(idx), -1).transpose(1, 0, 2)
    return out
