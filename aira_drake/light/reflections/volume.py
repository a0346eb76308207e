"""Fast path of the diffuse reflections: a precomputed irradiance volume (Greger et al.
1998, "The Irradiance Volume") with an octahedral map of receiver normals.

The landing simulation asks for the reflected irradiance of a few photodiodes at
50 Hz; gathering from thousands of patches per query (the reference,
model.ReflectionModel.reflected_irradiance_reference) costs milliseconds. So,
once per scene (cached with the model):

1. Nodes: a regular grid over the optical mesh's bounding box, node spacing at most
   ``volume_spacing_m``, the outer nodes ``volume_margin_m`` inside the box's faces.
   Nodes inside a solid (a box, a mesh obstacle) are marked invalid.
2. At every valid node, per emitter and bounce, the irradiance of an ideal cosine
   receiver is stored for volume_normal_side^2 normals on an octahedral grid
   (:mod:`.octahedral`; +-x, +-y, +-z among them), from one ray gather
   (:func:`.gather.sphere_gather`, volume_rays rays over the sphere): each ray reads
   the radiance where it lands, so the nodes see exactly what a receiver there would.
3. Refinement: every cell (the box between 8 neighbouring nodes) is also gathered at
   its centre; where trilinear interpolation of its corners misses that value by more
   than ``volume_refine_tolerance`` (relative, for any normal whose irradiance is at
   least a tenth of the brightest there) the cell gets a brick of 3 x 3 x 3 nodes at
   half the spacing. That is where the field bends: close to a wall a receiver faces,
   where light arriving through a door at a grazing angle falls off steeply as the
   wall hides it, and along the edges of the light through a door.
4. A query at p with normal n interpolates trilinearly between the 8 surrounding
   nodes of its cell, or of its brick's sub-cell (invalid nodes, and nodes the
   receiver cannot see, get weight 0), and bilinearly between the 4 surrounding
   normals of the octahedral grid.

Errors against the reference gather are measured by scripts/fast_path_error.py
(random receivers in free space, docs/light.md): the interpolation, then the normal
interpolation (the clamped cosine has a kink at the horizon) and the nodes'
quadrature. Other angular responses or a FOV below 90 deg are not represented: those
queries, receivers outside the grid and receivers that see no valid node are handed
back to the reference gather.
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
    """Cosine-receiver irradiance at side^2 normals per node (module docstring).

    Rows of probes, valid and positions: the grid's nodes (flat index over dims), then
    27 per brick (brick b, local node (a, b, c) in {0, 1, 2}^3 at row
    n_grid + 27 b + 9 a + 3 b + c).
    """

    lo: np.ndarray  # (3,) m, grid box corner (the optical mesh's bounding box)
    hi: np.ndarray  # (3,) m, opposite corner
    dims: np.ndarray  # (3,) nodes per axis
    probes: np.ndarray  # (rows, EK, side^2) float32 W/m^2 at nominal power
    valid: np.ndarray  # (rows,) bool, node not inside a solid
    positions: np.ndarray  # (rows, 3) m
    clear: np.ndarray  # (cells,) bool, no scene triangle's box meets the node cell
    cell_brick: np.ndarray  # (cells,) int, the cell's brick or -1
    margin: np.ndarray  # () m, the outer nodes' distance from the box's faces

    _FIELDS = ("lo", "hi", "dims", "probes", "valid", "positions", "clear", "cell_brick",
               "margin")
    FEW_RECEIVERS = 8  # queries up to this size may use _irradiance_few

    def __post_init__(self):
        self._flags = None  # Python copies of valid, clear, cell_brick for scalar queries
        self._scalar_grid = ([int(d) for d in self.dims], [float(s) for s in self.step],
                             [float(v) for v in self.origin],
                             [int(o) for o in self._corner_offsets()],
                             [max(int(d) - 1, 1) for d in self.dims],
                             int(np.prod(self.dims)))

    @property
    def origin(self) -> np.ndarray:
        """(3,) m, the first node: margin inside lo (the box's centre on an axis with
        a single node)."""
        return np.where(self.dims > 1, self.lo + self.margin, 0.5 * (self.lo + self.hi))

    @property
    def step(self) -> np.ndarray:
        """(3,) m, node spacing per axis."""
        inner = self.hi - self.lo - 2.0 * self.margin
        return np.where(self.dims > 1, inner / np.maximum(self.dims - 1, 1), 1.0)

    @property
    def n_bricks(self) -> int:
        return int((self.cell_brick >= 0).sum())

    def node_positions(self) -> np.ndarray:
        """(n_grid, 3) m, the grid's nodes."""
        ijk = np.stack(np.unravel_index(np.arange(int(np.prod(self.dims))),
                                        tuple(self.dims)), axis=1)
        return self.origin + ijk * self.step

    def to_arrays(self) -> dict:
        return {k: getattr(self, k) for k in self._FIELDS}

    @classmethod
    def from_arrays(cls, a: dict) -> "IrradianceVolume":
        return cls(**{k: np.asarray(a[k]) for k in cls._FIELDS})

    # ------------------------------------------------------------------ build
    @classmethod
    def build(cls, geometry, light, settings) -> "IrradianceVolume":
        """Nodes, validity, probe values and bricks of a gather.SurfaceLight."""
        E, K = len(light.emitters), light.bounces
        S = settings.volume_normal_side**2
        v = light.patches.vertices.reshape(-1, 3)
        lo, hi = (v.min(axis=0), v.max(axis=0)) if len(v) else (np.zeros(3), np.zeros(3))
        spacing = settings.volume_spacing_m
        # Outer nodes volume_margin_m inside the box, where the room's walls are, so that
        # receivers that close are interpolated, not extrapolated.
        margin = min(settings.volume_margin_m, 0.25 * float((hi - lo).min()))
        inner = np.maximum(hi - lo - 2.0 * margin, 0.0)
        for _ in range(32):  # coarser where the box would need more than max nodes
            dims = np.where(inner > 0.0, np.ceil(inner / spacing - 1e-9) + 1, 1
                            ).astype(np.int64)
            if np.prod(dims) <= settings.max_volume_nodes:
                break
            spacing *= 1.02 * (np.prod(dims) / settings.max_volume_nodes) ** (1.0 / 3.0)
        n_nodes, n_cells = int(np.prod(dims)), int(np.prod(np.maximum(dims - 1, 1)))
        vol = cls(lo, hi, dims, np.zeros((n_nodes, E * K, S), np.float32),
                  np.ones(n_nodes, bool), np.zeros((n_nodes, 3)), np.ones(n_cells, bool),
                  np.full(n_cells, -1, np.int64), np.array(margin))
        nodes = vol.node_positions()
        vol.positions = nodes
        vol.valid = ~_inside_solid(geometry, nodes)
        vol.clear = _clear_cells(geometry, vol)
        if len(light.patches) == 0 or E * K == 0:
            return vol
        normals = octahedral_normals(settings.volume_normal_side)
        idx = np.flatnonzero(vol.valid)
        vol.probes[idx] = sphere_gather(light, nodes[idx], normals, settings.volume_rays)
        if (dims >= 2).all():
            vol._refine(geometry, light, normals, settings)
        vol.__post_init__()
        return vol

    def _refine(self, geometry, light, normals, settings) -> None:
        """Step 3 of the module docstring: bricks where the cells' centres disagree with
        trilinear interpolation of their corners."""
        ncell = self.dims - 1
        ijk = np.stack(np.unravel_index(np.arange(int(np.prod(ncell))), tuple(ncell)), 1)
        base = (ijk[:, 0] * self.dims[1] + ijk[:, 1]) * self.dims[2] + ijk[:, 2]
        corners = base[:, None] + self._corner_offsets()[None]  # (C, 8)
        w = self.valid[corners].astype(float)
        centre = self.origin + (ijk + 0.5) * self.step
        todo = np.flatnonzero((w.sum(axis=1) > 0.0) & ~_inside_solid(geometry, centre))
        if not len(todo):
            return
        exact = sphere_gather(light, centre[todo], normals, settings.volume_rays)
        total = self.probes.sum(axis=1, dtype=float)  # (rows, S), all emitters, bounces
        guess = (np.einsum("ck,cks->cs", w[todo], total[corners[todo]])
                 / w[todo].sum(axis=1)[:, None])
        seen = exact.sum(axis=1, dtype=float)
        floor = _REFINE_FLOOR * seen.max(axis=1, keepdims=True)
        miss = np.abs(guess - seen) / np.maximum(seen, np.maximum(floor, 1e-300))
        worst = miss.max(axis=1)
        refine = np.flatnonzero(worst > settings.volume_refine_tolerance)
        # the gather budget left after the grid and the centres: 18 new nodes per brick
        budget = settings.max_volume_gathers - int(self.valid.sum()) - len(todo)
        refine = refine[np.argsort(-worst[refine], kind="stable")][:max(budget // 18, 0)]
        refine.sort()
        cells, centre_probes = todo[refine], exact[refine]
        if not len(cells):
            return
        # Brick nodes: node coordinates i + {0, 0.5, 1} on each axis of the cell.
        local = np.stack(np.meshgrid(*[np.arange(3)] * 3, indexing="ij"), -1).reshape(-1, 3)
        pos = self.origin + (ijk[cells][:, None, :] + 0.5 * local[None]) * self.step
        is_corner = (local % 2 == 0).all(axis=1)  # the cell's own 8 nodes
        is_centre = (local == 1).all(axis=1)
        probes = np.zeros((len(cells), 27) + self.probes.shape[1:], np.float32)
        valid = np.zeros((len(cells), 27), bool)
        grid_row = (((ijk[cells][:, None, :] + local[None] // 2) * [
            self.dims[1] * self.dims[2], self.dims[2], 1]).sum(-1))
        probes[:, is_corner] = self.probes[grid_row[:, is_corner]]
        valid[:, is_corner] = self.valid[grid_row[:, is_corner]]
        probes[:, is_centre] = centre_probes[:, None]
        valid[:, is_centre] = True
        new = ~(is_corner | is_centre)
        new_pos = pos[:, new].reshape(-1, 3)
        new_valid = ~_inside_solid(geometry, new_pos)
        new_probes = np.zeros((len(new_pos),) + self.probes.shape[1:], np.float32)
        new_probes[new_valid] = sphere_gather(light, new_pos[new_valid], normals,
                                              settings.volume_rays)
        probes[:, new] = new_probes.reshape(len(cells), -1, *self.probes.shape[1:])
        valid[:, new] = new_valid.reshape(len(cells), -1)
        self.cell_brick[cells] = np.arange(len(cells))
        self.probes = np.concatenate([self.probes, probes.reshape(-1, *self.probes.shape[1:])])
        self.valid = np.concatenate([self.valid, valid.ravel()])
        self.positions = np.concatenate([self.positions, pos.reshape(-1, 3)])

    # ------------------------------------------------------------------ query
    def irradiance(self, geometry, p, n):
        """((EK, N) W/m^2 for cosine receivers at p (N, 3) facing unit n (N, 3),
        (N,) bool: receivers to hand back to the reference gather)."""
        side = int(round(math.sqrt(self.probes.shape[-1])))
        if len(p) <= _SCALAR_QUERY_MAX:
            few = self._irradiance_few(p, n, side)
            if few is not None:
                return few, np.zeros(len(p), bool)
        flat, w, check = self._stencil(p)
        sidx, sw = octahedral_weights(n, side)
        w *= self.valid[flat]
        fallback = np.zeros(len(p), bool)
        if check.any():  # outside the node box, or geometry near: outside / rays
            outside = ((p < self.lo - 1e-6) | (p > self.hi + 1e-6)).any(axis=1)
            fallback |= outside
            need = np.flatnonzero(check & ~outside)
            if len(need):
                start = np.repeat(p[need] + SURFACE_EPSILON_M * n[need], 8, axis=0)
                seen = ~geometry.occluded(start, self.positions[flat[need].ravel()])
                w[need] *= seen.reshape(-1, 8)
        total = w.sum(axis=1)
        fallback |= total <= 1e-9
        w /= np.where(total > 0.0, total, 1.0)[:, None]
        vals = self.probes[flat[:, :, None], :, sidx[:, None, :]]  # (N, 8, 4, EK)
        return np.einsum("nc,ns,ncsk->kn", w, sw, vals), fallback

    def _stencil(self, p):
        """(N, 8) rows of the interpolating nodes, (N, 8) trilinear weights, (N,) bool:
        needs the slow checks (receiver outside the node box or in a cell that
        geometry may cross)."""
        dims, step = self.dims, self.step
        f = (p - self.origin) / step  # node coordinates
        i0 = np.clip(np.floor(f).astype(np.int64), 0, np.maximum(dims - 2, 0))
        t = np.clip(f - i0, 0.0, 1.0)
        flat = ((i0[:, 0] * dims[1] + i0[:, 1]) * dims[2] + i0[:, 2])[:, None] \
            + self._corner_offsets()[None]
        ncell = np.maximum(dims - 1, 1)
        cell = (i0[:, 0] * ncell[1] + i0[:, 1]) * ncell[2] + i0[:, 2]
        brick = self.cell_brick[cell]
        fine = np.flatnonzero(brick >= 0)
        if len(fine):  # the sub-cell of the brick, at half the spacing
            tf = 2.0 * t[fine]
            j0 = np.minimum(np.floor(tf).astype(np.int64), 1)
            t[fine] = tf - j0
            corner = j0[:, None, :] + _CORNERS[None]  # (F, 8, 3) local nodes
            flat[fine] = (int(np.prod(dims)) + 27 * brick[fine][:, None]
                          + (corner * [9, 3, 1]).sum(-1))
        T = np.stack([1.0 - t, t], axis=-1)  # (N, 3, 2)
        w = (T[:, 0, :, None, None] * T[:, 1, None, :, None] * T[:, 2, None, None, :]
             ).reshape(-1, 8)
        in_box = ((f >= 0.0) & (f <= dims - 1)).all(axis=1)
        return flat, w, ~(self.clear[cell] & in_box)

    def _irradiance_few(self, p, n, side):
        """irradiance() in scalar Python for a few receivers that all lie in clear cells
        inside the node box (the usual case: a drone's photodiodes in free space); None
        when any of them needs the visibility checks or the reference gather. Numpy's
        fixed cost per array operation (~5 us) would dominate here."""
        dims, step, lo, offs, ncell, n_grid = self._scalar_grid
        if self._flags is None:
            self._flags = (self.valid.tobytes(), self.clear.tobytes(),
                           self.cell_brick.tolist())
        valid, clear, cell_brick = self._flags
        nodes, weights, samples, sample_weights = [], [], [], []
        for pi, ni in zip(p.tolist(), n.tolist()):
            i0, t = [], []
            for k in range(3):
                f = (pi[k] - lo[k]) / step[k]
                if not 0.0 <= f <= dims[k] - 1:
                    return None
                i = min(max(math.floor(f), 0), max(dims[k] - 2, 0))
                i0.append(i)
                t.append(min(max(f - i, 0.0), 1.0))
            cell = (i0[0] * ncell[1] + i0[1]) * ncell[2] + i0[2]
            if not clear[cell]:
                return None
            brick = cell_brick[cell]
            if brick < 0:
                base = (i0[0] * dims[1] + i0[1]) * dims[2] + i0[2]
                corners = [base + o for o in offs]
            else:  # the brick's sub-cell at half the spacing
                j0 = [min(math.floor(2.0 * tk), 1) for tk in t]
                t = [2.0 * tk - jk for tk, jk in zip(t, j0)]
                base = n_grid + 27 * brick + 9 * j0[0] + 3 * j0[1] + j0[2]
                corners = [base + o for o in _BRICK_OFFSETS]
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

    def _corner_offsets(self) -> np.ndarray:
        """(8,) flat-index offsets of a cell's corner nodes (0 along single-node axes)."""
        d = self.dims
        a = np.minimum(_CORNERS, d - 1)
        return (a[:, 0] * d[1] + a[:, 1]) * d[2] + a[:, 2]


# Up to this many receivers a query computes its stencil with the math module.
_SCALAR_QUERY_MAX = IrradianceVolume.FEW_RECEIVERS

_CORNERS = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)])
_BRICK_OFFSETS = [9 * a + 3 * b + c for a, b, c in _CORNERS.tolist()]

# The refinement test counts, at a cell's centre, the normals whose irradiance is at
# least this fraction of the brightest normal's there: a photodiode facing a dark wall
# next to one facing the light reads a small value whose relative error matters less
# than the bright one's (its absolute error is the same).
_REFINE_FLOOR = 0.1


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
    x0 = vol.origin  # first node
    tmin, tmax = tri.min(axis=1), tri.max(axis=1)
    a = np.clip(np.ceil((tmin - x0) / step - 1e-9).astype(np.int64) - 1, 0, ncell - 1)
    b = np.floor((tmax - x0) / step + 1e-9).astype(np.int64)
    meets = np.all((b >= 0) & (a <= ncell - 1), axis=1)
    b = np.clip(b, 0, ncell - 1)
    for i in np.flatnonzero(meets):
        clear[a[i, 0]:b[i, 0] + 1, a[i, 1]:b[i, 1] + 1, a[i, 2]:b[i, 2] + 1] = False
    return clear.ravel()
