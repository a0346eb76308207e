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
  over the sphere (a spherical Fibonacci set), weight 4 pi / M, summed per direction
  bin so that any receiver normal and angular response can be evaluated later.

Frames: world W, z up; lengths m, irradiance W/m^2, radiance W/(m^2 sr).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from aira_drake.light.direct import direct_irradiance_unit, responses_per_emitter
from aira_drake.light.reflections.octahedral import direction_bins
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
        # normalised once as direct_irradiance would normalise them at every hit
        normal = np.asarray(geometry.face_normals, float).reshape(-1, 3)
        length = np.sqrt(np.einsum("ij,ij->i", normal, normal))
        self._unit_face_normal = normal / np.where(length > 0.0, length, 1.0)[:, None]

    def radiance(self, origins_W, directions_W, explicit=None) -> np.ndarray:
        """(E, K, M) W/(m^2 sr) leaving the first surface hit by each ray (unit
        directions) towards its origin, bounce order 1 .. K; 0 where a ray escapes or
        meets a surface's back.

        explicit: (P,) bool, patches whose first bounce the caller adds itself
        (:func:`explicit_first_bounce`) wherever they are far from the ray's origin
        (:data:`EXPLICIT_DISTANCE` radii); the rays read 0 there for order 1."""
        o = np.asarray(origins_W, float).reshape(-1, 3)
        d = np.asarray(directions_W, float).reshape(-1, 3)
        E, K = len(self.emitters), self.bounces
        out = np.zeros((E, K, len(o)))
        if K == 0 or not len(o):
            return out
        tri, dist, u, v = self.geometry.first_hit_barycentric(o, d)
        hit = np.flatnonzero(tri >= 0)
        normal = self._unit_face_normal[tri[hit]]
        facing = np.einsum("ij,ij->i", d[hit], normal) < 0.0
        front = hit[facing]
        if not len(front):
            return out
        face, unit_normal = tri[front], normal[facing]
        point = o[front] + d[front] * dist[front, None]
        rho_pi = self.geometry.reflectance[face] / math.pi
        first = np.ones(len(front), bool)
        if K > 1 or explicit is not None:
            patch = self.patches.tree.locate(face, point, (u[front], v[front]))
            on = patch >= 0
            if explicit is not None:  # the same test as explicit_first_bounce's
                near = np.flatnonzero(on)
                near = near[explicit[patch[near]]]
                hot = patch[near]
                gap = self.patches.centroid[hot] - o[front[near]]
                first[near[(gap * gap).sum(-1) > (
                    EXPLICIT_DISTANCE * self.patches.radius[hot]) ** 2]] = False
        lit = np.flatnonzero(first)  # the rays whose first bounce is traced here
        for e, emitter in enumerate(self.emitters):
            out[e, 0, front[lit]] = rho_pi[lit] * direct_irradiance_unit(
                self.geometry, [emitter], point[lit], unit_normal[lit])
        if K > 1:
            out[:, 1:, front[on]] = (rho_pi[on]
                                     * self.incident_w_m2[:, 1:K, patch[on]])
        return out

    def explicit_first_bounce(self, points_W, explicit) -> tuple[np.ndarray, np.ndarray]:
        """The first bounce from the patches ``explicit`` (indices) at points_W (N, 3),
        for those at least EXPLICIT_DISTANCE radii away: ((E, N, H) W/m^2, each
        patch's radiance rho E^(0) / pi times the solid angle it subtends (exact,
        Van Oosterom and Strackee 1983), 0 where its centroid is hidden or it is turned
        away; (N, H, 3) unit directions towards the patches' centroids)."""
        p = np.asarray(points_W, float).reshape(-1, 3)
        c = self.patches.centroid[explicit]  # (H, 3)
        v = c[None] - p[:, None]  # (N, H, 3)
        d = np.sqrt((v * v).sum(-1))
        u = v / d[..., None]
        cos_beta = -(u * self.patches.normal[explicit][None]).sum(-1)
        far = (cos_beta > 0.0) & (d > EXPLICIT_DISTANCE * self.patches.radius[explicit])
        seen = np.zeros(far.shape, bool)
        i, h = np.nonzero(far)
        seen[i, h] = ~self.geometry.occluded(p[i], c[h])
        omega = np.zeros(far.shape)
        omega[i, h] = _triangle_solid_angle(
            self.patches.vertices[explicit][h] - p[i][:, None, :])
        radiance = (self.patches.reflectance[explicit] / math.pi
                    * self.incident_w_m2[:, 0, explicit])  # (E, H)
        return radiance[:, None, :] * np.where(seen, omega, 0.0)[None], u


def _triangle_solid_angle(r: np.ndarray) -> np.ndarray:
    """(M,) sr subtended by triangles whose vertices are r (M, 3, 3), relative to the
    viewpoint (Van Oosterom and Strackee's formula)."""
    a, b, c = r[:, 0], r[:, 1], r[:, 2]
    la, lb, lc = (np.sqrt((x * x).sum(-1)) for x in (a, b, c))
    triple = np.abs((a * np.cross(b, c)).sum(-1))
    denom = (la * lb * lc + (a * b).sum(-1) * lc + (a * c).sum(-1) * lb
             + (b * c).sum(-1) * la)
    return 2.0 * np.arctan2(triple, denom)


# A patch whose first bounce is added explicitly (SurfaceLight.explicit_first_bounce)
# goes into the direction bin of its centroid from this many patch radii away: it then
# spans at most 28 deg, about two bins, and a cosine receiver's response varies over it
# by less than 2 % about the centroid's (the solid angle itself is exact).
EXPLICIT_DISTANCE = 4.0


def gather(light: SurfaceLight, points_W, normals_W, n_rays: int, *,
           fov_deg: float = 90.0,
           angular_response: Callable[[np.ndarray], np.ndarray] | None = None
           ) -> np.ndarray:
    """(E, K, N) W/m^2 reflected irradiance at receivers (unit normals), bounce orders
    1 .. K, from n_rays cosine-distributed rays each. angular_response: as in
    direct.direct_irradiance (one callable, or one per emitter)."""
    p = np.asarray(points_W, float).reshape(-1, 3)
    n = np.asarray(normals_W, float).reshape(-1, 3)
    E, K = len(light.emitters), light.bounces
    out = np.zeros((E, K, len(p)))
    local = cosine_directions(n_rays)
    c = local[:, 2]
    cos_fov = math.cos(math.radians(min(max(fov_deg, 0.0), 180.0)))
    # (E, M) each ray's weight for each emitter's response: pi / M x r(c) / c
    responses = responses_per_emitter(angular_response, E)
    shared = all(r is responses[0] for r in responses)
    ratio = np.stack([np.ones_like(c) if r is None else np.asarray(r(c), float) / c
                      for r in (responses[:1] if shared else responses)]
                     ) if E else np.ones((1, n_rays))
    weight = math.pi / n_rays * np.where(c >= cos_fov, ratio, 0.0)
    keep = (weight != 0.0).any(axis=0)
    local, weight = local[keep], weight[:, keep]
    if not len(local):
        return out
    per_batch = max(1, _RAY_BATCH // len(local))
    for s in range(0, len(p), per_batch):
        idx = np.arange(s, min(len(p), s + per_batch))
        dirs = np.einsum("nij,mj->nmi", normal_frames(n[idx]), local).reshape(-1, 3)
        start = np.repeat(p[idx] + SURFACE_EPSILON_M * n[idx], len(local), axis=0)
        L = light.radiance(start, dirs).reshape(E, K, len(idx), len(local))
        if len(weight) == 1:  # one response for all: one matrix-vector product
            out[:, :, idx] = L @ weight[0]
        else:
            out[:, :, idx] = np.einsum("eknm,em->ekn", L, weight)
    return out


def sphere_gather(light: SurfaceLight, points_W, n_rays: int, side: int,
                  explicit: np.ndarray | None = None, workers: int = 1) -> np.ndarray:
    """(N, E K, side^2) float32 W/m^2: the light arriving at each point, bounce orders
    1 .. K, from n_rays directions spread over the sphere, summed per direction bin
    of the side x side octahedral map (:func:`.octahedral.direction_bins`). Bin b
    holds the sum over its rays of L x 4 pi / n_rays, so a receiver with angular
    response r gets sum_b value_b r(n . d_b), d_b the bin's direction.

    explicit: (P,) bool, patches whose first bounce is added as point sources
    (:meth:`SurfaceLight.explicit_first_bounce`) where they are far enough, in the
    bin of their own direction, instead of by the rays. For small bright patches (the
    floor beside a bulb): 2048 rays hit a spot 7 m away too rarely to weigh it
    (nlos_env4: 18 % off).

    workers: processes to share the points among (forked, so the scene's ray engine is
    inherited, not rebuilt). The points go in the same batches whatever the count, so
    the result is bit-identical to one process's.
    """
    p = np.asarray(points_W, float).reshape(-1, 3)
    E, K = len(light.emitters), light.bounces
    batch = _SphereBatch(light, n_rays, side, explicit)
    per_batch = max(1, _RAY_BATCH // n_rays)
    starts = range(0, len(p), per_batch)
    chunks = [p[s:s + per_batch] for s in starts]
    out = np.zeros((len(p), E * K, side * side), np.float32)
    if workers > 1 and len(chunks) > 1:
        results = _in_forked_workers(batch, chunks, workers)
    else:
        results = map(batch, chunks)
    for s, value in zip(starts, results):
        out[s:s + per_batch] = value
    return out


class _SphereBatch:
    """sphere_gather for one batch of points: a callable, so forked workers can run it."""

    def __init__(self, light: SurfaceLight, n_rays: int, side: int, explicit):
        self.light, self.side = light, side
        self.dirs = sphere_directions(n_rays)
        # (M, B) one-hot x each ray's solid angle: the binning as one BLAS product
        self.project = np.zeros((n_rays, side * side))
        self.project[np.arange(n_rays), direction_bins(side, self.dirs)] = (
            4.0 * math.pi / n_rays)
        self.hot = (np.flatnonzero(explicit) if explicit is not None and light.bounces > 0
                    else np.zeros(0, int))
        self.explicit = explicit if len(self.hot) else None
        # The point sources' own sum needs only the patches some emitter lights (the
        # others add zeros); the rays still skip every explicit patch's first bounce.
        if len(self.hot):
            self.hot = self.hot[(light.incident_w_m2[:, 0, self.hot] > 0.0).any(axis=0)]

    def __call__(self, p: np.ndarray) -> np.ndarray:
        light, n_rays, n_bins = self.light, len(self.dirs), self.side * self.side
        E, K, B = len(light.emitters), light.bounces, len(p)
        L = light.radiance(np.repeat(p, n_rays, axis=0), np.tile(self.dirs, (B, 1)),
                           self.explicit)
        # one (EK B, M) x (M, bins) product: a contiguous 2-D matmul runs in BLAS
        out = np.ascontiguousarray((L.reshape(E * K * B, n_rays) @ self.project).reshape(
            E * K, B, -1).transpose(1, 0, 2), np.float32)
        if len(self.hot):
            value, u = light.explicit_first_bounce(p, self.hot)  # (E, B, H), (B, H, 3)
            b = direction_bins(self.side, u.reshape(-1, 3)).reshape(B, -1)
            flat = (np.arange(B)[:, None] * n_bins + b).ravel()
            for e in range(E):
                out[:, e * K] += np.bincount(flat, value[e].ravel(), B * n_bins
                                             ).reshape(B, n_bins)
        return out


# The batch a forked worker runs: set in the parent just before the fork, so the
# workers inherit it (the ray engine's scene cannot be pickled).
_FORKED_BATCH = None


def _run_forked(chunk: np.ndarray) -> np.ndarray:
    return _FORKED_BATCH(chunk)


def _in_forked_workers(batch: _SphereBatch, chunks, workers: int):
    """The batch's results per chunk, in order, from `workers` forked processes."""
    global _FORKED_BATCH
    import multiprocessing

    _FORKED_BATCH = batch
    try:
        with multiprocessing.get_context("fork").Pool(min(workers, len(chunks))) as pool:
            return pool.map(_run_forked, chunks, chunksize=1)
    finally:
        _FORKED_BATCH = None
