"""Property test: any world keys, across their allowed ranges and a little beyond, on both
substrates, either run physically (every invariant holds after every control step, no NaN, no
traceback) or are refused in one line naming the keys.

Worlds are small (at most a 40 x 40 lattice, a few hundred modules) and runs short, so that
the examples (a fixed sequence: derandomized) take about a minute.
"""

from __future__ import annotations

import math
import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from physswarm.scenario import world as worlds
from physswarm.runner.run import run



def spread(default: float, octaves: int) -> st.SearchStrategy[float]:
    """`default` times 2 to a power in [-octaves, octaves], in tenths of an octave."""
    return st.integers(-10 * octaves, 10 * octaves).map(lambda e: default * 2.0 ** (e / 10))


def cell(limit: int) -> st.SearchStrategy[list[int]]:
    """[x, y], mostly inside a lattice of `limit` cells a side, sometimes just outside."""
    return st.lists(st.integers(0, limit + 1), min_size=2, max_size=2)


def mostly(inside: st.SearchStrategy, beyond: st.SearchStrategy) -> st.SearchStrategy:
    """Nine draws in ten from `inside`, one from `beyond`."""
    return st.integers(0, 9).flatmap(lambda i: beyond if i == 0 else inside)


def physics_keys(per_round: int) -> dict[str, st.SearchStrategy]:
    """The physics keys, mostly in their ranges (where many combinations still break a
    stability limit), sometimes beyond them."""
    return {
        "module_radius": mostly(st.floats(0.48, 0.5), st.floats(0.28, 0.55)),
        "damping": mostly(spread(4.0, 3), st.floats(-1, 60)),
        "thrust": mostly(spread(16.0, 2), st.floats(-1, 120)),
        "dt": mostly(spread(0.04, 1), st.floats(0, 0.15)),
        "move_timeout": mostly(st.integers(1, per_round - 1), st.integers(per_round, per_round + 2)),
        "solver_iterations": mostly(st.integers(2, 60), st.integers(0, 210)),
        "bond_stiffness": mostly(spread(200.0, 2), st.floats(0, 11000)),
        "bond_damping": mostly(spread(10.0, 4) | st.just(0.0), st.floats(-1, 1100)),
        "break_force": mostly(spread(120.0, 3), st.floats(0, 1.1e5)),
        "latch_distance": mostly(st.floats(1.2, 1.5), st.floats(0.95, 1.6)),
        "touch_distance": mostly(st.floats(1.05, 1.2), st.floats(0.95, 1.6)),
    }


def hardware_keys() -> dict[str, st.SearchStrategy]:
    """The imperfect-hardware keys, mostly in their ranges, sometimes just beyond them."""
    probability = mostly(st.floats(0, 1), st.floats(-0.05, 1.05))
    return {
        "msg_success_rate": probability, "face_miss_rate": probability,
        "face_phantom_rate": probability, "light_flip_rate": probability,
        "skip_rate": probability, "failure_rate": mostly(st.floats(0, 0.2), st.floats(-0.05, 1.05)),
        "light_noise": mostly(st.floats(0, 180), st.floats(-1, 200)),
        "thrust_factor_sd": mostly(st.floats(0, 1), st.floats(-0.05, 1.05)),
        "thrust_bias": mostly(st.floats(0, 90), st.floats(-1, 100)),
        "thrust_noise": mostly(st.floats(0, 180), st.floats(-1, 200)),
        "failure_cap": st.integers(-2, 20),
        "failed_bonds": st.sampled_from(["release", "keep", "other"]),
    }


@st.composite
def world_keys(draw) -> dict:
    """Raw world keys: each one drawn (or left to its default) across its range and a little
    beyond it."""
    size = draw(st.sampled_from([8, 10, 12, 16, 20, 30, 40]))
    rounds_per_step = draw(st.integers(1, 3))
    per_round = draw(st.integers(2, 40))
    keys = {
        "width": st.just(size), "height": st.sampled_from([size, size + 1, 10, 20]),
        "R": st.floats(-0.5, 4.5), "start": cell(size), "q": st.floats(-0.05, 0.3),
        "p": st.floats(-1, 1100), "l": st.floats(0, 1100), "r": st.floats(-1, 1100),
        "w": st.floats(-0.05, 1.05), "X": st.integers(0, 66), "rounds": st.integers(0, 60),
        "exchange": st.sampled_from(["clean", "program", "other"]),
        "guard": st.sampled_from(["every", "program", "none"]),
        "dormancy": st.sampled_from(["fixed", "random", "never"]),
        "dormancy_range": st.lists(st.integers(-1100, 1100), min_size=2, max_size=2),
        "shadow_transmission": st.floats(-0.05, 1.05),
        "light": st.booleans(), "light_source": cell(size),
        "wall": st.booleans(), "wall_x": st.lists(st.integers(0, size + 1), min_size=2, max_size=2),
        "wall_gap": st.integers(0, size), "wall_gap_centre": st.integers(0, size + 1),
        "substeps": st.just(rounds_per_step * per_round), "move_rounds": st.just(rounds_per_step),
        **physics_keys(per_round), **hardware_keys(), "steps": st.integers(0, 8),
        "stop_at_light": st.booleans(),
    }
    chosen = draw(st.sets(st.sampled_from(sorted(keys)), max_size=len(keys)))
    return {key: draw(keys[key]) for key in sorted(chosen)}


@st.composite
def physics_world(draw) -> dict:
    """A small cluster, with or without a wall and dormant modules, and every physics key
    drawn with probability 3/4."""
    move_rounds = draw(st.integers(1, 3))
    per_round = draw(st.integers(4, 40))
    raw = {"R": draw(st.floats(1, 4)), "q": draw(st.sampled_from([0.0, 0.1, 0.2])),
           "wall": draw(st.booleans()), "wall_x": [14, 16], "wall_gap_centre": 10,
           "substeps": move_rounds * per_round, "move_rounds": move_rounds,
           "move_timeout": max(1, per_round * 3 // 4)}
    for key, values in physics_keys(per_round).items():
        if draw(st.integers(0, 3)):
            raw[key] = draw(values)
    return raw


KEY_NAMED = re.compile(r"'(\w+)'")
SETTINGS = dict(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def runs_physically_or_is_refused_in_one_line(raw: dict, substrate: str, seed: int) -> None:
    # small worlds only: the defaults for width and height (100) would not be
    raw = {"width": 20, "height": 20, "start": [10, 10], "light_source": [3, 3], "steps": 6,
           **raw}
    try:
        world = worlds.validate(raw, "drawn")
    except worlds.WorldError as exc:
        message = str(exc)
        assert "\n" not in message
        named = set(KEY_NAMED.findall(message))
        event(f"refused: {sorted(named & set(worlds.schema()))}")
        assert named & set(worlds.schema()), message
        return
    event(f"ran on {substrate}")
    result = run(world, substrate, seed=seed, progress=False, check=True)
    summary = result.summary
    assert summary["violation"] is None, summary["violation"]
    assert summary["steps_run"] == len(result.rows) - 1 <= world.steps
    for row in result.rows:
        assert all(math.isfinite(v) for v in row.values() if isinstance(v, float)), row
    assert np.isfinite([summary["modules_initial"], summary["active_final"]]).all()


@pytest.mark.filterwarnings("error::RuntimeWarning")  # an overflow or a NaN in numpy fails
@settings(max_examples=600, **SETTINGS)
@given(raw=world_keys(), substrate=st.sampled_from(["lattice", "physics"]),
       seed=st.integers(0, 1000))
def test_any_world_runs_physically_or_is_refused_in_one_line(raw, substrate, seed):
    runs_physically_or_is_refused_in_one_line(raw, substrate, seed)


@pytest.mark.filterwarnings("error::RuntimeWarning")
@settings(max_examples=600, **SETTINGS)
@given(raw=physics_world(), seed=st.integers(0, 1000))
def test_physics_keys_run_physically_or_are_refused_in_one_line(raw, seed):
    runs_physically_or_is_refused_in_one_line(raw, "physics", seed)


#: Examples of the square-packed cluster below, and the time they take: about 15 s of one
#: core (a few tenths of a second each); PHYSSWARM_PROPERTY_EXAMPLES=N draws N instead.
LOOP_EXAMPLES = int(os.environ.get("PHYSSWARM_PROPERTY_EXAMPLES", 60))


def square_packed(world: worlds.World, side: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(positions, active) of `side` x `side` active modules in touching squares, near the
    middle of `world`: every loop of four a square, whose diagonals are the shortest a loop
    of four touching modules has (a latch distance that reaches them latches both)."""
    contact = 2 * world.params["module_radius"]
    width, height = world.extent
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)
    return grid * contact + [width / 2 - side / 2, height / 2 - side / 2], np.ones(side ** 2, bool)


@st.composite
def bonds_world(draw) -> dict:
    """Every physics key: the bonds' (latch and touch distances, stiffness, damping, break
    force) always, across their ranges; each other one with probability 1/3, as
    `physics_keys` draws it (the defaults' 30 substeps a round)."""
    latch = draw(st.floats(1.0, 1.5))
    raw = {"latch_distance": latch, "touch_distance": draw(st.floats(1.0, latch)),
           "bond_stiffness": draw(spread(200.0, 1)),
           "bond_damping": draw(spread(10.0, 3) | st.just(0.0)),
           "break_force": draw(spread(1000.0, 3))}
    for key, values in physics_keys(30).items():
        if key not in raw and draw(st.integers(0, 2)) == 0:
            raw[key] = draw(values)
    return raw


@pytest.mark.filterwarnings("error::RuntimeWarning")
@settings(max_examples=LOOP_EXAMPLES, **SETTINGS)
@given(raw=bonds_world(), seed=st.integers(0, 1000))
def test_accepted_physics_keys_hold_a_cluster_of_squares(raw, seed):
    """Every physics key drawn, on a start the lattice never gives: accepted keys keep every
    invariant for 4 control steps, or are refused in one line naming the keys."""
    from physswarm.controllers.turing import TuringController
    from physswarm.core import registry
    from physswarm.substrates.physics.substrate import PhysicsSubstrate

    raw = {"width": 20, "height": 20, "start": [10, 10], "light_source": [3, 3], **raw}
    try:
        world = worlds.validate(raw, "drawn")
    except worlds.WorldError as exc:
        assert "\n" not in str(exc) and set(KEY_NAMED.findall(str(exc))) & set(worlds.schema())
        return
    rng = np.random.default_rng(seed)
    sub = PhysicsSubstrate(world, TuringController(world.params), rng,
                           layout=square_packed(world))
    checker = registry.substrate("physics").checker(sub)
    for step in range(1, 5):
        sub.step(rng)
        checker.check(step)


def test_every_physics_key_is_drawn():
    from physswarm.substrates.physics.backend import KEYS

    drawn = set(physics_keys(10)) | {"substeps", "move_rounds"}  # physics_world's own
    assert drawn == set(KEYS)


def test_every_hardware_key_is_drawn():
    from physswarm.hardware import imperfect as hardware

    assert set(hardware_keys()) == set(hardware.KEYS)
