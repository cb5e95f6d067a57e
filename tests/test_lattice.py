"""The hex-lattice substrate: start, walls, light, and the asynchronous movement rule."""

import heapq

import numpy as np
import pytest

from physswarm.scenario import world as worlds
from physswarm.core.geometry import HexGrid
from physswarm.substrates.lattice.substrate import LatticeSubstrate
from physswarm.runner.run import make_substrate
from physswarm.core.view import LIGHT_LIT, LIGHT_NONE, LIGHT_SHADOWED


def substrate(seed=0, **params):
    return make_substrate("lattice", worlds.validate(params), np.random.default_rng(seed))


@pytest.mark.parametrize("R, n", [(2, 17), (3, 33), (4, 61), (5, 89), (6, 129), (7, 179), (8, 235)])
def test_initial_module_counts(R, n):
    assert substrate(R=R).active.sum() == n


def test_neighbour_table_is_symmetric_and_wraps():
    grid = HexGrid(12, 10)
    nb = grid.neighbours
    cells = np.arange(grid.size)
    for k in range(6):
        np.testing.assert_array_equal(nb[nb[cells, k], (k + 3) % 6], cells)
    assert nb[grid.cell(0, 4), 3] == grid.cell(11, 4)  # west of column 0 is the last column
    assert len(set(grid.within_two[grid.cell(5, 5)])) == 18


def test_wall_has_its_opening():
    sub = substrate(wall=True, wall_gap=3, wall_gap_centre=50)
    col, row = sub.grid.col_row(np.flatnonzero(sub.wall))
    assert set(col + 1) == {39, 40, 41, 42, 43}
    assert not set(row + 1) & {49, 50, 51} and {48, 52} <= set(row + 1)
    assert sub.wall.sum() == 5 * 97


def test_dormant_modules_fill_empty_cells_at_rate_q():
    rates = [(~substrate(seed=s, q=0.2).active).sum() / (10000 - 89) for s in range(3)]
    assert np.mean(rates) == pytest.approx(0.2, abs=0.01)


def test_module_shadows_and_wall_shadows():
    sub = substrate(R=0, start=[60, 51], wall=True, wall_x=[39, 43], wall_gap=5)
    sub.sense_light()
    assert sub.light_code[0] == LIGHT_LIT  # straight through the opening
    behind = substrate(R=0, start=[60, 30], wall=True, wall_x=[39, 43], wall_gap=5)
    behind.sense_light()
    assert behind.light_code[0] == LIGHT_NONE
    line = substrate(R=1, start=[60, 51])  # a small hexagon: the far side is in its shadow
    line.sense_light()
    centres = line.grid.centres(line.cell)
    west, east = centres[:, 0].argmin(), centres[:, 0].argmax()
    assert line.light_code[west] == LIGHT_LIT and line.light_code[east] == LIGHT_SHADOWED
    np.testing.assert_allclose(line.light_dir[west], [-1.0, 0.0], atol=1e-12)


class SequentialLattice(LatticeSubstrate):
    """The rule as written: one module at a time, each deciding on the current configuration."""

    def act_in_order(self, modules, order, decide, revisit=None):
        moved = 0
        queue = [(turn, module) for turn, module in zip(order, modules)]
        heapq.heapify(queue)
        while queue:
            turn, module = heapq.heappop(queue)
            row = np.array([module])
            face = decide(row)[0]
            if face >= 0:
                target = self.grid.neighbours[self.cell[module], face]
                assert self.occupant[target] == -1 and not self.wall[target]
                self.occupant[self.cell[module]] = -1
                self.occupant[target] = module
                self.cell[module] = target
                moved += 1
                if revisit is not None and self._sweep_rank()[target] > turn:
                    revisit(row)
                    heapq.heappush(queue, (self._sweep_rank()[target], module))
        return moved


class Vectorised:
    """The controller without its compiled decision: the lattice moves it in numpy rounds."""

    def __init__(self, inner):
        self.inner = inner

    def __getattr__(self, name):
        if name == "compiled_moves":
            raise AttributeError(name)
        return getattr(self.inner, name)


def assert_moves_as_one_at_a_time(world, build_seed, step_seed, steps):
    """The compiled loop (where the world allows it), the rounds and `SequentialLattice` run
    side by side: the same cells, activity and potentials at every step."""
    compiled = make_substrate("lattice", world, np.random.default_rng(build_seed))
    rounds = LatticeSubstrate(world, Vectorised(compiled.controller),
                              np.random.default_rng(build_seed))
    slow = SequentialLattice(world, Vectorised(compiled.controller),
                             np.random.default_rng(build_seed))
    rngs = [np.random.default_rng(step_seed) for _ in range(3)]
    for _ in range(steps):
        for sub, rng in zip((compiled, rounds, slow), rngs):
            sub.step(rng)
        for sub in (compiled, rounds):
            assert sub.moved == slow.moved
            np.testing.assert_array_equal(sub.cell, slow.cell)
            np.testing.assert_array_equal(sub.active, slow.active)
            np.testing.assert_array_equal(sub.potential, slow.potential)
    assert compiled.moved > 0


#: Dormant modules on a 40 x 40 area (about 250 of them at q = 0.2, instead of about 2000 on
#: the whole lattice, which the one-at-a-time loop walks in Python); the unused light and wall
#: keys must fit it.
GROWTH = dict(q=0.2, light=False, R=4, width=40, height=40, start=[20, 20], light_source=[5, 20],
              wall_x=[1, 5], wall_gap_centre=20)


@pytest.mark.parametrize("params", [dict(), GROWTH, dict(wall=True, r=3),
                                    dict(compat="program"),
                                    dict(compat="program", **GROWTH),
                                    dict(compat="program", revisit=False, wall=True),
                                    dict(sweep_order="program", candidate="program"),
                                    dict(sweep_order="program", revisit=True, guard="program_scan")])
def test_rounds_and_the_compiled_loop_give_exactly_the_one_at_a_time_result(params):
    assert_moves_as_one_at_a_time(worlds.validate(params), 7, 8, 60)


def test_revisited_modules_that_move_again_act_in_sweep_order():
    # With the potential on the module, a module the sweep visits again may move again, two
    # cells or more in its step. Rounds once let a module three rows away settle first (here at
    # step 101: module 75 took the cell module 15 reaches at its second visit, two turns
    # earlier in the sweep); the moves must be the one-at-a-time loop's.
    world = worlds.load("light", ["compat=program", 'potential_on="module"'])
    assert_moves_as_one_at_a_time(world, 0, 0, 105)


def test_modules_keep_to_cells_and_out_of_walls():
    sub = substrate(seed=3, wall=True, wall_x=[70, 74], start=[85, 50], q=0.05)
    rng = np.random.default_rng(3)
    n = sub.n_modules
    for _ in range(150):
        sub.step(rng)
        assert np.unique(sub.cell).size == n
        assert not sub.wall[sub.cell].any()
        np.testing.assert_array_equal(sub.occupant[sub.cell], np.arange(n))
        assert (sub.occupant >= 0).sum() == n
