"""The wall-gap scenarios on the physics substrate: a reduced group passes the opening (the
5-wide one over five seeds, the 3-wide one on two; five seeds and the full size are opt-in,
PHYSSWARM_SLOW=1). In a file of its own so that it runs beside the other physics scenarios
(tests/test_physics_scenarios.py), not after them."""

from __future__ import annotations

import os

import pytest

from physics_runs import SEEDS, run_checked as _run

WALL_NEAR = ["wall_x=[62, 66]", "light_source=[48, 51]", "guard=every"]


SLOW = pytest.mark.skipif(not os.environ.get("PHYSSWARM_SLOW"),
                          reason="about 1.5 minutes: set PHYSSWARM_SLOW=1 to run")


def _passes(world, R, steps, seeds) -> int:
    """How many of `seeds` take the group to the light, its largest part first; no module ever
    inside the wall."""
    reached = 0
    for seed in seeds:
        result, watch = _run(world, WALL_NEAR + [f"R={R}"], seed, steps=steps)
        assert watch.in_wall == 0
        if result.summary["steps_to_light"] is not None and watch.reached_by_main:
            reached += 1
    return reached


def test_reduced_group_passes_the_5_wide_opening():
    """R = 3 (33 modules), 4000 control steps at most, seeds 1-5: at least 3 get through."""
    assert _passes("wall_gap5", 3, 4000, SEEDS) >= 3


def test_reduced_group_passes_the_3_wide_opening_on_two_seeds():
    """R = 4 (61 modules) at the 3-wide opening, seeds 3 and 5 (their largest part at the light
    by step 1219 and 1540, measured), 2500 control steps at most: both get through. The opt-in
    check below adds the rate over five seeds (seeds 1, 3 and 5 get through, 2 and 4 reach
    the light with a part that split off)."""
    assert _passes("wall_gap3", 4, 2500, [3, 5]) == 2


@SLOW
def test_reduced_group_passes_the_3_wide_opening():
    """As above, 6000 control steps at most, seeds 1-5: at least 3 get through."""
    assert _passes("wall_gap3", 4, 6000, SEEDS) >= 3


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
