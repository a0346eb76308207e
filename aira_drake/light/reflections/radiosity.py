"""The bounce solve of the diffuse reflections (steps 2 to 4 of the method in
:mod:`aira_drake.light.reflections.model`): the direct light on the patches, the
patch-to-patch transfer matrix G with its visibility, and E^(k) = G (rho E^(k-1)).

Frames: world W, z up; lengths m, irradiance W/m^2.
"""

from __future__ import annotations

import math

import numpy as np

from aira_drake.light.direct import direct_irradiance
from aira_drake.light.reflections.kernels import point_to_triangle_form_factor
from aira_drake.light.reflections.patches import (SHADOW_TEST_BARYCENTRIC, Patches,
                                                  subdivision_template)
from aira_drake.light.reflections.settings import ReflectionSettings
from aira_drake.scene.geometry import SceneGeometry


# Receiving points per patch for near pairs in the transfer: the centroids of the
# 4^2 = 16 sub-triangles of a twice-halved patch.
_NEAR_RECEIVER_LEVEL = 2


def _near_receiver_points(patches: Patches, idx) -> np.ndarray:
    """(len(idx), 16, 3) centroids of the 16 sub-triangles of patches idx."""
    template = subdivision_template(2 ** _NEAR_RECEIVER_LEVEL).mean(axis=1)  # (16, 3)
    return np.einsum("qk,pkj->pqj", template, patches.vertices[idx])


def transfer_matrix(geometry: SceneGeometry, patches: Patches,
                    settings: ReflectionSettings, *, block_rows: int = 256) -> np.ndarray:
    """(P, P) float32 G with E_j = sum_i G[j, i] B_i (step 3 of the method, model.py).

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
    if len(geometry.faces) == 0:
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
    """(P,) W/m^2, patch mean of the emitter's direct irradiance: the midpoint rule on
    the patch's 16 congruent sub-triangles (the shadow refinement's test points, so a
    patch it left whole is lit or shadowed alike at all of them)."""
    if len(patches) == 0:
        return np.zeros(0)
    pts = patches.quadrature_points(SHADOW_TEST_BARYCENTRIC)  # (P, 16, 3)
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
