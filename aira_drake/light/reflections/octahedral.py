"""Octahedral map of directions (Engelhardt and Dachsbacher 2008).

The irradiance volume bins each node's gather rays by their direction into the
side x side cells of this map (their solid angles differ by up to a factor 4).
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


def direction_bins(side: int, directions: np.ndarray) -> np.ndarray:
    """(M,) int: the cell of a side x side grid over the octahedral square that each
    unit direction (M, 3) falls in, row-major over (u, v)."""
    cell = np.floor((octahedral_encode(directions) + 1.0) * (0.5 * side)).astype(np.int64)
    cell = np.clip(cell, 0, side - 1)
    return cell[:, 0] * side + cell[:, 1]
