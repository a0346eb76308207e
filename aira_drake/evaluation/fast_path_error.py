"""How far the reflections' fast path (the irradiance volume the flights read) is from
the reference gather, over random receivers in a scene's free space.

Issue 11's target: 3 % rms and 8 % max over random free-space receivers at least
0.1 m from any surface, random normals, reflected irradiance summed over bounces.
"""

from __future__ import annotations

import dataclasses

import fcl
import numpy as np

from aira_drake.light.reflections.gather import sphere_directions, sphere_gather
from aira_drake.light.reflections.model import ReflectionModel
from aira_drake.light.reflections.volume import bin_directions, explicit_patches
from aira_drake.scene.geometry import SceneGeometry

# m: the radius of the probe sphere the clearance test places at each candidate.
_PROBE_RADIUS_M = 1e-6


def free_space_receivers(geometry: SceneGeometry, count: int, rng, *,
                         clearance_m: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """(count, 3) m points uniform in the scene's free space at least clearance_m from
    every solid (room slabs, boxes, meshes, the station), with (count, 3) unit normals
    uniform on the sphere."""
    lo, hi = geometry.bounds
    points = []
    probe = fcl.Sphere(_PROBE_RADIUS_M)
    X = np.eye(4)
    for _ in range(200 * count):
        if len(points) == count:
            break
        X[:3, 3] = rng.uniform(lo, hi)
        if geometry.clearance(probe, X)[0] >= clearance_m:
            points.append(X[:3, 3].copy())
    if len(points) < count:
        raise ValueError(f"only {len(points)} of {count} random points are "
                         f"{clearance_m} m clear of the scene")
    n = rng.normal(size=(count, 3))
    return np.array(points), n / np.linalg.norm(n, axis=1)[:, None]


@dataclasses.dataclass
class FastPathError:
    """Relative error of the fast path's total reflected irradiance per receiver."""

    points_m: np.ndarray  # (N, 3)
    normals: np.ndarray  # (N, 3)
    reference_w_m2: np.ndarray  # (N,) bounces summed
    fast_w_m2: np.ndarray  # (N,)

    @property
    def relative(self) -> np.ndarray:
        return self.fast_w_m2 / self.reference_w_m2 - 1.0

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.relative**2)))

    @property
    def max_abs(self) -> float:
        return float(np.abs(self.relative).max())

    def worst(self, k: int = 5) -> list[dict]:
        order = np.argsort(-np.abs(self.relative))[:k]
        return [{"point_m": self.points_m[i].round(3).tolist(),
                 "normal": self.normals[i].round(3).tolist(),
                 "relative_error": float(self.relative[i])} for i in order]


def fast_path_error(model: ReflectionModel, points_m, normals) -> FastPathError:
    """The fast path (one receiver per query, as a flight asks) against the
    reference gather at each receiver."""
    reference = model.reflected_irradiance_reference(points_m, normals).sum(axis=0)
    fast = np.array([model.reflected_total(points_m[i:i + 1], normals[i:i + 1])[0]
                     for i in range(len(points_m))])
    return FastPathError(np.asarray(points_m), np.asarray(normals), reference, fast)


@dataclasses.dataclass
class NodeQuadratureError:
    """The volume's node gather against the reference gather at the nodes themselves:
    what the fast path would miss with exact interpolation. Relative errors at random
    (node, normal) pairs, per node ray count: as the volume stores them (the rays
    summed into direction bins, each weighed at its mean direction) and unbinned (each
    ray weighed at its own direction), which separates the rays' quadrature from the
    bins' angular resolution."""

    rays: list[int]  # rays per node gather
    first_bounce: np.ndarray  # (len(rays), N') where the first bounce is not dark
    total: np.ndarray  # (len(rays), N) bounces summed
    first_bounce_unbinned: np.ndarray  # (len(rays), N')
    total_unbinned: np.ndarray  # (len(rays), N)

    def summary(self) -> list[dict]:
        def stats(name, e):
            return {f"{name}_rms": float(np.sqrt(np.mean(e**2))),
                    f"{name}_max_abs": float(np.abs(e).max())}
        return [{"rays": m, **stats("first_bounce", f), **stats("total", t),
                 **stats("first_bounce_unbinned", fu), **stats("total_unbinned", tu)}
                for m, f, t, fu, tu in zip(self.rays, self.first_bounce, self.total,
                                           self.first_bounce_unbinned,
                                           self.total_unbinned)]


# A (node, normal) pair counts for the first bounce's relative error where that bounce
# is at least this fraction of the brightest pair's: a normal facing unlit surfaces only.
_DARK_FRACTION = 1e-3


def node_quadrature_error(model: ReflectionModel, count: int, rng,
                          rays: tuple[int, ...] = (2048,)) -> NodeQuadratureError:
    """Re-gathers `count` random valid nodes of the model's volume with each ray count
    (bins as the volume's) and compares them, at random unit normals, with the
    reference gather there (model.settings.gather_rays cosine rays). With the
    volume's own ray count the node's stored bins are what it re-gathers."""
    volume, settings = model.volume, model.settings
    rows = rng.choice(np.flatnonzero(volume.valid), count, replace=False)
    points = volume.positions[rows]
    n = rng.normal(size=(count, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    reference = model.reflected_irradiance_reference(points, n)  # (EK, N)
    lit = reference[0] > _DARK_FRACTION * reference[0].max()
    explicit = explicit_patches(model.light, settings)
    errors = {"binned": ([], []), "unbinned": ([], [])}
    for m in rays:
        probes = sphere_gather(model.light, points, m, settings.volume_direction_side,
                               explicit).astype(float)  # (N, EK, bins)
        directions = bin_directions(dataclasses.replace(settings, volume_rays=m))
        binned = np.einsum("nkb,nb->kn", probes, np.maximum(n @ directions.T, 0.0))
        for key, value in (("binned", binned),
                           ("unbinned", _unbinned_gather(model.light, points, n, m,
                                                         explicit))):
            value = value.reshape(len(model.emitters), -1, count).sum(axis=0)  # (K, N)
            errors[key][0].append(value[0, lit] / reference[0, lit] - 1.0)
            errors[key][1].append(value.sum(axis=0) / reference.sum(axis=0) - 1.0)
    return NodeQuadratureError(list(rays), *map(np.array, errors["binned"]),
                               *map(np.array, errors["unbinned"]))


def _unbinned_gather(light, points, normals, n_rays: int, explicit) -> np.ndarray:
    """(EK, N) W/m^2: gather.sphere_gather's rays and point sources, each weighed by
    the cosine at its own direction instead of its bin's."""
    E, K = len(light.emitters), light.bounces
    dirs = sphere_directions(n_rays)
    hot = np.flatnonzero(explicit)
    out = np.zeros((E * K, len(points)))
    for i, (p, n) in enumerate(zip(points, normals)):
        L = light.radiance(np.repeat(p[None], n_rays, axis=0), dirs,
                           explicit if len(hot) else None)
        out[:, i] = L.reshape(E * K, n_rays) @ (
            4.0 * np.pi / n_rays * np.maximum(dirs @ n, 0.0))
        if len(hot):
            value, u = light.explicit_first_bounce(p[None], hot)  # (E, 1, H), (1, H, 3)
            out[::K, i] += value[:, 0] @ np.maximum(u[0] @ n, 0.0)
    return out
