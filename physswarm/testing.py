"""Pytest helpers for controller authors: fail a test when a controller regressed, or when
its decisions are not local.

    from physswarm.testing import assert_local, assert_no_regression

    def test_my_controller_did_not_get_worse():
        assert_no_regression("tests/baselines/mine-quick.json", controller=MyController)

    def test_my_controller_reads_only_its_faces():
        assert_local(MyController, params={"speed": 0.5})

The baseline comes from ``physswarm regress record --controller mypackage.mine:MyController
--out tests/baselines/mine-quick.json``; the check runs the baseline's suite on its check
seeds (see `physswarm.analysis.regress`) and the assertion lists every regressed row.

Python cannot sandbox a plug-in (it can walk the call stack to the substrate), so what a
controller reads is the author's promise; `assert_local` is how an author tests it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from physswarm.analysis import regress
from physswarm.batch.executor import Executor
from physswarm.batch.store import Store
from physswarm.core import registry
from physswarm.core.contract import PerfectChannel
from physswarm.core.geometry import NEXT_FACE, HexGrid
from physswarm.core.view import FaceView, Memory, routed_view


def controller_name(controller) -> str | None:
    """A controller given as a name (``turing``, ``module:Class``) or as a class."""
    if controller is None or isinstance(controller, str):
        return controller
    return f"{controller.__module__}:{controller.__qualname__}"


def assert_no_regression(baseline: str | Path, controller=None, same_seeds: bool = False,
                         substrates=None, scenarios=None, store: str | Path | None = None,
                         workers: int | None = None) -> regress.Check:
    """Check `controller` (a name or a class importable by its module's name; default the
    baseline's) against `baseline` and raise AssertionError listing what regressed (with
    `same_seeds`: the first run that differs). Runs go into the run store `store` (default
    ``runs/store``: what is stored is never run again). Returns the `regress.Check`."""
    recorded = regress.read_baseline(baseline)
    result = regress.check(recorded, controller=controller_name(controller),
                           same_seeds=same_seeds, substrates=substrates, scenarios=scenarios,
                           store=Store(store) if store is not None else None,
                           executor=Executor(workers=workers), progress=False)
    if result.passed:
        return result
    if same_seeds:
        problem = result.report()
    else:
        problem = (f"{len(result.regressed)} of {len(result.rows)} comparisons "
                   f"{result.words[regress.REGRESSED]}:\n"
                   + regress.table(result.regressed, result.words))
    if result.between_controllers:  # recording this baseline again would overwrite the other's
        advice = (f"{result.comparison_note()}.\nThis baseline is controller "
                  f"'{recorded['controller']}''s; do not record it again for "
                  f"'{result.controller}'. To check '{result.controller}' against its own "
                  f"behaviour, record a baseline of its own once:\n"
                  f"    {regress.own_baseline_command(recorded, result.controller)}")
    else:
        advice = (f"If the change is intended, record the baseline again:\n"
                  f"    {recorded['record_command']}")
    raise AssertionError(
        f"controller '{result.controller}' against the baseline '{baseline}' (recorded "
        f"{recorded['recorded']} with controller '{recorded['controller']}'):\n{problem}\n"
        f"{advice}")


# --- locality ---------------------------------------------------------------------------------

EMPTY, ACTIVE, DORMANT, WALL = range(4)
#: The share of the cells of an arrangement in each state.
STATE_SHARES = (0.4, 0.45, 0.1, 0.05)
#: How far an arrangement reaches beyond the cells kept, and how far those reach.
CHANGED_RING, KEPT_BEYOND_REACH = 4, 2
#: Generator methods a controller may draw with in `assert_local`: where each takes its size.
SIZE_ARGUMENT = {"random": 0, "standard_normal": 0, "integers": 2, "uniform": 2, "normal": 2}
#: Each module's own random stream, per method that is handed a Generator.
DRAW_STREAMS = {"potentials": 0, "goes_dormant": 1}


def assert_local(controller, params: dict | None = None, reach: int = 1,
                 seeds=range(3)) -> None:
    """Check that `controller` (a class, or a name as ``--controller`` takes it) decides from
    its faces alone; raise AssertionError naming the first decision that is not local.

    It builds lattice views of random arrangements of active and dormant modules and walls
    and checks, for each module, that its potential, move, revival, dormant step and dormancy
    (with the same draws: each module's own) do not change when the rows come in another
    order with other routing labels, nor when modules beyond its faces change (for the
    potential: beyond `reach` faces, which a token exchange of k rounds needs to be k, k + 1
    with the program's first-reader rule). A decision read from the row number, the number of
    rows, another row's value or the routing fails. `params` are world keys over the
    controller's defaults. Draws from a method's `rng` must be one row per module."""
    cls = registry.controller_class(controller) if isinstance(controller, str) else controller
    keys = {key: spec.default for key, spec in cls.KEYS.items()} | dict(params or {})
    for seed in seeds:
        check = _Locality(cls, keys, reach, seed, controller_name(controller))
        check.compare(check.reordered, "the rows come in another order, with other labels")
        check.compare(check.changed, "modules more than {reach} face(s) from it change")


class PerModuleDraws:
    """Stands in for a Generator: a draw of shape (n, ...) gives each row its own module's
    draws, so that they go with the module whatever the rows' order."""

    def __init__(self, generators: list[np.random.Generator], method: str):
        self.generators, self.method = generators, method  # method: who draws, for messages

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        if name not in SIZE_ARGUMENT:
            raise AssertionError(f"{self.method} draws with rng.{name}: the locality check "
                                 f"gives each module its own draws only for "
                                 f"{', '.join(SIZE_ARGUMENT)}")

        def draw(*args, size=None, **kwargs):
            args = list(args)
            if size is None and len(args) > SIZE_ARGUMENT[name]:
                size = args.pop(SIZE_ARGUMENT[name])
            shape = (size,) if np.ndim(size) == 0 else tuple(size)
            if size is None or shape[0] != len(self.generators):
                raise AssertionError(f"{self.method} draws rng.{name} of size {size}, not one "
                                     f"row per module ({len(self.generators)} rows)")
            each = shape[1:] or None
            return np.array([getattr(g, name)(*args, size=each, **kwargs)
                             for g in self.generators])
        return draw


class _Arrangement:
    """Modules on cells: a state and a hidden identity (-1: none) per cell, routing labels
    and the order rows are handed in drawn afresh."""

    def __init__(self, state: np.ndarray, ident: np.ndarray, rng: np.random.Generator):
        self.state, self.ident, self.rng = state, ident, rng
        modules = np.flatnonzero(ident >= 0)
        self.label = np.full(state.size, -1)
        self.label[modules] = rng.permutation(modules.size)

    def cells(self, state: int) -> np.ndarray:
        """The cells of the modules in `state`, in a random order."""
        return self.rng.permutation(np.flatnonzero(self.state == state))


class _Locality:
    """One seed's arrangements and each module's own values (by identity)."""

    def __init__(self, cls, params: dict, reach: int, seed: int, name: str):
        self.cls, self.params, self.reach, self.seed, self.name = cls, params, reach, seed, name
        rng = np.random.default_rng(seed)
        radius = reach + KEPT_BEYOND_REACH + CHANGED_RING
        size = 2 * radius + 6
        self.grid = HexGrid(size, size)
        dist = _distances(self.grid, self.grid.cell(size // 2, size // 2), radius + 1)
        inside = dist <= radius
        state = np.where(inside, rng.choice(4, self.grid.size, p=STATE_SHARES), EMPTY)
        ident = _identities(state, 0)
        self.arrangement = _Arrangement(state, ident, rng)
        self.reordered = _Arrangement(state, ident, rng)
        ring = inside & (dist > reach + KEPT_BEYOND_REACH)
        changed = np.where(ring, rng.choice(4, self.grid.size, p=STATE_SHARES), state)
        fresh = _identities(changed, ident.max() + 1)
        self.changed = _Arrangement(changed, np.where(ring, fresh, ident), rng)
        n = int(self.changed.ident.max()) + 1
        controller = cls(params)
        self.potential = rng.uniform(-2.0, 6.0, n)
        self.noise = np.asarray(controller.draw_move_noise(rng, n))
        self.pick = np.asarray(controller.draw_uniform(rng, n))
        angle = rng.uniform(0, 2 * np.pi, n)
        self.light_dir = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        self.light = rng.integers(0, 3, n).astype(np.int8)
        self.rank = rng.permutation(n)

    def view(self, at: _Arrangement, cells: np.ndarray, memory: Memory | None = None
             ) -> FaceView:
        """The lattice view of the modules on `cells`, as a substrate builds it (with their
        `memory`, by routing label)."""
        around = self.grid.neighbours[cells]
        there = at.state[around]
        active = there == ACTIVE
        modules = np.flatnonzero(at.ident >= 0)
        broadcast = np.zeros(modules.size)
        broadcast[at.label[modules]] = self.potential[at.ident[modules]]
        own = at.ident[cells]
        return routed_view(at.label[cells], np.where(active, at.label[around], -1),
                           self.rank[own], broadcast, memory,
                           blocked=(there == WALL) | (there == DORMANT), wall=there == WALL,
                           linked=active & active[:, NEXT_FACE],
                           light_dir=self.light_dir[own], light=self.light[own])

    def draws(self, cells: np.ndarray, at: _Arrangement, method: str) -> PerModuleDraws:
        return PerModuleDraws([np.random.default_rng([self.seed, int(m), DRAW_STREAMS[method]])
                               for m in at.ident[cells]], f"controller '{self.name}': {method}")

    def decisions(self, at: _Arrangement) -> dict[str, dict[int, object]]:
        """Every method's decision, by module identity. A controller that keeps a memory
        starts with an empty one, which its calls fill in this order (the moves read what the
        potentials kept)."""
        ctl, channel = self.cls(self.params), PerfectChannel()
        memory = Memory.of_controller(ctl, int((at.label >= 0).sum()))
        active, dormant = at.cells(ACTIVE), at.cells(DORMANT)
        act, dorm = at.ident[active], at.ident[dormant]
        own = self.potential[act]
        answers = {
            "potentials": (act, ctl.potentials(self.view(at, active, memory), channel,
                                               self.draws(active, at, "potentials"))),
            "moves": (act, ctl.moves(self.view(at, active, memory), channel, own,
                                     self.noise[act])),
            "revives": (dorm, ctl.revives(self.view(at, dormant, memory))),
            "dormant_steps": (dorm, ctl.dormant_steps(self.view(at, dormant, memory),
                                                      self.pick[dorm])),
            "goes_dormant": (act, ctl.goes_dormant(own, self.draws(active, at, "goes_dormant"))),
        }
        return {method: dict(zip(who.tolist(), np.asarray(out).tolist()))
                for method, (who, out) in answers.items()}

    def compare(self, other: _Arrangement, what: str) -> None:
        """Each module's decisions in the first arrangement and in `other`, wherever what it
        may read is the same in both."""
        first, then = self.decisions(self.arrangement), self.decisions(other)
        differs = (self.arrangement.state != other.state) | (self.arrangement.ident != other.ident)
        cell_of = {int(m): c for c, m in enumerate(self.arrangement.ident) if m >= 0}
        for method in first:
            reach = {"potentials": self.reach, "goes_dormant": 0}.get(method, 1)
            near = _within(self.grid, differs, reach)
            for module, decided in first[method].items():
                again = then[method].get(module)
                if module in then[method] and not near[cell_of[module]] and not _same(decided, again):
                    col, row = self.grid.col_row(cell_of[module])
                    raise AssertionError(
                        f"controller '{self.name}': {method} is not local (seed {self.seed}): the "
                        f"module on cell ({col}, {row}) decided {decided!r}, then {again!r} "
                        f"when {what.format(reach=reach)}; a decision may read only the module's faces, its own "
                        f"potential and draws, and what arrives through the channel")


def _same(a, b) -> bool:
    return a == b or (a != a and b != b)  # NaN is NaN


def _identities(state: np.ndarray, first: int) -> np.ndarray:
    """An identity for each module cell (active or dormant), from `first` on; -1 elsewhere."""
    modules = (state == ACTIVE) | (state == DORMANT)
    ident = np.full(state.size, -1)
    ident[modules] = first + np.arange(modules.sum())
    return ident


def _distances(grid: HexGrid, cell: int, upto: int) -> np.ndarray:
    """Hex distance of every cell from `cell`, capped at `upto`."""
    dist = np.full(grid.size, upto)
    dist[cell] = 0
    frontier = np.array([cell])
    for d in range(1, upto):
        frontier = np.unique(grid.neighbours[frontier])
        frontier = frontier[dist[frontier] > d]
        dist[frontier] = d
    return dist


def _within(grid: HexGrid, cells: np.ndarray, reach: int) -> np.ndarray:
    """The cells within `reach` faces of any of `cells` (a mask)."""
    for _ in range(reach):
        cells = cells | cells[grid.neighbours].any(axis=1)
    return cells
