"""Fast path of the diffuse reflections: a precomputed irradiance volume (Greger et al.
1998, "The Irradiance Volume") with an octahedral map of receiver normals.

The landing simulation asks for the reflected irradiance of a few photodiodes at
50 Hz; gathering from thousands of patches per query (the reference,
model.ReflectionModel.reflected_irradiance_reference) costs milliseconds. So,
once per scene (cached with the model):

1. Nodes: a regular grid over the optical mesh's bounding box, node spacing at most
   ``volume_spacing_m``, nodes at cell centres (half a spacing off the room's faces).
   Nodes inside a solid (a box, a mesh obstacle) are marked invalid.
2. At every node, per emitter and bounce, the irradiance of an ideal cosine receiver
   is stored for volume_normal_side^2 normals on an octahedral grid (:mod:`.octahedral`;
   +-x, +-y, +-z among them), gathered from
   - far clusters of patches (a cut of the cluster tree of :mod:`.clusters`, cluster
     radius <= volume_theta x distance): a point in the direction of the cluster's
     centre (of its exitance-weighted centroid where that differs), carrying the
     cluster's irradiance at normal incidence from a second-order multipole expansion
     (:func:`.clusters.far_field_basis`);
   - near patches, split into pieces of angular radius <= volume_sub_theta, each
     carrying (B / pi) x its exact solid angle (Van Oosterom and Strackee 1983);
   with one Embree visibility ray from the node per cluster or patch; a cluster whose
   children's and grandchildren's rays disagree with its own (it straddles a shadow
   edge) is replaced by its children, recursively.
3. A query at p with normal n interpolates trilinearly between the 8 surrounding
   nodes (invalid nodes, and nodes the receiver cannot see, get weight 0) and
   bilinearly between the 4 surrounding normals of the octahedral grid.

Errors (measured in tests/core/test_reflections.py and the commit report): the normal
interpolation (the clamped cosine has a kink at the horizon, so a bright point near a
receiver's horizon is the worst case), the trilinear interpolation (largest over small
bright spots, e.g. the floor under the bulb, where the direct light dominates), and
the cut (second order). Other angular responses or a FOV below 90 deg are not
represented: those queries, receivers outside the grid and receivers that see no
valid node are handed back to the reference gather.
"""


from __future__ import annotations

import dataclasses
import math

import numpy as np

from aira_drake.light.reflections.clusters import (ClusterTree, cluster_centroids,
                                                   cluster_coefficients, far_field_basis,
                                                   tree_cut)
from aira_drake.light.reflections.kernels import triangle_solid_angle
from aira_drake.light.reflections.octahedral import (octahedral_normals, octahedral_stencil,
                                                     octahedral_weights)
from aira_drake.light.reflections.patches import subdivide_triangles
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
    def build(cls, geometry, patches, exitance: np.ndarray, settings,
              batch_nodes: int = 32) -> "IrradianceVolume":
        """Nodes, validity and probe values for exitances (E, K, P) W/m^2."""
        E, K, P = exitance.shape
        v = patches.vertices.reshape(-1, 3)
        lo, hi = (v.min(axis=0), v.max(axis=0)) if len(v) else (np.zeros(3), np.zeros(3))
        dims = np.maximum(1, np.ceil((hi - lo) / settings.volume_spacing_m - 1e-9)
                          ).astype(np.int64)
        n_nodes = int(np.prod(dims))
        vol = cls(lo, hi, dims, np.zeros((n_nodes, E * K, settings.volume_normal_side**2),
                                         np.float32),
                  np.ones(n_nodes, bool), np.ones(int(np.prod(np.maximum(dims - 1, 1))),
                                                  bool))
        nodes = vol.node_positions()
        vol.valid = ~_inside_solid(geometry, nodes)
        vol.clear = _clear_cells(geometry, vol)
        if P == 0 or E * K == 0:
            return vol
        flat = exitance.reshape(E * K, P)
        tree = ClusterTree.build(patches)
        coef = cluster_coefficients(tree, patches, flat)  # (T, EK, 33)
        cent = cluster_centroids(tree, patches, flat)  # (T, EK, 3)
        normals = octahedral_normals(settings.volume_normal_side)
        for s in range(0, n_nodes, batch_nodes):
            idx = np.arange(s, min(n_nodes, s + batch_nodes))
            idx = idx[vol.valid[idx]]
            if len(idx):
                vol.probes[idx] = _node_probes(geometry, patches, tree, coef, cent, flat,
                                               nodes[idx], normals, settings)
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


# rad: a far cluster whose exitance-weighted centroid (per emitter-bounce) lies this far
# off its centre, as seen from the node, is placed at that centroid for that
# emitter-bounce; below it the shared centre direction is used (a tenth of the ~0.2 rad
# spacing of the probe normals).
_CENTROID_ANGLE_RAD = 0.02


def _node_probes(geometry, patches, tree, coef, cent, exitance, nodes, normals,
                 settings):
    """(M, EK, S) cosine-receiver irradiance at the nodes for the S sample normals."""
    EK = exitance.shape[0]
    M = len(nodes)
    out = np.zeros((M, EK, len(normals)))
    fp, fn, near_pt, ni = tree_cut(tree, nodes, settings.volume_theta,
                                   settings.volume_theta_patch)
    fp, fn, fvis = _coherent_far(geometry, patches, tree, nodes, fp, fn)
    fp, fn = fp[fvis], fn[fvis]
    if len(fp):  # far clusters: points carrying their integral of L d omega
        order = np.argsort(fp, kind="stable")
        fp, fn = fp[order], fn[order]
        r = nodes[fp] - tree.center[fn]  # (F, 3) cluster -> node
        d = np.sqrt((r * r).sum(-1))
        u = -r / d[:, None]  # node -> cluster centre
        P = np.einsum("fb,fkb->fk", far_field_basis(r, u), coef[fn])
        np.maximum(P, 0.0, out=P)  # (F, EK) irradiance at normal incidence
        lit = np.flatnonzero(P.max(axis=1) > 0.0)
        P, u, d, f_node, f_cl = P[lit], u[lit], d[lit], fp[lit], fn[lit]
        off = np.sqrt(((cent[f_cl] - tree.center[f_cl][:, None, :]) ** 2).sum(-1))
        hot = (off > _CENTROID_ANGLE_RAD * d[:, None]).any(axis=1)
        cold = np.flatnonzero(~hot)
        _accumulate(out, f_node[cold], P[cold], np.maximum(u[cold] @ normals.T, 0.0))
        hot = np.flatnonzero(hot)
        if len(hot):  # each emitter-bounce from its own exitance-weighted centroid
            uh = cent[f_cl[hot]] - nodes[f_node[hot]][:, None, :]  # (H, EK, 3)
            uh /= np.sqrt((uh * uh).sum(-1))[..., None]
            for k in range(EK):
                _accumulate(out[:, k:k + 1], f_node[hot], P[hot, k:k + 1],
                            np.maximum(uh[:, k] @ normals.T, 0.0))
    if len(near_pt):  # near patches, split adaptively to small angular size
        vis = ~geometry.occluded(nodes[near_pt], patches.centroid[ni])
        near_pt, ni = near_pt[vis], ni[vis]
        owner, u, omega = _near_pieces(patches.vertices[ni], nodes[near_pt],
                                       settings.volume_sub_theta)
        w = exitance[:, ni[owner]].T / math.pi * omega[:, None]  # (Q, EK) W/m^2
        order = np.argsort(near_pt[owner], kind="stable")
        _accumulate(out, near_pt[owner][order], w[order],
                    np.maximum(u[order] @ normals.T, 0.0))
    return out


def _coherent_far(geometry, patches, tree, nodes, fp, fn):
    """Visibility of far clusters, one ray each to the member patch nearest the
    centre; a cluster where the rays to its children's and grandchildren's
    representatives disagree with its own straddles a shadow edge (floor on both sides
    of a wall, a wall seen through a door) and is replaced by its children,
    recursively. Returns (point, node, visible) of the final elements."""
    out_p, out_n, out_v = [], [], []
    rep_pt = patches.centroid[tree.rep]
    left, right = tree.left, tree.right
    while len(fp):
        own = ~geometry.occluded(nodes[fp], rep_pt[fn])
        coherent = np.ones(len(fp), bool)
        inner = np.flatnonzero(left[fn] >= 0)
        if len(inner):
            x, k = nodes[fp[inner]], fn[inner]
            probes = [left[k], right[k]]
            for child in (left[k], right[k]):  # grandchildren (the child itself at a leaf)
                probes += [np.where(left[child] >= 0, left[child], child),
                           np.where(right[child] >= 0, right[child], child)]
            targets = np.concatenate([rep_pt[c] for c in probes])
            seen = ~geometry.occluded(np.tile(x, (len(probes), 1)), targets)
            same = (seen.reshape(len(probes), -1) == own[inner][None]).all(axis=0)
            coherent[inner] = same
        out_p.append(fp[coherent])
        out_n.append(fn[coherent])
        out_v.append(own[coherent])
        split = ~coherent
        fp = np.concatenate([fp[split], fp[split]])
        fn = np.concatenate([left[fn[split]], right[fn[split]]])
    if not out_p:
        return fp, fn, np.zeros(0, bool)
    return np.concatenate(out_p), np.concatenate(out_n), np.concatenate(out_v)


def _accumulate(out, node, weight, cosines):
    """out[m] += weight[rows of m].T @ cosines[rows of m] for each node m; node (R,)
    sorted, weight (R, EK), cosines (R, S)."""
    if len(node) == 0:
        return
    starts = np.flatnonzero(np.r_[True, node[1:] != node[:-1]])
    ends = np.r_[starts[1:], len(node)]
    for a, b in zip(starts, ends):
        out[node[a]] += weight[a:b].T @ cosines[a:b]


# Depth cap of the near-patch refinement: 4^8 pieces at most per patch (a node 1 mm
# off a 1 m patch); nodes sit at least half a grid spacing off the room's faces.
_MAX_NEAR_DEPTH = 8


def _near_pieces(triangles: np.ndarray, x: np.ndarray, sub_theta: float):
    """Pieces of the triangles (front sides as seen from x[m]), halved recursively where
    a piece's radius exceeds sub_theta x its distance from x[m].

    Returns (owner (Q,) triangle index, (Q, 3) unit direction to the piece's centroid,
    (Q,) sr exact solid angle of the piece).
    """
    owners, dirs, omegas = [], [], []
    tri, owner = np.asarray(triangles, float), np.arange(len(triangles))
    for depth in range(_MAX_NEAR_DEPTH + 1):
        R = tri - x[owner][:, None, :]
        c = R.mean(axis=1)
        dist = np.sqrt((c * c).sum(-1))
        rad = np.sqrt(((R - c[:, None, :]) ** 2).sum(-1)).max(axis=1)
        done = (rad <= sub_theta * dist) | (depth == _MAX_NEAR_DEPTH)
        if done.any():
            Rd = R[done]
            nt = np.cross(Rd[:, 1] - Rd[:, 0], Rd[:, 2] - Rd[:, 0])
            omegas.append(np.where((nt * Rd[:, 0]).sum(-1) < 0.0,
                                   triangle_solid_angle(Rd), 0.0))
            dirs.append(c[done] / np.maximum(dist[done], 1e-300)[:, None])
            owners.append(owner[done])
        if done.all():
            break
        tri, parent = subdivide_triangles(tri[~done], 2)
        owner = owner[~done][parent]
    return np.concatenate(owners), np.concatenate(dirs), np.concatenate(omegas)
