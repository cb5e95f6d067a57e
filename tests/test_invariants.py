"""The invariant checker (`physswarm run --check`): each invariant caught on a state broken on
purpose, named with its step and module; a run stopped by a violation writes what it did."""

from __future__ import annotations

import json

import numpy as np
import pytest

from physswarm.core import registry
from physswarm.cli import main as cli
from physswarm.cli.run import VIOLATION_STATUS
from physswarm.core import invariants
from physswarm.core.metrics import read_metrics
from physswarm.scenario import world as worlds
from physswarm.controllers.turing import TuringController
from physswarm.runner.run import make_substrate, run


def built(substrate: str, world: str = "aggregate", sets=()):
    sub = make_substrate(substrate, worlds.load(world, list(sets)), np.random.default_rng(1))
    checker = registry.substrate(sub.name).checker(sub)
    checker.check(0)  # the start holds every invariant
    return sub, checker


def caught(checker, step=7) -> invariants.Violation:
    with pytest.raises(invariants.Violation) as info:
        checker.check(step)
    message = str(info.value)
    assert "\n" not in message and f"step {step}, module {info.value.module}" in message
    return info.value


def physics_with(change):
    """A physics substrate after one control step, then `change(sub)` applied to it."""
    sub, checker = built("physics", sets=["wall=true", "R=3", "start=[30, 50]"])
    sub.step(np.random.default_rng(2))
    checker.check(1)
    change(sub)
    return checker


def test_physics_state_that_is_not_finite():
    def nan_velocity(sub):
        sub.velocities[5] = [np.nan, 0.0]

    violation = caught(physics_with(nan_velocity))
    assert (violation.invariant, violation.module) == ("finite state", 5)


def test_physics_module_outside_the_arena_or_in_a_wall():
    def escape(sub):
        sub.positions[3] = [-3.0, 10.0]

    def into_wall(sub):
        x0, y0, x1, y1 = sub.geo.walls[0]
        sub.positions[4] = [(x0 + x1) / 2, (y0 + y1) / 2]

    violation = caught(physics_with(escape))
    assert (violation.invariant, violation.module) == ("inside the arena", 3)
    violation = caught(physics_with(into_wall))
    assert (violation.invariant, violation.module) == ("outside the walls", 4)


def test_physics_overlap():
    def squeeze(sub):  # module 1 moved 10% of a diameter into module 0
        sub.positions[1] = sub.positions[0] + [0.9, 0.0]

    def just_within(sub):  # 4.9%: allowed
        sub.positions[1] = sub.positions[0] + [1 - 0.049, 0.0]

    violation = caught(physics_with(squeeze))
    assert violation.invariant == "overlap" and "0.1 diameters" in violation.detail
    physics_with(just_within).check(2)


def test_physics_bond_past_its_break_length():
    from physswarm.substrates.physics.substrate import PhysicsSubstrate

    world = worlds.load("aggregate")
    sub = PhysicsSubstrate(world, TuringController(world.params),
                           np.random.default_rng(0),
                           layout=(np.array([[10.0, 10.0], [10.0, 11.0]]), np.ones(2, bool)))
    checker = registry.substrate(sub.name).checker(sub)
    checker.check(0)
    assert sub.bonds.pairs.tolist() == [[0, 1]]
    limit = sub.bonds.rest + sub.bonds.break_force / sub.bonds.stiffness
    sub.positions[1] = sub.positions[0] + [0.0, limit * 1.01]
    violation = caught(checker)
    assert (violation.invariant, violation.module) == ("bond length", 0)


def test_physics_module_counted_once():
    def dormant_mover(sub):
        sub.active[6] = False
        sub.moves.moving[6] = True

    violation = caught(physics_with(dormant_mover))
    assert (violation.invariant, violation.module) == ("counted once", 6)


def test_lattice_invariants():
    sub, checker = built("lattice", sets=["wall=true", "R=3", "start=[30, 50]"])
    sub.step(np.random.default_rng(2))
    checker.check(1)
    # two modules on one cell
    sub.cell[2] = sub.cell[1]
    assert caught(checker).invariant == "overlap"
    sub, checker = built("lattice", sets=["wall=true", "R=3", "start=[30, 50]"])
    wall_cell = np.flatnonzero(sub.wall)[0]
    sub.occupant[sub.cell[0]] = -1
    sub.cell[0] = wall_cell
    sub.occupant[wall_cell] = 0
    violation = caught(checker)
    assert (violation.invariant, violation.module) == ("outside the walls", 0)
    sub, checker = built("lattice", sets=["R=3"])
    free = np.flatnonzero(sub.occupant < 0)[0]
    sub.occupant[free] = 4  # a stale copy of module 4
    violation = caught(checker)
    assert (violation.invariant, violation.module) == ("counted once", 4)
    sub, checker = built("lattice", sets=["R=3"])
    sub.potential[8] = np.inf
    assert caught(checker).invariant == "finite state"


def test_bundled_worlds_hold_their_invariants_for_a_while():
    for substrate in ("lattice", "physics"):
        for name in ("light", "growth", "wall_gap3"):
            result = run(worlds.load(name), substrate, seed=3, steps=30, progress=False,
                         check=True)
            assert result.summary["violation"] is None


def test_a_violation_stops_the_run_writes_what_was_done_and_exits_3(tmp_path, monkeypatch,
                                                                    capsys):
    from physswarm.substrates.physics.substrate import PhysicsSubstrate

    step = PhysicsSubstrate.step
    calls = []

    def breaks_at_the_fourth(self, rng):
        step(self, rng)
        calls.append(1)
        if len(calls) == 4:
            self.positions[9] = [np.nan, np.nan]

    monkeypatch.setattr(PhysicsSubstrate, "step", breaks_at_the_fourth)
    out = tmp_path / "run"
    assert cli.main(["run", "light", "--steps", "50", "--check", "--quiet", "--out",
                     str(out)]) == VIOLATION_STATUS
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "invariant 'finite state' violated at step 4, module 9" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps_run"] == 3 and summary["violation"].startswith("invariant 'finite")
    assert [r["step"] for r in read_metrics(out / "metrics.csv")] == [0, 1, 2, 3]
