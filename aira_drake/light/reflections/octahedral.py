"""Octahedral map of receiver normals (Engelhardt and Dachsbacher 2008).

The irradiance volume stores each node's probes at side x side normals on this map and
interpolates bilinearly between the 4 around a query's normal.
"""

from __future__ import annotations

import numpy as np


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


def octahedral_stencil(normal, side: int) -> tuple[list, list]:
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
