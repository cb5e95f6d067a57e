"""The paper's scenarios on the physics substrate: statistical checks over five seeds.

Sizes and step limits are reduced where a full run would make the suite slow (each test says
how); the full-size figures are measured by ``python -m physswarm.substrates.physics.benchmark`` and reported.
"""

from __future__ import annotations

import numpy as np
import pytest

from physics_runs import SEEDS, run_checked as _run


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


def test_light_is_reached_by_the_main_group_which_holds_together():
    reached = 0
    for seed in SEEDS:
        result, watch = _run("light", LIGHT_NEAR, seed, steps=3000)
        s = result.summary
        if s["steps_to_light"] is not None and watch.reached_by_main:
            reached += 1
            sizes = watch.groups[-1]
            assert sizes[0] >= 0.9 * s["active_final"]
            assert s["shape_index_mean"] <= 1.6
    assert reached >= 4


def test_p0_spreads_more_than_p8_in_the_light():
    """R = 3, 200 control steps towards the near light (not stopping there)."""
    shape = {}
    for p in (0, 8):
        shape[p] = [_run("light", LIGHT_NEAR + [f"p={p}"], seed, steps=200, stop=False)[0]
                    .summary["shape_index_mean"] for seed in SEEDS]
    assert np.mean(shape[0]) > np.mean(shape[8])
    assert sum(a > b for a, b in zip(shape[0], shape[8])) >= 4


def test_a_group_of_17_reaches_the_light_as_one():
    """R = 2 (17 modules, the paper's smallest group in Table 1), full size, 3000 control steps
    at most. Such a group opens into rings that no module could leave or fill, and froze (none
    of seeds 1-5 got there before the fix); the median bound is about twice the R = 3 median on
    disks (docs/explanation/continuous-substrate.md). A run that reaches the light never stood still for 100 steps on the way."""
    steps = []
    for seed in SEEDS:
        s = _run("light", ["R=2"], seed, steps=3000)[0].summary
        if s["steps_to_light"] is not None and s["groups_final"] == 1:
            steps.append(s["steps_to_light"])
            assert s["longest_stall"] < 100
    assert len(steps) >= 4
    assert np.median(steps) <= 1700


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


def test_replication_splits_into_several_groups():
    """Random dormancy threshold, w = 0.4 (the replication world's), q = 0.2 on the small area,
    300 control steps: at least two groups of more than three modules in at least 3 of 8
    seeds. Measured over seeds 1-12 such splits come in about half the seeds (7 of 12 before
    the settling substeps, 6 of 12 with them); a substrate that hardly splits (as before
    revival was checked after the dormant walk: 1 of 5 at 600 steps full size) fails this."""
    split = 0
    for seed in range(1, 9):
        result, watch = _run("growth", SMALL + ["dormancy=random", "w=0.4", "q=0.2"], seed,
                             steps=300)
        split += int((watch.groups[-1] > 3).sum() >= 2)
    assert split >= 3
