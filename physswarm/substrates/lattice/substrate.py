"""The paper's own world: modules on a periodic 100 x 100 odd-r hex lattice.

One time step follows the discrete model (docs/explanation/discrete-model.md) in the phases of
`physswarm.core.contract.control_step`. In the dormant walk and the moves, modules act one at a time
in a fresh random order (or the program's sweep). With a controller that offers its decision
compiled (and a subclass of it that overrides none of what that decision stands for,
`COMPILED_COVERS`), the moves run so in one compiled loop. Otherwise the sequence is run in rounds of
modules that are more than two cells from every module still waiting before them. A move
changes only cells within one of the mover, so a module's view (its six faces) can be changed
only by a mover within two cells: each round gives exactly the result of acting one at a time
in that order, with numpy doing a round at once. That fails when a module can act again later
in the same sweep (`revisit`), so those moves go one module at a time."""

from __future__ import annotations

import dataclasses
import heapq
from typing import Callable

import numpy as np

from physswarm.core.jit import njit
from physswarm.hardware import imperfect as hardware
from physswarm.core import light
from physswarm.core.contract import MessageChannel, PerfectChannel, control_step
from physswarm.core.geometry import NEXT_FACE, HexGrid
from physswarm.scenario.layout import start_cells
from physswarm.core.snapshot import Scene, Snapshot
from physswarm.core.view import (LIGHT_LIT, LIGHT_NONE, LIGHT_SHADOWED, FaceView, Memory,
                                  routed_view)
from physswarm.scenario.world import World

#: A module this close to the light source's centre is on its cell or one of the six around it.
REACH_RADIUS = 1.0 + 1e-6
#: Sets of move draws a step holds for modules visited again in the program's sweep.
REVISIT_DRAWS = 4


@njit(cache=True)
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


@njit(cache=True)
def act_one_at_a_time(kernel, rule, order, by_cell, rank, cell, occupant, active, neighbours,
                      wall, values, values_on_cell, dots, dots_on_cell, light_code, noise, draws):
    """The moves with a compiled decision (`controllers.turing.CompiledMoves`): each module
    decides on its view as it is and moves at once. `order` holds the modules in turn order,
    or (`by_cell`, the program's revisiting sweep) the cells in sweep order, `rank` each cell's
    place in it, each visited module acting: one that moved to a cell later in `order` acts
    again there, with its next set of `draws` (sets of `noise`, reused after as many visits).
    `values` are the potentials it reads, per module or (`values_on_cell`) per cell; `dots` its
    light, likewise. Returns how many moved."""
    occupied_at = np.zeros(6, dtype=np.bool_)
    heard_value = np.zeros(6)
    visits = np.zeros(cell.size, dtype=np.int64)
    moved = 0
    for turn in range(order.size):
        m = order[turn]
        if by_cell:
            m = occupant[m]
            if m < 0 or not active[m]:
                continue
        here = cell[m]
        occupied, empty, linked = 0, 0, 0
        for k in range(6):
            there = occupant[neighbours[here, k]]
            occupied_at[k] = there >= 0 and active[there]
            if occupied_at[k]:
                occupied |= 1 << k
                heard_value[k] = values[neighbours[here, k]] if values_on_cell else values[there]
            else:
                heard_value[k] = 0.0
                if there < 0 and not wall[neighbours[here, k]]:
                    empty |= 1 << k
        for k in range(6):
            if occupied_at[k] and occupied_at[NEXT_FACE[k]]:
                linked |= 1 << k
        own = values[here] if values_on_cell else values[m]
        face = kernel(occupied, empty, linked, own, heard_value, occupied_at,
                      dots[here] if dots_on_cell else dots[m], light_code[m], noise[m], rule)
        if face < 0:
            continue
        target = neighbours[here, face]
        occupant[here] = -1
        occupant[target] = m
        cell[m] = target
        moved += 1
        if by_cell and rank[target] > turn:
            visits[m] += 1
            noise[m] = draws[visits[m] % draws.shape[0], m]
    return moved


#: What a controller's compiled decision (``compiled_moves()``) stands for: it answers as its
#: `moves` does on its `draw_move_noise` rows. A subclass that overrides either, below the class
#: that offers the decision, is moved by its own `moves` (in rounds), never by the parent's
#: compiled one.
COMPILED_COVERS = ("moves", "draw_move_noise")


def compiled_offer(controller) -> Callable | None:
    """The controller's ``compiled_moves`` (which gives its `CompiledMoves`), or None when it
    offers none or its class overrides a method of `COMPILED_COVERS` below the one that offers it."""
    offer = getattr(controller, "compiled_moves", None)
    if offer is None:
        return None
    cls = type(getattr(offer, "__self__", controller))  # a wrapper's inner controller's class
    owner = next((c for c in cls.__mro__ if "compiled_moves" in vars(c)), cls)
    if any(getattr(cls, name) is not getattr(owner, name) for name in COMPILED_COVERS):
        return None
    return offer


def program_sweep_ranks(grid: HexGrid) -> np.ndarray:
    """(4, size) the rank of every cell in the program's sweep at step number mod 4: columns
    outer, rows inner; forwards in both at 0, backwards in both at 1, columns forwards and rows
    backwards at 2, the reverse at 3."""
    col, row = grid.col_row(np.arange(grid.size))
    ranks = np.empty((4, grid.size), dtype=np.int64)
    for phase, (col_back, row_back) in enumerate([(0, 0), (1, 1), (0, 1), (1, 0)]):
        c = grid.width - 1 - col if col_back else col
        r = grid.height - 1 - row if row_back else row
        ranks[phase] = c * grid.height + r
    return ranks


#: The face vectors as the program writes them (sqrt(3)/2 as 0.866), in our face order.
PROGRAM_FACES = np.array([[1.0, 0.0], [0.5, 0.866], [-0.5, 0.866], [-1.0, 0.0], [-0.5, -0.866],
                          [0.5, -0.866]])


def program_face_vectors(odd_row: np.ndarray) -> np.ndarray:
    """(n, 6, 2) the face vectors the program dots with the light: its own, except that its
    parity tests give the west face half length on even rows and the east face on odd."""
    vectors = np.broadcast_to(PROGRAM_FACES, (odd_row.size, 6, 2)).copy()
    vectors[~odd_row, 3, 0] = -0.5
    vectors[odd_row, 0, 0] = 0.5
    return vectors


def program_wall_shadow(grid: HexGrid, wall: np.ndarray, light_source) -> np.ndarray:
    """(size,) the cells the program's castShadow darkens behind the wall: from the source,
    one ray per wall cell, a column per step in index coordinates, shading each cell it passes
    after it hits that cell exactly (its index arithmetic, floats and all: a ray whose rounding
    misses its cell shades nothing, and the shade lands one cell down and right of the ray, on
    its 0-based grid). The rays fan out, so far behind the wall most cells stay lit."""
    shade = np.zeros(grid.size, dtype=bool)
    lx, ly = light_source[0] - 1, light_source[1] - 1  # the program's 0-based lightSource
    edge = min(grid.width, grid.height) - 1
    for col, row in zip(*grid.col_row(np.flatnonzero(wall))):
        ox, oy = int(col) + 1, int(row) + 1  # its 1-based cell loop
        dx, dy = ox - lx, oy - ly
        if dx == 0:
            continue  # its step is NaN: the ray ends at once
        step_x, step_y = dx / abs(dx), dy / abs(dx)
        x, y, hit = float(lx), float(ly), False
        while 0 <= np.floor(x) < edge and 0 <= np.floor(y) < edge:
            x += step_x
            y += step_y
            hit = hit or (np.floor(x) == ox and np.floor(y) == oy)
            if hit and 0 <= x < edge and 0 <= y < edge:
                shade[grid.cell(int(np.floor(x)), int(np.floor(y)))] = True
    return shade


#: The cells the program's goal test counts (its countAround at radius 1, which weighs a row
#: step as sqrt(3)/2), as (column, row) offsets from the source's cell in index terms.
PROGRAM_GOAL_OFFSETS = ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1))


def program_goal_points(grid: HexGrid, light_source) -> np.ndarray:
    """(5, 2) the centres of the program's goal cells around the (1-based) light source: two
    of the six cells around it, one above and one below, do not count."""
    col, row = (v - 1 for v in light_source)
    cells = [grid.cell((col + dc) % grid.width, (row + dr) % grid.height)
             for dc, dr in PROGRAM_GOAL_OFFSETS]
    return grid.centres(np.array(cells))


class LatticeSubstrate:
    """Cells, walls and modules of one lattice world; `step` runs one time step.

    A `physswarm.core.contract.Substrate`: a move is made the moment it is decided, so every move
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
        p = world.params
        self.program_sweep = p["sweep_order"] == "program"
        self.revisit, self.revival_sweep = p["revisit"], p["revival"] == "sweep"
        self.potential_on_cell = p["potential_on"] == "cell"
        self.program_light = p["light_frame"] == "program"
        self._program_light_table: tuple[np.ndarray, np.ndarray] | None = None
        self._ranks = program_sweep_ranks(grid)
        self._sweep_cells = np.argsort(self._ranks, axis=1)  # the cells in each sweep's order
        self.step_number = 0  # the program's `iterate`: its sweep direction is this mod 4
        # the program's module number 1: its start cells are numbered by columns, then rows
        col, row = grid.col_row(self.cell[:n_active])
        first = int(np.lexsort((row, col))[0]) if n_active else -1
        self.ignored_in_revival = first if p["revival_ignores_first"] else -1
        self.light_dir = np.zeros((n, 2))
        self.light_code = np.full(n, LIGHT_NONE, dtype=np.int8)
        self._blocking = np.zeros(grid.size, dtype=np.bool_)  # scratch for `settle`
        self.memory = Memory.of_controller(controller, n)
        self.moved = 0
        self.source = world.cell_centre(*world.light_source) if world.light else None
        if self.source is not None:
            wall_cells = np.flatnonzero(self.wall)
            self._wall_shadow = (
                program_wall_shadow(grid, self.wall, world.light_source) if self.program_light
                else light.shadowed_by_points(self.source, grid.centres(np.arange(grid.size)),
                                              grid.centres(wall_cells), 0.5))
        self.scene = Scene(size=world.extent, walls=world.wall_rects(),
                           light=None if self.source is None else tuple(self.source),
                           reach_radius=REACH_RADIUS,
                           goal_points=program_goal_points(grid, world.light_source)
                           if self.source is not None and p["goal_cells"] == "program" else None)
        hardware.fit(self, world.params, rng)

    @property
    def n_modules(self) -> int:
        return self.cell.size

    # --- what a module sees -----------------------------------------------------------------

    def view(self, rows: np.ndarray, broadcast: np.ndarray | None = None) -> FaceView:
        """The exact lattice view of modules `rows`: the six neighbouring cells. Its channel
        reads `broadcast` (by module; default the modules' potentials)."""
        around = self.grid.neighbours[self.cell[rows]]
        there = self.occupant[around]
        active_there = (there >= 0) & self.active[np.maximum(there, 0)]
        wall = self.wall[around]
        return routed_view(
            rows, np.where(active_there, there, -1),
            self._sweep_rank()[self.cell[rows]] if self.program_sweep else self.cell[rows],
            self.potential if broadcast is None else broadcast,
            memory=self.memory,
            occupied=active_there,
            blocked=wall | ((there >= 0) & ~active_there),
            wall=wall,
            linked=active_there & active_there[:, NEXT_FACE],
            light_dir=self.light_dir[rows],
            light=self.light_code[rows],
            light_dots=self._program_light(rows)[1] if self.program_light and self.source is not None
            else None,
        )

    def _sweep_rank(self) -> np.ndarray:
        """(size,) each cell's rank in this step's program sweep."""
        return self._ranks[self.step_number % 4]

    def _turns(self, modules: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """When each of `modules` acts: its cell's rank in the program's sweep, or a fresh
        random order."""
        if self.program_sweep:
            return self._sweep_rank()[self.cell[modules]]
        return rng.permutation(modules.size)

    def sense_light(self) -> None:
        rows = np.flatnonzero(self.active)
        self.light_code[:] = LIGHT_NONE
        self.light_dir[:] = 0.0
        if self.source is None or rows.size == 0:
            return
        centres = self.grid.centres(self.cell)
        if self.program_light:
            self.light_dir[rows] = self._program_light(rows)[0]
        else:
            self.light_dir[rows] = light.directions(self.source, centres[rows])
        in_module_shadow = light.shadowed_by_points(self.source, centres[rows], centres, 0.5,
                                                    exclude=rows)
        self.light_code[rows] = np.where(
            self._wall_shadow[self.cell[rows]], LIGHT_NONE,
            np.where(in_module_shadow, LIGHT_SHADOWED, LIGHT_LIT))

    def _program_light(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The program's light at the cells the modules `rows` stand on now (it reads it from
        the cell at every visit): the direction to the source in cell-index coordinates, and
        its dot products with the program's face vectors (`program_face_vectors`)."""
        if self._program_light_table is None:
            col, row = self.grid.col_row(np.arange(self.grid.size))
            source_col, source_row = (v - 1 for v in self.world.light_source)
            towards = np.stack([source_col - col, source_row - row], axis=1).astype(float)
            length = np.linalg.norm(towards, axis=1, keepdims=True)
            direction = np.divide(towards, length, out=np.zeros_like(towards), where=length > 0)
            dots = np.einsum("nfk,nk->nf", program_face_vectors(row % 2 == 1), direction)
            self._program_light_table = direction, dots
        direction, dots = self._program_light_table
        cells = self.cell[rows]
        return direction[cells], dots[cells]

    # --- one time step ----------------------------------------------------------------------

    def step(self, rng: np.random.Generator) -> None:
        self.step_number += 1
        control_step(self, rng)

    def walk_dormant(self, dormant: np.ndarray, rng: np.random.Generator) -> None:
        if dormant.size == 0:
            return
        ctl = self.controller
        picks = ctl.draw_uniform(rng, self.n_modules)
        self.act_in_order(dormant, self._turns(dormant, rng),
                          lambda rows: ctl.dormant_steps(self.view(rows), picks[rows]))

    def move(self, noise: np.ndarray, dormant: np.ndarray, rng: np.random.Generator) -> None:
        """Revival, then the moves: on the lattice a walk is over before anyone revives."""
        ctl = self.controller
        exchanged = np.flatnonzero(self.active)
        if dormant.size:
            self._revive(dormant, rng)
        active = np.flatnonzero(self.active)
        on_cell = self._cell_potential(exchanged) if self.potential_on_cell else None
        draws = self._revisit_draws(noise, rng) if self.revisit else None
        compiled = compiled_offer(ctl)
        # The compiled loop needs every message to arrive (perfect hardware), the light's face
        # dot products from the cells (the program's frame) or no light (the plane's are a
        # matrix product in numpy, whose rounding, and so the faces it ties, depends on the rows
        # computed together: a loop could not give the rounds' bits), and, to revisit, a sweep
        # of cells (revisit with a random order acts again after the last turn).
        if (compiled and isinstance(self.channel, PerfectChannel)
                and (self.program_light or self.source is None)
                and (draws is None or self.program_sweep)):
            self.moved = self._act_compiled(compiled(), active, on_cell, noise, draws, rng)
        else:
            def decide(rows: np.ndarray) -> np.ndarray:
                # with potential_on = "cell", the values left on the cells modules stand on now
                values = self.potential if on_cell is None else on_cell[self.cell]
                return ctl.moves(self.view(rows, values), self.channel, values[rows], noise[rows])

            self.moved = self.act_in_order(active, self._turns(active, rng), decide,
                                           None if draws is None else self._revisit(noise, draws))
        if on_cell is not None:
            self.potential = np.where(self.active, on_cell[self.cell], 0.0)

    def _act_compiled(self, moves, active: np.ndarray, on_cell: np.ndarray | None,
                      noise: np.ndarray, draws: np.ndarray | None, rng: np.random.Generator
                      ) -> int:
        """The moves one module at a time in compiled code (`act_one_at_a_time`), by the
        controller's compiled decision: the same moves as `act_in_order`."""
        if draws is not None:
            order = self._sweep_cells[self.step_number % 4]
        else:
            order = active[np.argsort(self._turns(active, rng))]
        if self.source is not None:
            self._program_light(active)  # builds the table, read by cell
            dots, dots_on_cell = self._program_light_table[1], True
        else:
            dots, dots_on_cell = np.zeros((self.n_modules, 6)), False
        values = self.potential if on_cell is None else on_cell
        return act_one_at_a_time(moves.kernel, moves.rule, order, draws is not None,
                                 self._sweep_rank(), self.cell, self.occupant, self.active,
                                 self.grid.neighbours, self.wall,
                                 values, on_cell is not None, dots, dots_on_cell,
                                 self.light_code, noise, noise[None] if draws is None else draws)

    def _revisit_draws(self, noise: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """(REVISIT_DRAWS, n, k) what a module's visits in the sweep decide with, in turn:
        new draws, as the program draws anew at every visit. Drawn up front (and reused after
        as many visits) so that they do not depend on how the visits are batched into rounds."""
        return np.stack([noise.copy()] + [self.controller.draw_move_noise(rng, self.n_modules)
                                          for _ in range(REVISIT_DRAWS - 1)])

    @staticmethod
    def _revisit(noise: np.ndarray, draws: np.ndarray) -> Callable[[np.ndarray], None]:
        """For `act_in_order`: movers about to act again take their next draws."""
        visits = np.zeros(noise.shape[0], dtype=np.int64)

        def revisit(movers: np.ndarray) -> None:
            visits[movers] += 1
            noise[movers] = draws[visits[movers] % REVISIT_DRAWS, movers]
        return revisit

    def _cell_potential(self, exchanged: np.ndarray) -> np.ndarray:
        """(size,) the potentials left on the cells at the exchange (potential_on = "cell"):
        a module reads the value of the cell it now stands on; cells that held no active
        module hold -0."""
        on_cell = np.full(self.grid.size, -0.0)
        on_cell[self.cell[exchanged]] = self.potential[exchanged]
        return on_cell

    def _revive(self, dormant: np.ndarray, rng: np.random.Generator) -> None:
        """Revival of the dormant modules: all at once, or (revival = "sweep") in the program's
        one in-place sweep, where a module revived earlier in it counts for the next."""
        ctl = self.controller
        if not self.revival_sweep:
            self.active[dormant[ctl.revives(self._revival_view(dormant))]] = True
            return
        waiting, turn = dormant, self._turns(dormant, rng)
        while waiting.size:
            revives = ctl.revives(self._revival_view(waiting))
            settled = settle(self.cell[waiting], turn, ~revives, self.grid.within_two,
                             self._blocking)
            self.active[waiting[settled & revives]] = True
            waiting, turn = waiting[~settled], turn[~settled]

    def _revival_view(self, rows: np.ndarray) -> FaceView:
        """The view revival is decided on: with revival_ignores_first, the program's module
        number 1 is not seen as an active neighbour."""
        view = self.view(rows)
        if self.ignored_in_revival < 0:
            return view
        routing = view._routing
        hidden = routing.neighbour == self.ignored_in_revival
        return dataclasses.replace(
            view, occupied=view.occupied & ~hidden, blocked=view.blocked | hidden,
            _routing=dataclasses.replace(routing, neighbour=np.where(hidden, -1,
                                                                     routing.neighbour)))

    def fall_dormant(self, sleepers: np.ndarray) -> None:
        """Nothing holds a lattice module but its cell."""

    def fail(self, modules: np.ndarray, release_bonds: bool) -> None:
        """A failed module stays in its cell, an obstacle its neighbours see as blocked."""

    def act_in_order(self, modules: np.ndarray, order: np.ndarray,
                     decide: Callable[[np.ndarray], np.ndarray],
                     revisit: Callable[[np.ndarray], None] | None = None) -> int:
        """Let `modules` act one at a time, `modules[i]` at turn `order[i]`; returns how many moved.

        `order` holds distinct turns (a permutation, or sweep ranks). `decide(rows)` returns
        the face each of `rows` moves through (-1: stays), judged on the configuration as it is.
        Each round decides all waiting modules at once and settles every module whose earlier
        waiting modules within two cells all stay and are settled: its decision is then the one
        it would take at its own turn. Settled movers are more than two cells apart and move
        together; the others decide again, on the new configuration, in the next round.
        With `revisit`, see `_act_with_revisits`. The one place the moves are carried out
        outside the compiled loop: a subclass may replace it to act another way (the tests'
        reference acts one module at a time, as the rule is written).
        """
        if revisit is not None:
            return self._act_with_revisits(modules, order, decide, revisit)
        waiting, turn, moved = modules, order, 0
        while waiting.size:
            faces = decide(waiting)
            stays = faces < 0
            settled = settle(self.cell[waiting], turn, stays, self.grid.within_two,
                             self._blocking)
            go = settled & ~stays
            movers = waiting[go]
            target = self.grid.neighbours[self.cell[movers], faces[go]]
            self.occupant[self.cell[movers]] = -1
            self.occupant[target] = movers
            self.cell[movers] = target
            moved += movers.size
            waiting, turn = waiting[~settled], turn[~settled]
        return moved

    def _act_with_revisits(self, modules: np.ndarray, order: np.ndarray,
                           decide: Callable[[np.ndarray], np.ndarray],
                           revisit: Callable[[np.ndarray], None]) -> int:
        """`act_in_order` where a module that moves to a cell later in the program's
        sweep acts again at that cell's turn (`revisit(movers)` told first): one module at a
        time. Rounds are not exact here: a module not yet settled may move, and move again,
        further than the two cells a round's settling looks around it."""
        queue = list(zip(order.tolist(), modules.tolist()))
        heapq.heapify(queue)
        moved = 0
        while queue:
            turn, module = heapq.heappop(queue)
            row = np.array([module])
            face = decide(row)[0]
            if face < 0:
                continue
            target = self.grid.neighbours[self.cell[module], face]
            self.occupant[self.cell[module]] = -1
            self.occupant[target] = module
            self.cell[module] = target
            moved += 1
            if self._sweep_rank()[target] > turn:
                revisit(row)
                heapq.heappush(queue, (int(self._sweep_rank()[target]), module))
        return moved

    # --- what the outside world sees ---------------------------------------------------------

    def contacts(self) -> np.ndarray:
        """(E, 2) pairs of active modules on neighbouring cells."""
        rows = np.flatnonzero(self.active)
        nb = self.view(rows)._routing.neighbour
        pairs = np.stack([np.repeat(rows, 6), nb.ravel()], axis=1)
        return pairs[pairs[:, 1] > pairs[:, 0]]

    def snapshot(self, step: int) -> Snapshot:
        return Snapshot(step=step, positions=self.grid.centres(self.cell),
                        angles=np.zeros(self.n_modules), active=self.active.copy(),
                        potential=self.potential.copy(), light=self.light_code.copy(),
                        contacts=self.contacts(), moves_started=self.moved,
                        moves_completed=self.moved, failed=self.hardware.failed.copy())
