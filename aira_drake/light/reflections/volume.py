"""Fast path of the diffuse reflections: a precomputed irradiance volume (Greger et al.
1998, "The Irradiance Volume") with an octahedral map of receiver normals.

The landing simulation asks for the reflected irradiance of a few photodiodes at
50 Hz; gathering from thousands of patches per query (the reference,
reflections.ReflectionModel.reflected_irradiance_reference) costs milliseconds. So,
once per scene (cached with the model):

1. Nodes: a regular grid over the optical mesh's bounding box, node spacing at most
   ``volume_spacing_m``, nodes at cell centres (half a spacing off the room's faces).
   Nodes inside a solid (a box, a mesh obstacle) are marked invalid.
2. At every node, per emitter and bounce, the irradiance of an ideal cosine receiver
   is stored for volume_normal_side^2 normals on an octahedral grid (+-x, +-y, +-z
   among them), gathered from
   - far clusters of patches (a cut of a cluster tree, cluster radius <= volume_theta x
     distance): a point in the direction of the cluster's centre (of its exitance-
     weighted centroid where that differs), carrying the cluster's irradiance at normal
     incidence from a second-order multipole expansion (:func:`far_field_basis`);
   - near patches, split into pieces of angular radius <= volume_sub_theta, each
     carrying (B / pi) x its exact solid angle (Van Oosterom and Strackee 1983);
   with one Embree visibility ray from the node per cluster or patch; a cluster whose
   children's and grandchildren's rays disagree with its own (it straddles a shadow
   edge) is replaced by its children, recursively.
3. A query at p with normal n interpolates trilinearly between the 8 surrounding
   nodes (invalid nodes, and nodes the receiver cannot see, get weight 0) and
   bilinearly between the 4 surrounding normals of the octahedral grid.

Errors (measured in tests/test_reflections.py and the commit report): the normal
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

from aira_drake.scene.geometry import SURFACE_EPSILON_M

# m per unit of normal difference in the clustering distance: two patches 90 deg apart
# (normals sqrt(2) apart) are as far apart as two patches ~14 m apart on one face, so
# differently oriented faces share only clusters larger than any the cuts accept near
# them (the far field below is exact only for members that face the receiver).
NORMAL_SCALE_M = 10.0


@dataclasses.dataclass
class ClusterTree:
    """Binary tree over the patches; node k holds patches perm[start[k]:end[k]]."""

    perm: np.ndarray  # (P,) patch indices in tree order
    start: np.ndarray  # (T,) first position in perm
    end: np.ndarray  # (T,) one past the last position
    left: np.ndarray  # (T,) child node or -1 for a leaf
    right: np.ndarray  # (T,) child node or -1
    center: np.ndarray  # (T, 3) m, area-weighted centroid
    radius: np.ndarray  # (T,) m, centre to the farthest member vertex
    rep: np.ndarray  # (T,) member patch nearest the centre: the visibility target

    @classmethod
    def build(cls, patches) -> "ClusterTree":
        P = len(patches)
        feats = np.hstack([patches.centroid, NORMAL_SCALE_M * patches.normal])
        perm = np.arange(P)
        start, end, left, right = [0], [P], [-1], [-1]
        stack = [0] if P > 1 else []
        while stack:
            k = stack.pop()
            s, e = start[k], end[k]
            sub = perm[s:e]
            f = feats[sub]
            axis = int(np.argmax(f.max(axis=0) - f.min(axis=0)))
            perm[s:e] = sub[np.argsort(f[:, axis], kind="stable")]
            mid = s + (e - s) // 2
            for a, b, side in ((s, mid, left), (mid, e, right)):
                side[k] = len(start)
                start.append(a)
                end.append(b)
                left.append(-1)
                right.append(-1)
                if b - a > 1:
                    stack.append(side[k])
        start, end = np.array(start), np.array(end)
        A = patches.area[perm]
        cs_a = np.concatenate([[0.0], np.cumsum(A)])
        cs_ac = np.vstack([np.zeros(3), np.cumsum(A[:, None] * patches.centroid[perm], 0)])
        center = (cs_ac[end] - cs_ac[start]) / (cs_a[end] - cs_a[start])[:, None]
        radius = np.zeros(len(start))
        rep = np.zeros(len(start), np.int64)
        for k in range(len(start)):
            members = perm[start[k]:end[k]]
            v = patches.vertices[members] - center[k]
            radius[k] = math.sqrt(float((v * v).sum(-1).max()))
            c = patches.centroid[members] - center[k]
            rep[k] = members[int(np.argmin((c * c).sum(-1)))]
        return cls(perm, start, end, np.array(left), np.array(right), center, radius, rep)


def tree_cut(tree: ClusterTree, points_W: np.ndarray, theta: float,
             theta_patch: float):
    """Cut the cluster tree for each point: a node is accepted as one far element when
    radius <= theta * distance (theta_patch for single patches); the leaves that
    fail are near patches.

    Returns (far_point, far_node, near_point, near_patch) index arrays, each sorted by
    point.
    """
    is_leaf = tree.left < 0
    th = np.where(is_leaf, theta_patch, theta)
    leaf_patch = tree.perm[np.minimum(tree.start, len(tree.perm) - 1)]
    pt = np.arange(len(points_W))
    node = np.zeros(len(pt), np.int64)
    far_p, far_n, near_p, near_i = [], [], [], []
    while len(pt):
        diff = points_W[pt] - tree.center[node]
        d = np.sqrt((diff * diff).sum(-1))
        accept = tree.radius[node] <= th[node] * d
        far_p.append(pt[accept])
        far_n.append(node[accept])
        leaf = ~accept & is_leaf[node]
        near_p.append(pt[leaf])
        near_i.append(leaf_patch[node[leaf]])
        open_ = ~accept & ~is_leaf[node]
        pt = np.concatenate([pt[open_], pt[open_]])
        node = np.concatenate([tree.left[node[open_]], tree.right[node[open_]]])
    out = []
    for p_list, x_list in ((far_p, far_n), (near_p, near_i)):
        p_all, x_all = np.concatenate(p_list), np.concatenate(x_list)
        order = np.argsort(p_all, kind="stable")
        out += [p_all[order], x_all[order]]
    return tuple(out)


# Second-order far field of a cluster (module docstring). With r = x - c (c the
# cluster's geometric centre, x the receiver), n the receiver normal, delta_i = y_i - c
# and w_i = B_i A_i, the cosine receiver gets sum_i w_i g(r - delta_i; n_i),
# g(r; nu) = (nu . r) Q(r), Q(r) = (-n . r) / (pi |r|^4). Expanded to second order in
# delta:
#   E = Q (N . r) - r^T T grad Q - Q tr T + U . grad Q + 1/2 sum_a r_a (H_Q : M3_a),
#   N = sum w n_i, T = sum w n_i delta_i^T, U = sum w (n_i . delta_i) delta_i,
#   M3_a = sum w n_ia (delta_i delta_i^T + Cov_i),
# Cov_i the patch's own area covariance (1/12) sum_k e_k e_k^T (e_k: vertex minus
# centroid). The coefficients (N, T, U, M3) are linear in the exitance: 33 numbers per
# cluster and emitter-bounce, contracted with 33 basis values per receiver-cluster pair.
N_COEFFS = 33
_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))  # order of the 6 entries of M3_a


def _patch_covariance(patches) -> np.ndarray:
    """(P, 3, 3) m^2, area covariance of each triangle about its centroid."""
    e = patches.vertices - patches.centroid[:, None, :]
    return np.einsum("pki,pkj->pij", e, e) / 12.0


def cluster_coefficients(tree: ClusterTree, patches, exitance: np.ndarray) -> np.ndarray:
    """(T, EK, 33) far-field coefficients of every node for exitances (EK, P).

    Raw moments about the origin are summed over each node's contiguous range of the
    tree order (prefix sums), then moved to the node's centre."""
    EK, P = exitance.shape
    perm = tree.perm
    w = (exitance * patches.area[None, :])[:, perm]  # (EK, P) W
    y = patches.centroid[perm]
    nv = patches.normal[perm]
    cov = _patch_covariance(patches)[perm]
    ny = nv[:, :, None] * y[:, None, :]  # (P, 3, 3): n_a y_b
    nyy = nv[:, :, None, None] * (y[:, None, :, None] * y[:, None, None, :] + cov[:, None])
    sy = (nv * y).sum(-1)[:, None] * y  # (P, 3): (n . y) y
    raw = np.concatenate([nv, ny.reshape(P, 9), sy, nyy.reshape(P, 27)], axis=1)  # (P,42)
    cs = np.concatenate([np.zeros((EK, 1, raw.shape[1])),
                         np.cumsum(w[:, :, None] * raw[None], axis=1)], axis=1)
    node = cs[:, tree.end] - cs[:, tree.start]  # (EK, T, 42)
    node = np.moveaxis(node, 0, 1)  # (T, EK, 42)
    c = tree.center[:, None, :]  # (T, 1, 3)
    RN = node[..., 0:3]
    RNY = node[..., 3:12].reshape(*node.shape[:2], 3, 3)
    RSY = node[..., 12:15]
    RNYY = node[..., 15:42].reshape(*node.shape[:2], 3, 3, 3)
    T = RNY - RN[..., :, None] * c[..., None, :]
    tr = np.trace(RNY, axis1=-2, axis2=-1)[..., None]
    U = (RSY - c * tr - np.einsum("tkab,tka->tkb", RNY, np.broadcast_to(c, RN.shape))
         + c * (RN * c).sum(-1, keepdims=True))
    cc = c[..., :, None] * c[..., None, :]  # (T, 1, 3, 3)
    M3 = (RNYY - RNY[..., :, :, None] * c[..., None, None, :]
          - c[..., None, :, None] * RNY[..., :, None, :] + RN[..., :, None, None] * cc[:, :, None])
    m3 = np.stack([M3[..., b, cidx] for b, cidx in _SYM], axis=-1)  # (T, EK, 3, 6)
    return np.concatenate([RN, T.reshape(*T.shape[:2], 9), U,
                           m3.reshape(*m3.shape[:2], 18)], axis=-1)


def far_field_basis(r: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(M, 33) basis values for cluster-to-receiver vectors r (M, 3), normals n (M, 3)."""
    rho2 = (r * r).sum(-1)
    s = -(n * r).sum(-1)
    i2 = 1.0 / rho2
    i4 = i2 * i2
    Q = s * i4 / math.pi
    gQ = (-n * i4[:, None] - 4.0 * (s * i4 * i2)[:, None] * r) / math.pi  # (M, 3)
    out = np.empty((len(r), N_COEFFS))
    out[:, 0:3] = Q[:, None] * r
    phi_t = -r[:, :, None] * gQ[:, None, :]  # (M, 3, 3)
    phi_t[:, [0, 1, 2], [0, 1, 2]] -= Q[:, None]
    out[:, 3:12] = phi_t.reshape(-1, 9)
    out[:, 12:15] = gQ
    a6 = 4.0 * i4 * i2 / math.pi  # 4 / (pi rho^6)
    b6 = 24.0 * s * i4 * i4 / math.pi  # 24 s / (pi rho^8)
    col = 15
    H = []
    for b, c in _SYM:
        h = a6 * (n[:, b] * r[:, c] + r[:, b] * n[:, c]) + b6 * r[:, b] * r[:, c]
        if b == c:
            h = h - a6 * s
        H.append(h if b == c else 2.0 * h)
    H = 0.5 * np.stack(H, axis=1)  # (M, 6): 1/2 H_bc, off-diagonals counted twice
    out[:, col:] = (r[:, :, None] * H[:, None, :]).reshape(-1, 18)
    return out




def cluster_centroids(tree: ClusterTree, patches, exitance: np.ndarray) -> np.ndarray:
    """(T, EK, 3) m, exitance-weighted centroid of every node (its geometric centre
    where nothing is lit), for exitances (EK, P)."""
    w = (exitance * patches.area[None, :])[:, tree.perm]
    cs_w = np.concatenate([np.zeros((len(w), 1)), np.cumsum(w, axis=1)], axis=1)
    cs_y = np.concatenate([np.zeros((len(w), 1, 3)), np.cumsum(
        w[:, :, None] * patches.centroid[tree.perm][None], axis=1)], axis=1)
    W = (cs_w[:, tree.end] - cs_w[:, tree.start]).T  # (T, EK)
    Y = np.moveaxis(cs_y[:, tree.end] - cs_y[:, tree.start], 0, 1)  # (T, EK, 3)
    lit = W > 0.0
    return np.where(lit[..., None], Y / np.where(lit, W, 1.0)[..., None],
                    tree.center[:, None, :])


# ----------------------------------------------------------------------------------
# Octahedral map of receiver normals (Engelhardt and Dachsbacher 2008).
# ----------------------------------------------------------------------------------

def octahedral_encode(n: np.ndarray) -> np.ndarray:
    """(..., 2) in [-1, 1]^2 for unit vectors n (..., 3): +z at the centre, -z at the
    corners, the lower hemisphere folded over the square's diagonals."""
    n = np.asarray(n, float)
    p = n / np.abs(n).sum(-1, keepdims=True)
    xy = p[..., :2]
    folded = (1.0 - np.abs(xy[..., ::-1])) * np.where(xy >= 0.0, 1.0, -1.0)
    return np.where(p[..., 2:3] >= 0.0, xy, folded)


def octahedral_decode(uv: np.ndarray) -> np.ndarray:
    """(..., 3) unit vectors for points uv (..., 2) of the octahedral square."""
    uv = np.asarray(uv, float)
    u, v = uv[..., 0], uv[..., 1]
    z = 1.0 - np.abs(u) - np.abs(v)
    x = np.where(z >= 0.0, u, (1.0 - np.abs(v)) * np.where(u >= 0.0, 1.0, -1.0))
    y = np.where(z >= 0.0, v, (1.0 - np.abs(u)) * np.where(v >= 0.0, 1.0, -1.0))
    d = np.stack([x, y, z], axis=-1)
    return d / np.sqrt((d * d).sum(-1, keepdims=True))


def octahedral_normals(side: int) -> np.ndarray:
    """(side^2, 3) the sample normals, row-major over (u, v) in linspace(-1, 1, side)."""
    g = np.linspace(-1.0, 1.0, side)
    U, V = np.meshgrid(g, g, indexing="ij")
    return octahedral_decode(np.stack([U.ravel(), V.ravel()], axis=1))


def octahedral_weights(n: np.ndarray, side: int):
    """((N, 4) sample indices, (N, 4) bilinear weights) of unit normals n (N, 3)."""
    g = (octahedral_encode(n) + 1.0) * (0.5 * (side - 1))
    j0 = np.clip(g.astype(np.int64), 0, side - 2)  # g >= 0: truncation is floor
    f = np.clip(g - j0, 0.0, 1.0)
    idx = (j0[:, 0] * side + j0[:, 1])[:, None] + np.array([0, 1, side, side + 1])
    wu = np.stack([1.0 - f[:, 0], f[:, 0]], axis=1)
    wv = np.stack([1.0 - f[:, 1], f[:, 1]], axis=1)
    return idx, (wu[:, :, None] * wv[:, None, :]).reshape(-1, 4)


def triangle_solid_angle(R: np.ndarray) -> np.ndarray:
    """(M,) sr, solid angle of triangles with vertex vectors R (M, 3, 3) from the
    viewpoint (Van Oosterom and Strackee 1983), any orientation."""
    a, b, c = R[:, 0], R[:, 1], R[:, 2]
    la, lb, lc = (np.sqrt((v * v).sum(-1)) for v in (a, b, c))
    num = np.abs((a * np.cross(b, c)).sum(-1))
    den = (la * lb * lc + (a * b).sum(-1) * lc + (a * c).sum(-1) * lb
           + (b * c).sum(-1) * la)
    return 2.0 * np.arctan2(num, den)


# ----------------------------------------------------------------------------------
# The volume.
# ----------------------------------------------------------------------------------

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
            sidx, sw = _octahedral_stencil(ni, side)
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
            samples, sample_weights = _octahedral_stencil(ni, side)
            sidx.append(samples)
            sw.append(sample_weights)
        return (np.array(flat), np.array(w), np.array(sidx), np.array(sw),
                np.array(check))

    def _corner_offsets(self) -> np.ndarray:
        """(8,) flat-index offsets of a cell's corner nodes (0 along single-node axes)."""
        d = self.dims
        a = np.minimum(_CORNERS, d - 1)
        return (a[:, 0] * d[1] + a[:, 1]) * d[2] + a[:, 2]


def _octahedral_stencil(normal, side: int) -> tuple[list, list]:
    """octahedral_weights for one unit normal (a Python sequence), with the math module:
    the 4 sample indices on the side x side map and their bilinear weights."""
    s_ = abs(normal[0]) + abs(normal[1]) + abs(normal[2])
    x, y, z = normal[0] / s_, normal[1] / s_, normal[2] / s_
    if z < 0.0:
        x, y = ((1.0 - abs(y)) * (1.0 if x >= 0.0 else -1.0),
                (1.0 - abs(x)) * (1.0 if y >= 0.0 else -1.0))
    gu, gv = (x + 1.0) * 0.5 * (side - 1), (y + 1.0) * 0.5 * (side - 1)
    ju, jv = min(max(int(gu), 0), side - 2), min(max(int(gv), 0), side - 2)
    fu, fv = min(max(gu - ju, 0.0), 1.0), min(max(gv - jv, 0.0), 1.0)
    b0 = ju * side + jv
    return ([b0, b0 + 1, b0 + side, b0 + side + 1],
            [(1 - fu) * (1 - fv), (1 - fu) * fv, fu * (1 - fv), fu * fv])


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
    from aira_drake.light.reflections.model import subdivide_triangles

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
