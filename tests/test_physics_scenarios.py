"""The paper's scenarios on the physics substrate: statistical checks over five seeds.

Sizes and step limits are reduced where a full run would make the suite slow (each test says
how); the full-size figures are measured by ``python -m physswarm.substrates.physics.benchmark`` and reported.
The heaviest checks are opt-in (PHYSSWARM_SLOW=1), each beside a cheaper one of the same mechanism.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from physswarm.core import metrics
from physics_runs import SEEDS, run_checked as _run


def slow(minutes: str):
    return pytest.mark.skipif(not os.environ.get("PHYSSWARM_SLOW"),
                              reason=f"about {minutes} minutes: set PHYSSWARM_SLOW=1 to run")


@pytest.mark.parametrize("seed", SEEDS)
def test_no_light_group_stays_one_and_round(seed):
    """p = 8, r = 0, R = 5 (89 modules), 300 control steps: full size."""
    result, watch = _run("aggregate", ["r=0", "p=8", "R=5", "guard=every"], seed, steps=300)
    assert result.summary["steps_run"] == 300
    assert all(len(g) == 1 for g in watch.groups)
    assert max(abs(s - watch.shape[0]) for s in watch.shape) <= 0.15
    assert max(watch.overlap) <= 0.05
    assert not watch.nan
    assert sum(r["moves"] for r in result.rows) > 300  # it is not standing still


# Reduced light case: 33 modules (R = 3) and the light 30 cells away instead of 59. Rigid disks
# need the link-aware guard at every neighbour count (see the physics module docs).
LIGHT_NEAR = ["R=3", "light_source=[50, 51]", "guard=every"]


@pytest.fixture(scope="module")
def near_light_runs():
    """The p = 8 runs to the near light, 3000 control steps at most, seeds 1-5 (shared)."""
    return [_run("light", LIGHT_NEAR, seed, steps=3000) for seed in SEEDS]


def test_light_is_reached_by_the_main_group_which_holds_together(near_light_runs):
    reached = 0
    for result, watch in near_light_runs:
        s = result.summary
        if s["steps_to_light"] is not None and watch.reached_by_main:
            reached += 1
            sizes = watch.groups[-1]
            assert sizes[0] >= 0.9 * s["active_final"]
            assert s["shape_index_mean"] <= 1.6
    assert reached >= 4


def test_p0_spreads_more_than_p8_in_the_light(near_light_runs):
    """R = 3, 200 control steps towards the near light (not stopping there). The p = 8 figure
    is read from the shared runs' first 200 steps: the same run as one of 200 steps, since the
    mean stops at the light either way (metrics.summary)."""
    shape = {0: [_run("light", LIGHT_NEAR + ["p=0"], seed, steps=200, stop=False)[0]
                 .summary["shape_index_mean"] for seed in SEEDS],
             8: [metrics.summary(result.rows[:201])["shape_index_mean"]
                 for result, _ in near_light_runs]}
    assert np.mean(shape[0]) > np.mean(shape[8])
    assert sum(a > b for a, b in zip(shape[0], shape[8])) >= 4


def _groups_of_17_reach_the_light_as_one(seeds, at_least, median_bound):
    """Such a group opens into rings that no module could leave or fill, and froze (none of
    seeds 1-5 got there before the fix). A run that reaches the light never stood still for
    100 steps on the way."""
    steps = []
    for seed in seeds:
        s = _run("light", ["R=2"], seed, steps=3000)[0].summary
        if s["steps_to_light"] is not None and s["groups_final"] == 1:
            steps.append(s["steps_to_light"])
            assert s["longest_stall"] < 100
    assert len(steps) >= at_least
    assert np.median(steps) <= median_bound


def test_a_group_of_17_reaches_the_light_as_one_on_three_seeds():
    """R = 2 (17 modules), full size, seeds 1-3: all three get there. Before the fix no seed
    did (each froze after step 252-617, far from the light), so each seed alone shows the
    freeze; a light 30 cells away would not (reached at step 398-489, measured). The opt-in
    check below adds seeds 4 and 5 and the bound on their median."""
    _groups_of_17_reach_the_light_as_one([1, 2, 3], 3, 1700)


@slow("1")
def test_a_group_of_17_reaches_the_light_as_one():
    """R = 2 (17 modules, the paper's smallest group in Table 1), full size, 3000 control steps
    at most, seeds 1-5: at least 4 get there as one group; the median bound is about twice
    the R = 3 median on disks (docs/explanation/continuous-substrate.md)."""
    _groups_of_17_reach_the_light_as_one(SEEDS, 4, 1700)


# Reduced walls: the wall 14 cells from the start instead of 36, the light 14 cells beyond it.
# R = 3 (33 modules) at the 5-wide opening; R = 4 (61) at the 3-wide one, where a group of 33
# stalls in 2 of 5 seeds within 8000 steps (measured): the full-size runs are the test below.
# A 40 x 40 lattice's area instead of 100 x 100; the unused light and wall keys must fit it.
SMALL = ["width=40", "height=40", "start=[20, 20]", "light_source=[5, 20]", "wall_x=[1, 5]",
         "wall_gap_centre=20"]


@pytest.mark.parametrize("seed", SEEDS)
def test_growth_absorbs_dormant_modules(seed):
    """q = 0.1 on the small area (about 150 dormant modules), 150 control steps."""
    result, _ = _run("growth", SMALL, seed, steps=150)
    assert result.rows[-1]["active"] > result.rows[0]["active"] + 5


REPLICATION = ["dormancy=random", "w=0.4", "q=0.2"]


def _large_groups_at_300(seed) -> int:
    result, watch = _run("growth", SMALL + REPLICATION, seed, steps=300)
    return int((watch.groups[-1] > 3).sum())


def test_replication_splits_on_seeds_that_split():
    """Random dormancy threshold, w = 0.4 (the replication world's), q = 0.2 on the small area,
    300 control steps, seeds 3 and 7: each ends with at least two groups of more than three
    modules (three each, measured). With the paper's w = 0.2, where no group splits, both end
    with one. The opt-in check below adds the rate over eight seeds."""
    assert [_large_groups_at_300(seed) >= 2 for seed in (3, 7)] == [True, True]


@slow("2")
def test_replication_splits_into_several_groups():
    """As above, at least two groups of more than three modules in at least 3 of 8 seeds.
    Measured over seeds 1-12 such splits come in about half the seeds (7 of 12 before the
    settling substeps, 6 of 12 with them; 6 of seeds 1-8 now); a substrate that hardly splits
    (as before revival was checked after the dormant walk: 1 of 5 at 600 steps full size)
    fails this."""
    assert sum(_large_groups_at_300(seed) >= 2 for seed in range(1, 9)) >= 3
