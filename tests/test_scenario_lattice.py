"""Controller regression on the lattice: the paper's scenarios, several fixed seeds each.

Each check compares against a figure that a broken force rule or potential misses by far: on
these seeds the standard case reaches the light in ~600-1100 steps with shape index ~1.05,
p = 0 in ~260 steps with ~1.6, p = 16 in ~3600-4000 steps. The heaviest are opt-in
(PHYSSWARM_SLOW=1), each beside a cheaper check of the same thing.
"""

import math
import os

import numpy as np
import pytest

from physswarm.scenario import world as worlds
from physswarm.runner.run import run

SEEDS = range(5)
SLOW = pytest.mark.skipif(not os.environ.get("PHYSSWARM_SLOW"),
                          reason="about a minute: set PHYSSWARM_SLOW=1 to run")


def runs(name, *overrides, steps=None, seeds=SEEDS):
    """The runs, with the invariant checker on: none may fail."""
    world = worlds.load(name, list(overrides))
    results = [run(world, substrate="lattice", seed=s, steps=steps, progress=False, check=True)
               for s in seeds]
    assert not [r.summary["violation"] for r in results if r.summary["violation"]]
    return results


@pytest.fixture(scope="module")
def light_runs():
    return {p: [r.summary for r in runs("light", f"p={p}")] for p in (0, 8)}


def test_standard_case_reaches_the_light_as_one_round_group(light_runs):
    standard = light_runs[8]
    steps = [s["steps_to_light"] for s in standard]
    assert all(s is not None for s in steps)
    assert 500 <= np.median(steps) <= 2500  # paper: one run, 1738
    assert all(s["shape_index_mean"] < 1.2 for s in standard)
    assert all(s["active_final"] == s["modules_initial"] for s in standard)


def test_without_potential_attraction_faster_and_ragged(light_runs):
    p0, p8 = light_runs[0], light_runs[8]
    assert np.median([s["steps_to_light"] for s in p0]) < 0.6 * np.median([s["steps_to_light"] for s in p8])
    assert min(s["shape_index_mean"] for s in p0) > max(s["shape_index_mean"] for s in p8) + 0.2


def test_stronger_potential_attraction_is_slower(light_runs):
    """The median of the p = 16 runs' steps to the light is above 1.5 times the p = 8 one
    exactly when at most 2 of the 5 have reached it by that step: so the runs stop there
    (about 1500 steps instead of 3600-4000), and no more are run once 3 have not reached it.
    The opt-in check below adds that every p = 16 run gets there."""
    bound = math.floor(1.5 * np.median([s["steps_to_light"] for s in light_runs[8]]))
    p16 = []
    for seed in SEEDS:
        if sum(s is None for s in p16) == 3:
            break
        p16.append(runs("light", "p=16", steps=bound, seeds=[seed])[0].summary["steps_to_light"])
    assert sum(s is not None for s in p16) <= 2, (bound, p16)


@SLOW
def test_stronger_potential_attraction_is_slower_and_gets_there(light_runs):
    p8 = [s["steps_to_light"] for s in light_runs[8]]
    p16 = [r.summary["steps_to_light"] for r in runs("light", "p=16")]
    assert all(s is not None for s in p16)
    assert np.median(p16) > 1.5 * np.median(p8)


def test_fig6_potential_keeps_the_group_round_without_light():
    at_200 = {p: [r.rows[-1] for r in runs("aggregate", f"p={p}")] for p in (0, 8)}
    assert all(r["step"] == 200 and r["groups"] == 1 for r in at_200[8])
    shape8 = [r["shape_index"] for r in at_200[8]]
    shape0 = [r["shape_index"] for r in at_200[0]]
    assert max(shape8) < 1.1 and min(shape0) > max(shape8) + 0.15


def test_growth_absorbs_dormant_modules():
    for result in runs("growth", steps=300):
        active = [r["active"] for r in result.rows]
        assert active[-1] > 1.6 * active[0]
        assert result.rows[-1]["groups"] == 1
        total = np.array([r["active"] + r["dormant"] for r in result.rows])
        assert (total == total[0]).all()  # nobody appears or vanishes


def _replication_splits(seeds, steps, at_least):
    results = runs("replication", steps=steps, seeds=seeds)
    split = [r.summary["large_groups_final"] >= 2 for r in results]
    assert sum(split) >= at_least
    assert all(r.summary["active_final"] > 2 * r.summary["modules_initial"] for r in results)


def test_replication_splits_early_on_two_seeds():
    """Seeds 0 and 1, 800 steps: both have split and more than doubled (from step 500 on,
    measured; seeds 2-4 split later). With the paper's w = 0.2 neither splits. The opt-in
    check below adds the full 1500 steps and seeds 2-4."""
    _replication_splits([0, 1], 800, 2)


@SLOW
def test_replication_splits_into_several_groups():
    _replication_splits(SEEDS, None, 4)


def _wall_gap3_is_passed(seeds):
    results = runs("wall_gap3", seeds=seeds)
    assert all(r.summary["steps_to_light"] is not None for r in results)  # paper: 2522 steps
    assert all(r.summary["active_final"] == 89 for r in results)


def test_narrow_wall_gap_is_passed_on_two_seeds():
    """Seeds 0 and 1 (the light at step 1715 and 1446 of the wall 14 cells nearer, measured:
    a nearer wall costs as much, since the group squeezes through either way). The opt-in
    check below adds seeds 2-4."""
    _wall_gap3_is_passed([0, 1])


@SLOW
def test_narrow_wall_gap_is_passed():
    _wall_gap3_is_passed(SEEDS)
