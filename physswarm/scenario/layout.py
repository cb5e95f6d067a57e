"""Where a world's modules start: the initial disk of active modules and the dormant scatter.

Both substrates start from the same lattice cells, drawn with the same random numbers: the
lattice puts a module on each cell, the disks sit at the cells' centres.
"""

from __future__ import annotations

import numpy as np

from physswarm.core.geometry import SQRT3_2, HexGrid
from physswarm.scenario.world import World


def wall_cells(world: World, grid: HexGrid) -> np.ndarray:
    """(size,) True on the world's wall cells: columns wall_x, all rows but the opening."""
    if not world.wall:
        return np.zeros(grid.size, dtype=bool)
    col, row = grid.col_row(np.arange(grid.size))
    x0, x1 = world.wall_x
    first, last = world.opening_rows
    return (col >= x0 - 1) & (col <= x1 - 1) & ~((row >= first - 1) & (row <= last - 1))


def start_cells(world: World, grid: HexGrid, rng: np.random.Generator):
    """(wall mask, cells of the modules, how many of them are active) at the start.

    Active: every cell whose centre is within R of `start`, distance sqrt(dx^2 + (dy*sqrt3/2)^2)
    on cell indices; dormant: each other empty cell with probability q.
    """
    col, row = grid.col_row(np.arange(grid.size))
    wall = wall_cells(world, grid)
    sx, sy = world.start
    dist = np.hypot(col - (sx - 1), (row - (sy - 1)) * SQRT3_2)
    start = (dist <= world.R) & ~wall
    dormant = ~start & ~wall & (rng.random(grid.size) < world.q)
    cells = np.concatenate([np.flatnonzero(start), np.flatnonzero(dormant)])
    return wall, cells, int(np.count_nonzero(start))


def start_positions(world: World, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(positions, active) of the initial modules in the plane: the centres of `start_cells`."""
    grid = HexGrid(world.width, world.height)
    _, cells, n_active = start_cells(world, grid, rng)
    return grid.centres(cells), np.arange(cells.size) < n_active
