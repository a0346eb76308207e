"""A cluster tree over the patches and its second-order far field: what the irradiance
volume's node gathers use for distant patches (step 2 of
:mod:`aira_drake.light.reflections.volume`).

The tree splits the patches in halves along their widest extent in position and
(scaled) normal; a cut of it accepts a node as one far element when its radius is small
against its distance; a far element carries a multipole expansion of what its members
radiate.

Frames: world W, z up; lengths m.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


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
