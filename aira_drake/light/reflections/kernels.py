"""Form-factor kernels of the diffuse reflections, plain numpy vectorised over pairs.

:func:`point_to_triangle_form_factor`: the exact form factor from a differential area
to a triangle (Lambert's contour formula, the triangle clipped to the receiver's
plane), for the near pairs of the transfer matrix (radiosity.py).

Frames: world W, z up; lengths m.
"""

from __future__ import annotations

import math

import numpy as np



def point_to_triangle_form_factor(points_W, normals_W, triangles_W) -> np.ndarray:
    """(M,) exact form factor from a differential area at points_W[m] (unit normal
    normals_W[m]) to the triangle triangles_W[m] (3, 3), i.e.

        F = integral_triangle cos(psi) cos(beta) / (pi d^2) dA,

    the irradiance an ideal cosine receiver gets from the triangle emitting unit
    exitance (radiance 1/pi) from its front side (the side its winding's normal faces).
    Lambert's contour integral (e.g. Howell's catalog, "differential element to
    polygon"): F = -(1/2pi) sum_edges gamma_k n . (R_k x R_k+1) / |R_k x R_k+1|, over
    the part of the triangle in front of the receiver's plane (clipped here); 0 when
    the point is not in front of the triangle.
    """
    x = np.asarray(points_W, float).reshape(-1, 3)
    n = np.asarray(normals_W, float).reshape(-1, 3)
    tri = np.asarray(triangles_W, float).reshape(-1, 3, 3)
    R = tri - x[:, None, :]  # (M, 3, 3) point -> vertices
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    tri_n = _cross(e1, e2)
    front = np.einsum("ij,ij->i", R[:, 0], tri_n) < 0.0  # point in front of the triangle
    h = np.einsum("mkj,mj->mk", R, n)  # vertex heights above the receiver plane
    above = front & (h >= 0.0).all(axis=1)
    F = np.zeros(len(x))
    if above.any():  # the common case: the whole triangle in front of the receiver
        F[above] = _contour_sum(R[above], n[above])
    straddle = np.flatnonzero(front & ~above & (h > 0.0).any(axis=1))
    if len(straddle):
        F[straddle] = _clipped_contour_sum(R[straddle], n[straddle], h[straddle])
    return np.maximum(F, 0.0)


def _cross(a, b):
    """a x b over the last axis (faster than np.cross on small arrays)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _contour_sum(poly, n):
    """-(1/2pi) sum_k gamma_k n.(u_k x u_k+1)/|u_k x u_k+1| over the closed polygon
    poly (M, V, 3) (vectors from the receiver); zero-length edges add nothing."""
    norm = np.sqrt((poly * poly).sum(-1))
    u = poly / np.maximum(norm, 1e-300)[..., None]
    v = np.roll(u, -1, axis=1)
    cr = _cross(u, v)
    s = np.sqrt((cr * cr).sum(-1))
    gamma = np.arctan2(s, (u * v).sum(-1))
    ok = s > 1e-15
    term = np.where(ok, gamma * (cr * n[:, None, :]).sum(-1) / np.where(ok, s, 1.0), 0.0)
    return -term.sum(axis=1) / (2.0 * math.pi)


def _clipped_contour_sum(R, n, h):
    """_contour_sum of the triangles R (M, 3, 3) clipped to h >= 0 (Sutherland-Hodgman
    against the receiver's plane: per edge its start vertex if inside and the crossing
    point if it crosses; at most 4 vertices survive, padded with the first)."""
    inside = h >= 0.0
    nxt = [1, 2, 0]
    crosses = inside != inside[:, nxt]
    t = h / np.where(crosses, h - h[:, nxt], 1.0)
    cut = R + t[..., None] * (R[:, nxt] - R)
    slots = np.stack([R[:, 0], cut[:, 0], R[:, 1], cut[:, 1], R[:, 2], cut[:, 2]], axis=1)
    valid = np.stack([inside[:, 0], crosses[:, 0], inside[:, 1], crosses[:, 1],
                      inside[:, 2], crosses[:, 2]], axis=1)
    order = np.argsort(~valid, axis=1, kind="stable")[:, :4]
    poly = np.take_along_axis(slots, order[..., None], axis=1)  # (M, 4, 3)
    used = np.take_along_axis(valid, order, axis=1)
    poly = np.where(used[..., None], poly, poly[:, :1])
    return np.where(used.sum(axis=1) >= 3, _contour_sum(poly, n), 0.0)
