"""Fast path of the diffuse reflections: a precomputed irradiance volume (Greger et al.
1998, "The Irradiance Volume") with an octahedral map of receiver normals.

The landing simulation asks for the reflected irradiance of a few photodiodes at
50 Hz; gathering from thousands of patches per query (the reference,
model.ReflectionModel.reflected_irradiance_reference) costs milliseconds. So,
once per scene (cached with the model):

1. Nodes: a regular grid over the optical mesh's bounding box, node spacing at most
   ``volume_spacing_m``, nodes at cell centres (half a spacing off the room's faces).
   Nodes inside a solid (a box, a mesh obstacle) are marked invalid.
2. At every valid node, per emitter and bounce, the irradiance of an ideal cosine
   receiver is stored for volume_normal_side^2 normals on an octahedral grid
   (:mod:`.octahedral`; +-x, +-y, +-z among them), from one ray gather
   (:func:`.gather.sphere_gather`, volume_rays rays over the sphere): each ray reads
   the radiance where it lands, so the nodes see exactly what a receiver there would.
3. A query at p with normal n interpolates trilinearly between the 8 surrounding
   nodes (invalid nodes, and nodes the receiver cannot see, get weight 0) and
   bilinearly between the 4 surrounding normals of the octahedral grid.

Errors (docs/light.md, scripts/fast_path_error.py): the trilinear interpolation
dominates. It is largest close to a wall a receiver faces, where light that comes
through a door at a grazing angle falls off steeply as the wall hides it (env4: up to
+40 % at 0.5 m spacing); then the normal interpolation (the clamped cosine has a kink
at the horizon) and the gather's quadrature. Other angular responses or a FOV below 90 deg are not
represented: those queries, receivers outside the grid and receivers that see no
valid node are handed back to the reference gather.
"""


from __future__ import annotations

import dataclasses
import math

import numpy as np

from aira_drake.light.reflections.gather import sphere_gather
from aira_drake.light.reflections.octahedral import (octahedral_normals, octahedral_stencil,
                                                     octahedral_weights)
from aira_drake.scene.geometry import SURFACE_EPSILON_M


# Three ray directions for the inside-a-solid test of a node (hitting a back face =
# inside); generic directions so no ray runs along a face of the axis-aligned scenes.
_INSIDE_TEST_DIRS = np.array([[0.267, 0.535, 0.802], [-0.707, 0.408, -0.577],
                              [0.577, -0.816, 0.023]])


@dataclasses.dataclass
class IrradianceVolume:
    """Cosine-receiver irradiance at side^2 normals per node (module docstring)."""

    lo: np.ndarray  # (3,) m, grid box corner (the optical mesh's bounding box)
    hi: np.ndarray  # (3,) m, opposite corner
    dims: np.ndarray  # (3,) nodes per axis
    probes: np.ndarray  # (nodes, EK, side^2) float32 W/m^2 at nominal power
    valid: np.ndarray  # (nodes,) bool, node not inside a solid
    clear: np.ndarray  # (cells,) bool, no scene triangle's box meets the node cell

    _FIELDS = ("lo", "hi", "dims", "probes", "valid", "clear")
    FEW_RECEIVERS = 8  # queries up to this size may use _irradiance_few

    def __post_init__(self):
        self._flags = None  # valid and clear as bytes, made on the first scalar query
        # Python-number copies of the grid constants for _weights_scalar.
        self._scalar_grid = ([int(d) for d in self.dims], [float(s) for s in self.step],
                             [float(v) for v in self.lo],
                             [int(o) for o in self._corner_offsets()],
                             [max(int(d) - 1, 1) for d in self.dims])

    @property
    def step(self) -> np.ndarray:
        """(3,) m, node spacing per axis."""
        ext = self.hi - self.lo
        return np.where(ext > 0.0, ext / self.dims, 1.0)

    def node_positions(self) -> np.ndarray:
        ijk = np.stack(np.unravel_index(np.arange(int(np.prod(self.dims))),
                                        tuple(self.dims)), axis=1)
        return self.lo + (ijk + 0.5) * self.step

    def to_arrays(self) -> dict:
        return {k: getattr(self, k) for k in self._FIELDS}

    @classmethod
    def from_arrays(cls, a: dict) -> "IrradianceVolume":
        return cls(**{k: np.asarray(a[k]) for k in cls._FIELDS})

    # ------------------------------------------------------------------ build
    @classmethod
    def build(cls, geometry, light, settings) -> "IrradianceVolume":
        """Nodes, validity and probe values of a gather.SurfaceLight."""
        E, K = len(light.emitters), light.bounces
        v = light.patches.vertices.reshape(-1, 3)
        lo, hi = (v.min(axis=0), v.max(axis=0)) if len(v) else (np.zeros(3), np.zeros(3))
        spacing = settings.volume_spacing_m
        for _ in range(32):  # coarser where the box would need more than max nodes
            dims = np.maximum(1, np.ceil((hi - lo) / spacing - 1e-9)).astype(np.int64)
            if np.prod(dims) <= settings.max_volume_nodes:
                break
            spacing *= 1.02 * (np.prod(dims) / settings.max_volume_nodes) ** (1.0 / 3.0)
        n_nodes = int(np.prod(dims))
        vol = cls(lo, hi, dims, np.zeros((n_nodes, E * K, settings.volume_normal_side**2),
                                         np.float32),
                  np.ones(n_nodes, bool), np.ones(int(np.prod(np.maximum(dims - 1, 1))),
                                                  bool))
        nodes = vol.node_positions()
        vol.valid = ~_inside_solid(geometry, nodes)
        vol.clear = _clear_cells(geometry, vol)
        if len(light.patches) == 0 or E * K == 0:
            return vol
        idx = np.flatnonzero(vol.valid)
        vol.probes[idx] = sphere_gather(light, nodes[idx],
                                        octahedral_normals(settings.volume_normal_side),
                                        settings.volume_rays)
        return vol

    # ------------------------------------------------------------------ query
    def irradiance(self, geometry, p, n):
        """((EK, N) W/m^2 for cosine receivers at p (N, 3) facing unit n (N, 3),
        (N,) bool: receivers to hand back to the reference gather)."""
        side = int(round(math.sqrt(self.probes.shape[-1])))
        if len(p) <= _SCALAR_QUERY_MAX:
            few = self._irradiance_few(p, n, side)
            if few is not None:
                return few, np.zeros(len(p), bool)
            flat, w, sidx, sw, check = self._weights_scalar(p, n, side)
        else:
            flat, w, sidx, sw, check = self._weights(p, n, side)
        w *= self.valid[flat]
        fallback = np.zeros(len(p), bool)
        if check.any():  # outside the node box, or geometry near: outside / rays
            outside = ((p < self.lo - 1e-6) | (p > self.hi + 1e-6)).any(axis=1)
            fallback |= outside
            need = np.flatnonzero(check & ~outside)
            if len(need):
                ijk = np.stack(np.unravel_index(flat[need].ravel(), tuple(self.dims)), 1)
                start = np.repeat(p[need] + SURFACE_EPSILON_M * n[need], 8, axis=0)
                seen = ~geometry.occluded(start, self.lo + (ijk + 0.5) * self.step)
                w[need] *= seen.reshape(-1, 8)
        total = w.sum(axis=1)
        fallback |= total <= 1e-9
        w /= np.where(total > 0.0, total, 1.0)[:, None]
        vals = self.probes[flat[:, :, None], :, sidx[:, None, :]]  # (N, 8, 4, EK)
        return np.einsum("nc,ns,ncsk->kn", w, sw, vals), fallback

    def _weights(self, p, n, side):
        """Interpolation stencil: (N, 8) corner nodes, (N, 8) trilinear weights, (N, 4)
        normal samples, (N, 4) bilinear weights, (N,) bool: needs the slow checks
        (receiver outside the node box or in a cell that geometry may cross)."""
        dims, step = self.dims, self.step
        f = (p - self.lo) / step - 0.5  # node coordinates
        i0 = np.clip(np.floor(f).astype(np.int64), 0, np.maximum(dims - 2, 0))
        t = np.clip(f - i0, 0.0, 1.0)
        T = np.stack([1.0 - t, t], axis=-1)  # (N, 3, 2)
        w = (T[:, 0, :, None, None] * T[:, 1, None, :, None] * T[:, 2, None, None, :]
             ).reshape(-1, 8)
        flat = ((i0[:, 0] * dims[1] + i0[:, 1]) * dims[2] + i0[:, 2])[:, None] \
            + self._corner_offsets()[None]
        ncell = np.maximum(dims - 1, 1)
        cell = (i0[:, 0] * ncell[1] + i0[:, 1]) * ncell[2] + i0[:, 2]
        in_box = ((f >= 0.0) & (f <= dims - 1)).all(axis=1)
        sidx, sw = octahedral_weights(n, side)
        return flat, w, sidx, sw, ~(self.clear[cell] & in_box)

    def _irradiance_few(self, p, n, side):
        """irradiance() in scalar Python for a few receivers that all lie in clear cells
        inside the node box (the usual case: a drone's photodiodes in free space); None
        when any of them needs the visibility checks or the reference gather."""
        dims, step, lo, offs, ncell = self._scalar_grid
        if self._flags is None:
            self._flags = (self.valid.tobytes(), self.clear.tobytes())
        valid, clear = self._flags
        nodes, weights, samples, sample_weights = [], [], [], []
        for pi, ni in zip(p.tolist(), n.tolist()):
            i0, t = [], []
            for k in range(3):
                f = (pi[k] - lo[k]) / step[k] - 0.5
                if not 0.0 <= f <= dims[k] - 1:
                    return None
                i = min(max(math.floor(f), 0), max(dims[k] - 2, 0))
                i0.append(i)
                t.append(min(max(f - i, 0.0), 1.0))
            if not clear[(i0[0] * ncell[1] + i0[1]) * ncell[2] + i0[2]]:
                return None
            base = (i0[0] * dims[1] + i0[1]) * dims[2] + i0[2]
            corners = [base + o for o in offs]
            tx, ty, tz = t
            w = [a * b * c for a in (1.0 - tx, tx) for b in (1.0 - ty, ty)
                 for c in (1.0 - tz, tz)]
            w = [wc * valid[node] for wc, node in zip(w, corners)]
            total = sum(w)
            if total <= 1e-9:
                return None
            nodes.append(corners)
            weights.append([wc / total for wc in w])
            sidx, sw = octahedral_stencil(ni, side)
            samples.append(sidx)
            sample_weights.append(sw)
        nodes, samples = np.array(nodes), np.array(samples)
        vals = self.probes[nodes[:, :, None], :, samples[:, None, :]]  # (N, 8, 4, EK)
        return np.einsum("nc,ns,ncsk->kn", weights, sample_weights, vals)

    def _weights_scalar(self, p, n, side):
        """_weights with the math module, receiver by receiver: numpy's fixed cost per
        array operation (~5 us here) dominates for the handful of photodiodes a
        simulation step asks about."""
        dims, step, lo, offs, ncell = self._scalar_grid
        flat, w, sidx, sw, check = [], [], [], [], []
        for pi, ni in zip(p.tolist(), n.tolist()):
            i0, t, in_box = [], [], True
            for k in range(3):
                f = (pi[k] - lo[k]) / step[k] - 0.5
                in_box = in_box and 0.0 <= f <= dims[k] - 1
                i = min(max(math.floor(f), 0), max(dims[k] - 2, 0))
                i0.append(i)
                t.append(min(max(f - i, 0.0), 1.0))
            base = (i0[0] * dims[1] + i0[1]) * dims[2] + i0[2]
            flat.append([base + o for o in offs])
            wx, wy, wz = ((1.0 - t[k], t[k]) for k in range(3))
            w.append([a * b * c for a in wx for b in wy for c in wz])
            cell = (i0[0] * ncell[1] + i0[1]) * ncell[2] + i0[2]
            check.append(not (in_box and bool(self.clear[cell])))
            samples, sample_weights = octahedral_stencil(ni, side)
            sidx.append(samples)
            sw.append(sample_weights)
        return (np.array(flat), np.array(w), np.array(sidx), np.array(sw),
                np.array(check))

    def _corner_offsets(self) -> np.ndarray:
        """(8,) flat-index offsets of a cell's corner nodes (0 along single-node axes)."""
        d = self.dims
        a = np.minimum(_CORNERS, d - 1)
        return (a[:, 0] * d[1] + a[:, 1]) * d[2] + a[:, 2]


# Up to this many receivers a query computes its stencil with the math module.
_SCALAR_QUERY_MAX = IrradianceVolume.FEW_RECEIVERS

_CORNERS = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)])


def _inside_solid(geometry, points: np.ndarray) -> np.ndarray:
    """(M,) bool: at least two of three rays first hit the back of a face."""
    if len(geometry.mesh.faces) == 0 or len(points) == 0:
        return np.zeros(len(points), bool)
    votes = np.zeros(len(points), np.int64)
    normals = np.asarray(geometry.mesh.face_normals, float)
    for d in _INSIDE_TEST_DIRS:
        d = d / np.linalg.norm(d)
        tri, _ = geometry.first_hit(points, np.tile(d, (len(points), 1)))
        hit = tri >= 0
        votes += hit & ((normals[np.where(hit, tri, 0)] @ d) > 0.0)
    return votes >= 2


def _clear_cells(geometry, vol: IrradianceVolume) -> np.ndarray:
    """(cells,) bool: no scene triangle's bounding box meets the box of the cell's 8
    nodes (then no segment inside it can be blocked). Conservative."""
    step = vol.step
    ncell = np.maximum(vol.dims - 1, 1)
    clear = np.ones(tuple(ncell), bool)
    tri = np.asarray(geometry.mesh.triangles, float).reshape(-1, 3, 3)
    if len(tri) == 0:
        return clear.ravel()
    x0 = vol.lo + 0.5 * step  # first node
    tmin, tmax = tri.min(axis=1), tri.max(axis=1)
    a = np.clip(np.ceil((tmin - x0) / step - 1e-9).astype(np.int64) - 1, 0, ncell - 1)
    b = np.floor((tmax - x0) / step + 1e-9).astype(np.int64)
    meets = np.all((b >= 0) & (a <= ncell - 1), axis=1)
    b = np.clip(b, 0, ncell - 1)
    for i in np.flatnonzero(meets):
        clear[a[i, 0]:b[i, 0] + 1, a[i, 1]:b[i, 1] + 1, a[i, 2]:b[i, 2] + 1] = False
    return clear.ravel()
