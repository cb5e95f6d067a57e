"""The light field: direction to a point source and shadows, in plane geometry (no wrap).

A module is shadowed when the segment from the source to its centre passes within one module
radius of another module's centre (module shadow) or of a wall (wall shadow). The same tests
serve the lattice (wall cells as disks) and continuous space (wall rectangles).
"""

from __future__ import annotations

import numpy as np

#: Point pairs processed at once by the shadow tests (bounds memory for large swarms).
_CHUNK_PAIRS = 2_000_000


def directions(source: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """(n, 2) unit vectors from each centre towards the source (zero at the source itself)."""
    d = np.asarray(source, float)[None, :] - centres
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    return np.divide(d, norm, out=np.zeros_like(d), where=norm > 0)


def shadowed_by_points(source: np.ndarray, targets: np.ndarray, obstacles: np.ndarray,
                       radius: float, exclude: np.ndarray | None = None) -> np.ndarray:
    """(n,) True where the segment source -> target passes strictly within `radius` of an obstacle.

    `exclude[i]` is the obstacle row that is target i itself (-1 for none), skipped for it.
    Only obstacles alongside the segment count (or one sitting on the source): none lies beyond
    the target, whose own body is not in the way.
    """
    source = np.asarray(source, float)
    n = len(targets)
    result = np.zeros(n, dtype=bool)
    if n == 0 or len(obstacles) == 0:
        return result
    seg = targets - source  # (n, 2)
    seg_len2 = (seg**2).sum(axis=1)
    rel = obstacles - source  # (m, 2)
    r2 = (radius - 1e-9) ** 2
    at_source = (rel**2).sum(axis=1) < r2  # an obstacle on the source shades everything
    step = max(1, _CHUNK_PAIRS // len(obstacles))
    for lo in range(0, n, step):
        s, l2 = seg[lo:lo + step], seg_len2[lo:lo + step, None]
        along = s @ rel.T  # (c, m): projection of the obstacle on the segment, times |seg|
        across = np.outer(s[:, 0], rel[:, 1]) - np.outer(s[:, 1], rel[:, 0])
        near = ((across * across < r2 * l2) & (along > 0) & (along < l2)) | at_source
        if exclude is not None:
            own = exclude[lo:lo + step]
            rows = np.flatnonzero(own >= 0)
            near[rows, own[rows]] = False
        result[lo:lo + step] = near.any(axis=1)
    return result


def shadowed_by_rects(source: np.ndarray, targets: np.ndarray, rects: np.ndarray) -> np.ndarray:
    """(n,) True where the segment source -> target crosses an axis-aligned rectangle.

    Rectangles are rows of (x0, y0, x1, y1). Slab test, vectorised over targets and rectangles.
    """
    source = np.asarray(source, float)
    n = len(targets)
    if n == 0 or len(rects) == 0:
        return np.zeros(n, dtype=bool)
    seg = targets - source
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / seg  # inf where the segment is parallel to an axis
        t_lo = np.full((n, len(rects)), 0.0)
        t_hi = np.full((n, len(rects)), 1.0)
        for axis in (0, 1):
            a = (rects[None, :, axis] - source[axis]) * inv[:, axis : axis + 1]
            b = (rects[None, :, axis + 2] - source[axis]) * inv[:, axis : axis + 1]
            parallel = seg[:, axis : axis + 1] == 0
            inside = (rects[None, :, axis] <= source[axis]) & (source[axis] <= rects[None, :, axis + 2])
            lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(a, b))
            hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(a, b))
            t_lo, t_hi = np.maximum(t_lo, lo), np.minimum(t_hi, hi)
    return (t_lo < t_hi).any(axis=1)
