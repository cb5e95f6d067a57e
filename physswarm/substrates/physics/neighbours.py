"""Who is near whom: fixed-radius neighbour queries, most on a uniform cell grid.

Sensing asks two questions of the module centres every move round: which pairs are within a
radius (contacts, latching, the two-face neighbourhood) and whether any centre lies near a
point (does a slot fit). Modules are disks of one size at most one layer deep, so a grid of
cells one query radius wide holds a handful of centres per cell and each query reads the 3 x 3
cells around it: compiled, it answers several times faster than a k-d tree, in a fixed order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physswarm.core.jit import njit


@dataclass(frozen=True)
class Grid:
    """Centres binned into square cells of side `cell` (module indices sorted by cell)."""

    points: np.ndarray  # (n, 2) the centres
    cell: float
    origin: np.ndarray  # (2,) lower-left corner of cell (0, 0)
    shape: tuple[int, int]  # cells along x, y
    members: np.ndarray  # (n,) module indices, by cell
    starts: np.ndarray  # (cells + 1,) members[starts[c]:starts[c + 1]] are in cell c

    @classmethod
    def build(cls, points: np.ndarray, cell: float) -> "Grid":
        points = np.ascontiguousarray(points, dtype=np.float64)
        origin, nx, ny, members, starts = _binned(points, cell)
        return cls(points, cell, origin, (nx, ny), members, starts)

    def pairs_within(self, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """(pairs (K, 2) with i < j, squared distances (K,)) of the centres at most `radius`
        apart (radius at most the cell side), in a fixed order (by cell)."""
        assert radius <= self.cell
        return _pairs_within(self.points[self.members], self.members, self.starts,
                             self.shape[0], self.shape[1], radius * radius)

    def any_within(self, queries: np.ndarray, radius: float, besides: np.ndarray | None = None
                   ) -> np.ndarray:
        """(m,) is any centre closer than `radius` (at most the cell side) to each query point?
        `besides[q]` is a centre query q does not count (-1: none)."""
        assert radius <= self.cell
        if besides is None:
            besides = np.full(len(queries), -1, dtype=np.int64)
        return _any_within(np.ascontiguousarray(queries, dtype=np.float64), self.points,
                           self.origin, self.cell, self.shape[0], self.shape[1], self.members,
                           self.starts, radius * radius, np.asarray(besides, dtype=np.int64))

    def first_contact(self, starts: np.ndarray, ends: np.ndarray, radius: float,
                      besides: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Along each segment from `starts[q]` to `ends[q]`, the first point within `radius` of
        a centre not in `besides[q]` (a row of centres to ignore, -1 padded): (the fraction of
        the way there, 1.0 if none; that centre, -1 if none)."""
        assert 0.5 * np.linalg.norm(ends - starts, axis=1).max(initial=0.0) + radius <= self.cell
        return _first_contact(np.ascontiguousarray(starts, dtype=np.float64),
                              np.ascontiguousarray(ends, dtype=np.float64), self.points,
                              self.origin, self.cell, self.shape[0], self.shape[1], self.members,
                              self.starts, radius, np.asarray(besides, dtype=np.int64))


@njit(cache=True)
def _binned(points, cell):
    """(origin, nx, ny, members, starts) of `Grid`: the cells span the points from their
    lowest corner, and the members are sorted by cell, each cell's in index order (a counting
    sort)."""
    n = points.shape[0]
    origin, top = np.zeros(2), np.zeros(2)
    if n:
        for d in range(2):
            origin[d], top[d] = points[:, d].min(), points[:, d].max()
    nx = int(np.floor((top[0] - origin[0]) / cell)) + 1
    ny = int(np.floor((top[1] - origin[1]) / cell)) + 1
    code = np.empty(n, dtype=np.int64)
    starts = np.zeros(nx * ny + 1, dtype=np.int64)
    for i in range(n):
        cx = int((points[i, 0] - origin[0]) / cell)
        cy = int((points[i, 1] - origin[1]) / cell)
        code[i] = cy * nx + cx
        starts[code[i] + 1] += 1
    for c in range(nx * ny):
        starts[c + 1] += starts[c]
    filled = starts[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        members[filled[code[i]]] = i
        filled[code[i]] += 1
    return origin, nx, ny, members, starts


@njit(cache=True)
def _pairs_within(ordered, members, starts, nx, ny, squared_radius):
    """`Grid.pairs_within` on the centres `ordered` by cell."""
    empty = np.empty((0, 2), dtype=np.int64)
    count = _scan_pairs(ordered, members, starts, nx, ny, squared_radius, empty, np.empty(0),
                        False)
    pairs, squared = np.empty((count, 2), dtype=np.int64), np.empty(count)
    _scan_pairs(ordered, members, starts, nx, ny, squared_radius, pairs, squared, True)
    return pairs, squared


#: The cells after a cell (dx, dy) whose pairs with it are its to report, so each pair is once.
_FORWARD = np.array([[1, 0], [-1, 1], [0, 1], [1, 1]])


@njit(cache=True)
def _scan_pairs(ordered, members, starts, nx, ny, squared_radius, pairs, squared, fill):
    """Counts the pairs within the radius; with `fill`, also writes them out."""
    k = 0
    for cy in range(ny):
        for cx in range(nx):
            c = cy * nx + cx
            for a in range(starts[c], starts[c + 1]):
                # the rest of its own cell, then the forward cells
                for b in range(a + 1, starts[c + 1]):
                    k = _pair(ordered, members, a, b, squared_radius, pairs, squared, fill, k)
                for f in range(_FORWARD.shape[0]):
                    x, y = cx + _FORWARD[f, 0], cy + _FORWARD[f, 1]
                    if 0 <= x < nx and y < ny:
                        d = y * nx + x
                        for b in range(starts[d], starts[d + 1]):
                            k = _pair(ordered, members, a, b, squared_radius, pairs, squared,
                                      fill, k)
    return k


@njit(cache=True, inline="always")
def _pair(ordered, members, a, b, squared_radius, pairs, squared, fill, k):
    dx = ordered[b, 0] - ordered[a, 0]
    dy = ordered[b, 1] - ordered[a, 1]
    d2 = dx * dx + dy * dy
    if d2 > squared_radius:
        return k
    if fill:
        i, j = members[a], members[b]
        pairs[k, 0], pairs[k, 1] = min(i, j), max(i, j)
        squared[k] = d2
    return k + 1


@njit(cache=True)
def _any_within(queries, points, origin, cell, nx, ny, members, starts, squared_radius, besides):
    hit = np.zeros(queries.shape[0], dtype=np.bool_)
    for q in range(queries.shape[0]):
        cx = int(np.floor((queries[q, 0] - origin[0]) / cell))
        cy = int(np.floor((queries[q, 1] - origin[1]) / cell))
        for y in range(max(cy - 1, 0), min(cy + 2, ny)):
            for x in range(max(cx - 1, 0), min(cx + 2, nx)):
                c = y * nx + x
                for m in range(starts[c], starts[c + 1]):
                    j = members[m]
                    if j == besides[q]:
                        continue
                    dx = points[j, 0] - queries[q, 0]
                    dy = points[j, 1] - queries[q, 1]
                    if dx * dx + dy * dy < squared_radius:
                        hit[q] = True
                        break
                if hit[q]:
                    break
            if hit[q]:
                break
    return hit


@njit(cache=True)
def _first_contact(a, b, points, origin, cell, nx, ny, members, starts, radius, besides):
    """`Grid.first_contact`: the centres that matter are within half a segment plus the radius
    of its middle, so within the 3 x 3 cells around the middle."""
    fraction = np.ones(a.shape[0])
    who = np.full(a.shape[0], -1, dtype=np.int64)
    for q in range(a.shape[0]):
        ux, uy = b[q, 0] - a[q, 0], b[q, 1] - a[q, 1]
        length2 = ux * ux + uy * uy
        cx = int(np.floor((a[q, 0] + 0.5 * ux - origin[0]) / cell))
        cy = int(np.floor((a[q, 1] + 0.5 * uy - origin[1]) / cell))
        for y in range(max(cy - 1, 0), min(cy + 2, ny)):
            for x in range(max(cx - 1, 0), min(cx + 2, nx)):
                c = y * nx + x
                for m in range(starts[c], starts[c + 1]):
                    j = members[m]
                    if (besides[q] == j).any():
                        continue
                    # |a + t u - p|^2 = radius^2: t^2 |u|^2 - 2 t u.(p - a) + |p - a|^2 - r^2
                    px, py = points[j, 0] - a[q, 0], points[j, 1] - a[q, 1]
                    along = ux * px + uy * py
                    outside = px * px + py * py - radius * radius
                    if outside <= 0.0:
                        t = 0.0
                    else:
                        disc = along * along - length2 * outside
                        if disc < 0.0 or along <= 0.0 or length2 == 0.0:
                            continue
                        t = (along - np.sqrt(disc)) / length2
                    if t < fraction[q]:
                        fraction[q], who[q] = t, j
    return fraction, who


@njit(cache=True)
def pairs_near(modules, points, candidate, radius):
    """(K, 2) pairs (module, other) of each of `modules` with every `candidate` centre within
    `radius` of it (itself excluded): a direct scan, for the few modules that arrive at once."""
    count = 0
    found = np.empty((modules.size * 8, 2), dtype=np.int64)
    for m in modules:
        for j in range(points.shape[0]):
            if j == m or not candidate[j]:
                continue
            dx, dy = points[j, 0] - points[m, 0], points[j, 1] - points[m, 1]
            if dx * dx + dy * dy <= radius * radius:
                if count == found.shape[0]:
                    grown = np.empty((2 * count, 2), dtype=np.int64)
                    grown[:count] = found
                    found = grown
                found[count, 0], found[count, 1] = m, j
                count += 1
    return found[:count]
