"""The wall-gap scenarios on the physics substrate: a reduced group passes the opening, over five
seeds (the full-size check is opt-in, PHYSSWARM_SLOW=1). In a file of its own so that it runs
beside the other physics scenarios (tests/test_physics_scenarios.py), not after them."""

from __future__ import annotations

import os

import pytest

from physics_runs import SEEDS, run_checked as _run

WALL_NEAR = ["wall_x=[62, 66]", "light_source=[48, 51]", "guard=every"]


@pytest.mark.parametrize("world,R,steps", [("wall_gap5", 3, 4000), ("wall_gap3", 4, 6000)])
def test_reduced_group_passes_the_wall_opening(world, R, steps):
    reached = 0
    for seed in SEEDS:
        result, watch = _run(world, WALL_NEAR + [f"R={R}"], seed, steps=steps)
        assert watch.in_wall == 0
        if result.summary["steps_to_light"] is not None and watch.reached_by_main:
            reached += 1
    assert reached >= 3


@pytest.mark.skipif(not os.environ.get("PHYSSWARM_SLOW"),
                    reason="full size, about 8 minutes: set PHYSSWARM_SLOW=1 to run")
@pytest.mark.parametrize("world", ["wall_gap5", "wall_gap3"])
def test_group_passes_the_wall_opening(world):
    """Full size (89 modules, 10,000 control steps at most): a reduced arena would change how
    the group meets the wall, which is what this checks."""
    reached = 0
    for seed in SEEDS:
        result, watch = _run(world, ["guard=every"], seed, steps=10000)
        assert watch.in_wall == 0
        if result.summary["steps_to_light"] is not None and watch.reached_by_main:
            reached += 1
    assert reached >= 3
