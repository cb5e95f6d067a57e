"""Geometry of the periodic odd-r hex lattice: cell centres and neighbour tables.

Cells are numbered ``row * width + col`` with 0-based col = x-1, row = y-1. Odd rows are shifted
half a cell to the right. Face k of a cell points at 60k degrees (x right, y up), matching
`physswarm.core.view.FACE_DIRECTIONS`.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from physswarm.core.view import FACES

#: Row spacing of the hex lattice in cell widths: rows are sqrt(3)/2 apart.
SQRT3_2 = np.sqrt(3.0) / 2.0
#: Face k + 1 of each face k: the column order that puts a face's next face in its column.
NEXT_FACE = (np.arange(FACES) + 1) % FACES


def hex_centre(col, row):
    """(x, y) in the plane of the 0-based cell (col, row), no wrap: odd rows half a cell right,
    rows sqrt(3)/2 apart. Every cell centre is this one formula, so all agree to the bit."""
    return col + 0.5 * (row % 2), row * SQRT3_2


# (dcol, drow) of faces 0..5 for even rows and for odd rows.
_EVEN_ROW = [(1, 0), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1)]
_ODD_ROW = [(1, 0), (1, 1), (0, 1), (-1, 0), (0, -1), (1, -1)]


class HexGrid:
    """A width x height periodic odd-r hex lattice (height even, so rows wrap consistently)."""

    def __init__(self, width: int, height: int):
        if height % 2:
            raise ValueError("an odd-r lattice wraps only with an even number of rows")
        self.width, self.height = width, height
        self.size = width * height

    def cell(self, col, row):
        """Flat index of (col, row), 0-based, wrapped."""
        return (np.asarray(row) % self.height) * self.width + np.asarray(col) % self.width

    def col_row(self, cell):
        cell = np.asarray(cell)
        return cell % self.width, cell // self.width

    def centres(self, cell) -> np.ndarray:
        """(..., 2) plane coordinates of cells (`hex_centre`)."""
        return np.stack(hex_centre(*self.col_row(cell)), axis=-1).astype(float)

    @cached_property
    def neighbours(self) -> np.ndarray:
        """(size, 6) flat index of the cell on each face."""
        col, row = self.col_row(np.arange(self.size))
        odd = (row % 2 == 1)[:, None]
        even_d, odd_d = np.array(_EVEN_ROW), np.array(_ODD_ROW)
        dcol = np.where(odd, odd_d[:, 0], even_d[:, 0])
        drow = np.where(odd, odd_d[:, 1], even_d[:, 1])
        return self.cell(col[:, None] + dcol, row[:, None] + drow)

    @cached_property
    def within_two(self) -> np.ndarray:
        """(size, 18) the cells at hex distance 1 or 2: whose move can change a cell's view."""
        nb = self.neighbours
        second = nb[nb].reshape(self.size, -1)  # (size, 36) neighbours of neighbours
        both = np.concatenate([nb, second], axis=1)
        both = np.sort(both, axis=1)
        first = np.ones(both.shape, dtype=bool)
        first[:, 1:] = both[:, 1:] != both[:, :-1]
        keep = first & (both != np.arange(self.size)[:, None])
        table = both[keep].reshape(self.size, 18)  # every row keeps exactly 18 cells
        return table
