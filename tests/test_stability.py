"""The stability limits on the physics keys (`physswarm.substrates.physics.stability`): combinations beyond them
are refused in one line naming the keys, and each limit is where the physics starts to fail
(measured here on small clusters, with the invariant checker; the limits are bypassed by
building the `World` directly)."""

from __future__ import annotations

import numpy as np
import pytest

from physswarm.core import registry
from physswarm.core import invariants
from physswarm.substrates.physics import stability
from physswarm.scenario import world as worlds
from physswarm.controllers.turing import TuringController
from physswarm.substrates.physics.substrate import PhysicsSubstrate
from physswarm.runner.run import run


@pytest.mark.parametrize("sets, keys", [
    (["bond_stiffness=10000", "break_force=3001"], ["'bond_stiffness'", "'dt'"]),
    (["thrust=100", "damping=0.01", "start=[50,50]"], ["'thrust'", "'damping'", "'dt'"]),
    (["module_radius=0.3"], ["'module_radius'", "'latch_distance'"]),
    (["damping=2"], ["'substeps'", "'move_rounds'"]),
    (["dt=0.1"], ["'bond_stiffness'", "'dt'"]),
    (["latch_distance=1.5", "touch_distance=1.5", "break_force=1000"], ["'latch_distance'"]),
    (["latch_distance=1.35"], ["'latch_distance'"]),
])
def test_combinations_the_substrate_cannot_hold_are_refused_in_one_line(sets, keys):
    with pytest.raises(worlds.WorldError) as info:
        worlds.load("wall_gap3", sets)
    message = str(info.value)
    assert "\n" not in message and all(key in message for key in keys)


def unchecked(name: str, sets=(), **params) -> worlds.World:
    """A world with `params` set past validation (to run beyond the limits)."""
    world = worlds.load(name, list(sets))
    return worlds.World(world.name, {**world.params, **params})


def violations(world: worlds.World, seeds, steps: int) -> int:
    """How many of the runs from `seeds` stop at a violated invariant."""
    count = 0
    for seed in seeds:
        try:
            result = run(world, "physics", seed=seed, steps=steps, progress=False, check=True)
        except MemoryError:  # positions blown up past what the neighbour grid can hold
            count += 1
            continue
        count += result.summary["violation"] is not None
    return count


def test_the_bond_limit_is_where_undamped_bonds_blow_up():
    """Without bond damping (the limit leaves it out) the limit is the measured edge: 10%
    below it every run holds, 50% above it every run breaks its invariants."""
    base = worlds.load("aggregate", ["R=3", "bond_damping=0"]).params
    limit = stability.max_bond_stiffness(base)
    below = unchecked("aggregate", ["R=3"], bond_damping=0.0, bond_stiffness=0.9 * limit,
                      break_force=1e5)
    above = unchecked("aggregate", ["R=3"], bond_damping=0.0, bond_stiffness=1.5 * limit,
                      break_force=1e5)
    assert violations(below, [1, 2, 3], 30) == 0
    assert violations(above, [1, 2, 3], 30) == 3


@pytest.mark.parametrize("sets", [[], ["damping=8"], ["damping=3", "substeps=100"]])
def test_settling_makes_a_head_on_strike_at_the_end_of_a_step_shallow(sets):
    """Two dormant modules walk head on into each other, the walk ending at every point of
    their approach: with the settling substeps the deepest overlap is within the tolerance,
    without them it is not."""
    world = worlds.load("aggregate", sets)
    settle = stability.settle_substeps(world.params)
    deepest = {}
    for substeps in (0, settle):
        depths = []
        for walking in range(4, 30):
            sub = PhysicsSubstrate(world, TuringController(world.params),
                                   np.random.default_rng(0),
                                   layout=(np.array([[10.0, 10.0], [14.0, 10.0]]),
                                           np.zeros(2, bool)))
            sub.walk_target[:] = [[15.0, 10.0], [9.0, 10.0]]  # through each other
            sub.substeps(walking, walkers=np.array([0, 1]))
            sub.substeps(substeps)
            sub.sense_bodies()
            depths.append(1 - np.linalg.norm(sub.positions[0] - sub.positions[1]))
        deepest[substeps] = max(depths)
    assert deepest[0] > invariants.TOLERANCE
    assert deepest[settle] <= invariants.TOLERANCE


def test_below_the_radius_limit_no_module_sees_a_neighbour():
    world = worlds.load("aggregate", ["R=3"])
    least = stability.min_radius(world.params)
    for radius, sees in ((least, True), (0.95 * least, False)):
        small = worlds.World(world.name, {**world.params, "module_radius": radius})
        sub = PhysicsSubstrate(small, TuringController(small.params),
                               np.random.default_rng(0))
        assert sub.sensed.view.occupied.any() == sees
    assert violations(unchecked("aggregate", ["R=3"], module_radius=0.4), [1], 20) == 0


def test_a_bond_latched_as_the_moves_end_is_counted_in_the_settling():
    """Found by the property test: with undamped bonds, a mover stopped at the settling point
    latches at latch_distance and its bond rings into a strike. Counting only a thrust's pull
    (2 thrust / bond_stiffness of stretch) gave 6 settling substeps, and the step ended with
    an overlap past the tolerance; counting the latch (0.3 diameters) gives 15, more than
    this world's round."""
    base = {"width": 20, "height": 20, "start": [10, 10], "light_source": [3, 3], "R": 1.0}
    physics = {"move_rounds": 1, "substeps": 13, "move_timeout": 9,
               "damping": 6.062866266041592, "thrust": 10.556063286183154, "bond_damping": 0.0}
    with pytest.raises(worlds.WorldError, match="take 15 substeps to settle"):
        worlds.validate({**base, **physics})
    world = worlds.World("drawn", {**worlds.validate(base).params, **physics})
    # seed 9: of seeds 0-11, the one whose strike comes within 20 steps on the physics since
    # the gap-filling slots of the ring fix (at step 10); none of them breaks with settle = 15
    rng = np.random.default_rng(9)
    sub = PhysicsSubstrate(world, TuringController(world.params), rng)
    sub.settle = 6
    checker = registry.substrate(sub.name).checker(sub)
    with pytest.raises(invariants.Violation, match="'overlap'"):
        for step in range(1, 21):
            sub.step(rng)
            checker.check(step)


def square(latch: float, stiffness: float) -> PhysicsSubstrate:
    """Four modules round a square (touching, a hair apart), bonds made as the substrate
    latches them, everything else the defaults'."""
    base = worlds.load("aggregate").params
    world = worlds.World("square", {**base, "latch_distance": latch, "touch_distance": 1.05,
                                    "bond_stiffness": stiffness, "break_force": 1e5})
    corners = np.array([[10.0, 10.0], [11.0, 10.0], [11.0, 11.0], [10.0, 11.0]]) * 1.001
    return PhysicsSubstrate(world, TuringController(world.params), np.random.default_rng(0),
                            layout=(corners, np.ones(4, bool)))


def deepest_overlap(sub: PhysicsSubstrate, substeps: int) -> float:
    deepest = 0.0
    for _ in range(substeps):
        sub.substeps(1)
        pos = sub.bodies.state()[0]
        deepest = max(deepest, 1 - min(np.linalg.norm(pos[i] - pos[j]) for i in range(4)
                                       for j in range(i)))
    return deepest


def test_the_loop_limit_is_where_a_square_latches_both_diagonals():
    """Below the limit a square's four sides latch and it rests; past sqrt(2) its diagonals
    latch too, and the two bonds, which cannot rest together, press its sides into each
    other beyond the invariants' tolerance (0.088 diameters at bond_stiffness 380)."""
    below = square(stability.max_latch_distance() - 1e-3, 380.0)
    assert len(below.bonds.keys) == 4 and deepest_overlap(below, 200) < 0.01
    above = square(1.45, 380.0)
    assert len(above.bonds.keys) == 6 and deepest_overlap(above, 200) > invariants.TOLERANCE


def test_the_light_case_breaks_an_invariant_past_the_loop_limit_and_not_below_it():
    """Latch and touch distances 1.5 with break_force 1000 overlap two disks past the
    tolerance within 40 steps in seeds 1 and 4 (at steps 33 and 6; 5 of seeds 0-5 within 60
    steps, measured at 4 solver iterations); just below the limit, neither does."""
    assert violations(unchecked("light", latch_distance=1.5, touch_distance=1.5,
                                break_force=1000.0), [1, 4], 40) == 2
    below = stability.max_latch_distance() - 1e-3
    assert violations(unchecked("light", latch_distance=below, touch_distance=below,
                                break_force=1000.0), [1, 4], 40) == 0
