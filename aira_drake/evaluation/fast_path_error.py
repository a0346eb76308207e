"""How far the reflections' fast path (the irradiance volume the flights read) is from
the reference gather, over random receivers in a scene's free space.

Issue 11's target: 3 % rms and 8 % max over random free-space receivers at least
0.1 m from any surface, random normals, reflected irradiance summed over bounces.
"""

from __future__ import annotations

import dataclasses

import fcl
import numpy as np

from aira_drake.light.reflections.model import ReflectionModel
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
