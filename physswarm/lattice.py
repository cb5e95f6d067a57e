"""The paper's own world: modules on a periodic 100 x 100 odd-r hex lattice.

One time step follows ``shared/spec/reference-model.md`` in the phases of
`physswarm.contract.control_step`. In the dormant walk and the moves, modules act one at a time in a fresh
random order; the sequence is run in rounds of modules that are more than two cells from every
module still waiting before them. A move changes only cells within one of the mover, so a
module's view (its six faces) can be changed only by a mover within two cells: each round gives
exactly the result of acting one at a time in that order, with numpy doing a round at once.
"""

from __future__ import annotations

from typing import Callable

import numba
import numpy as np

from physswarm import hardware, light
from physswarm.contract import MessageChannel, PerfectChannel, control_step
from physswarm.hexgrid import HexGrid
from physswarm.layout import start_cells
from physswarm.snapshot import Scene, Snapshot
from physswarm.view import LIGHT_LIT, LIGHT_NONE, LIGHT_SHADOWED, FaceView
from physswarm.world import World

_NEXT_FACE = (np.arange(6) + 1) % 6
#: A module this close to the light source's centre is on its cell or one of the six around it.
REACH_RADIUS = 1.0 + 1e-6


@numba.njit(cache=True)
def settle(cells, rank, stays, within_two, blocking):
    """Which waiting modules can act now: those with no earlier waiting module within two
    cells that moves or is itself unsettled. A scan in turn order, marking cells that block.

    `blocking` is an all-False scratch grid and is left all-False.
    """
    n = cells.size
    settled = np.zeros(n, dtype=np.bool_)
    for i in np.argsort(rank):
        blocked = False
        for other in within_two[cells[i]]:
            if blocking[other]:
                blocked = True
                break
        settled[i] = not blocked
        blocking[cells[i]] = blocked or not stays[i]
    for i in range(n):
        blocking[cells[i]] = False
    return settled


class LatticeSubstrate:
    """Cells, walls and modules of one lattice world; `step` runs one time step.

    A `physswarm.contract.Substrate`: a move is made the moment it is decided, so every move
    started is completed (`moves_started` = `moves_completed`)."""

    name = "lattice"
    hardware: hardware.Hardware  # set by hardware.fit

    def __init__(self, world: World, controller, rng: np.random.Generator):
        self.world, self.controller = world, controller
        self.channel: MessageChannel = PerfectChannel()
        self.grid = grid = HexGrid(world.width, world.height)
        self.wall, self.cell, n_active = start_cells(world, grid, rng)
        n = self.cell.size
        self.active = np.arange(n) < n_active
        self.occupant = np.full(grid.size, -1, dtype=np.int64)
        self.occupant[self.cell] = np.arange(n)
        self.potential = np.zeros(n)
        self.light_dir = np.zeros((n, 2))
        self.light_code = np.full(n, LIGHT_NONE, dtype=np.int8)
        self._blocking = np.zeros(grid.size, dtype=np.bool_)  # scratch for `settle`
        self.moved = 0
        self.source = world.cell_centre(*world.light_source) if world.light else None
        if self.source is not None:
            wall_cells = np.flatnonzero(self.wall)
            self._wall_shadow = light.shadowed_by_points(
                self.source, grid.centres(np.arange(grid.size)), grid.centres(wall_cells), 0.5)
        self.scene = Scene(size=world.extent, walls=world.wall_rects(),
                           light=None if self.source is None else tuple(self.source),
                           reach_radius=REACH_RADIUS)
        hardware.fit(self, world.params, rng)

    @property
    def n_modules(self) -> int:
        return self.cell.size

    # --- what a module sees -----------------------------------------------------------------

    def view(self, rows: np.ndarray) -> FaceView:
        """The exact lattice view of modules `rows`: the six neighbouring cells."""
        around = self.grid.neighbours[self.cell[rows]]
        there = self.occupant[around]
        active_there = (there >= 0) & self.active[np.maximum(there, 0)]
        wall = self.wall[around]
        return FaceView(
            rows=rows,
            neighbour=np.where(active_there, there, -1),
            blocked=wall | ((there >= 0) & ~active_there),
            wall=wall,
            linked=active_there & active_there[:, _NEXT_FACE],
            light_dir=self.light_dir[rows],
            light=self.light_code[rows],
            scan_rank=self.cell[rows],
        )

    def sense_light(self) -> None:
        rows = np.flatnonzero(self.active)
        self.light_code[:] = LIGHT_NONE
        self.light_dir[:] = 0.0
        if self.source is None or rows.size == 0:
            return
        centres = self.grid.centres(self.cell)
        self.light_dir[rows] = light.directions(self.source, centres[rows])
        in_module_shadow = light.shadowed_by_points(self.source, centres[rows], centres, 0.5,
                                                    exclude=rows)
        self.light_code[rows] = np.where(
            self._wall_shadow[self.cell[rows]], LIGHT_NONE,
            np.where(in_module_shadow, LIGHT_SHADOWED, LIGHT_LIT))

    # --- one time step ----------------------------------------------------------------------

    def step(self, rng: np.random.Generator) -> None:
        control_step(self, rng)

    def walk_dormant(self, dormant: np.ndarray, rng: np.random.Generator) -> None:
        if dormant.size == 0:
            return
        ctl = self.controller
        picks = ctl.draw_uniform(rng, self.n_modules)
        self._act_in_random_order(dormant, rng.permutation(dormant.size),
                                  lambda rows: ctl.dormant_steps(self.view(rows), picks[rows]))

    def move(self, noise: np.ndarray, dormant: np.ndarray, rng: np.random.Generator) -> None:
        """Revival, then the moves: on the lattice a walk is over before anyone revives."""
        ctl = self.controller
        if dormant.size:
            revived = dormant[ctl.revives(self.view(dormant))]
            self.active[revived] = True
        active = np.flatnonzero(self.active)
        self.moved = self._act_in_random_order(
            active, rng.permutation(active.size),
            lambda rows: ctl.moves(self.view(rows), self.channel, self.potential, noise[rows]))

    def fall_dormant(self, sleepers: np.ndarray) -> None:
        """Nothing holds a lattice module but its cell."""

    def fail(self, modules: np.ndarray, release_bonds: bool) -> None:
        """A failed module stays in its cell, an obstacle its neighbours see as blocked."""

    def _act_in_random_order(self, modules: np.ndarray, order: np.ndarray,
                             decide: Callable[[np.ndarray], np.ndarray]) -> int:
        """Let `modules` act one at a time, `modules[i]` at turn `order[i]`; returns how many moved.

        `order` is a permutation of 0..n-1. `decide(rows)` returns
        the face each of `rows` moves through (-1: stays), judged on the configuration as it is.
        Each round decides all waiting modules at once and settles every module whose earlier
        waiting modules within two cells all stay and are settled: its decision is then the one
        it would take at its own turn. Settled movers are more than two cells apart and move
        together; the others decide again, on the new configuration, in the next round.
        """
        waiting, turn, moved = modules, order, 0
        while waiting.size:
            faces = decide(waiting)
            stays = faces < 0
            settled = settle(self.cell[waiting], turn, stays, self.grid.within_two, self._blocking)
            go = settled & ~stays
            movers = waiting[go]
            target = self.grid.neighbours[self.cell[movers], faces[go]]
            self.occupant[self.cell[movers]] = -1
            self.occupant[target] = movers
            self.cell[movers] = target
            moved += movers.size
            waiting, turn = waiting[~settled], turn[~settled]
        return moved

    # --- what the outside world sees ---------------------------------------------------------

    def contacts(self) -> np.ndarray:
        """(E, 2) pairs of active modules on neighbouring cells."""
        rows = np.flatnonzero(self.active)
        nb = self.view(rows).neighbour
        pairs = np.stack([np.repeat(rows, 6), nb.ravel()], axis=1)
        return pairs[pairs[:, 1] > pairs[:, 0]]

    def snapshot(self, step: int) -> Snapshot:
        return Snapshot(step=step, positions=self.grid.centres(self.cell),
                        angles=np.zeros(self.n_modules), active=self.active.copy(),
                        potential=self.potential.copy(), light=self.light_code.copy(),
                        contacts=self.contacts(), moves_started=self.moved,
                        moves_completed=self.moved, failed=self.hardware.failed.copy())
