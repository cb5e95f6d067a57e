"""The paper's scenarios on the physics substrate: statistical checks over five seeds.

Sizes and step limits are reduced where a full run would make the suite slow (each test says
how); the full-size figures are measured by ``tests/benchmarks/bench_physics.py`` and reported.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from physswarm.core import metrics
from physswarm.scenario import world as worlds
from physswarm.runner.run import run

SEEDS = [1, 2, 3, 4, 5]


class Watch:
    """Observer recording, at the end of every control step, what the checks need."""

    def __init__(self):
        self.overlap, self.nan, self.in_wall, self.shape, self.groups = [], False, 0, [], []
        self.reached_by_main = None  # at the first step on the light: was it the largest group?

    def on_step(self, snap, scene):
        self.overlap.append(snap.extra["overlap"])
        self.nan |= bool(np.isnan(snap.positions).any() or np.isnan(snap.potential).any())
        p = snap.positions
        for x0, y0, x1, y1 in scene.walls:
            inside = (p[:, 0] > x0) & (p[:, 0] < x1) & (p[:, 1] > y0) & (p[:, 1] < y1)
            self.in_wall += int(inside.sum())
        self.shape.append(metrics.shape(p[snap.active])[0])
        self.groups.append(metrics.group_sizes(snap))
        if self.reached_by_main is None and metrics.light_reached(snap, scene):
            self.reached_by_main = _reached_by_main(snap, scene)

    def close(self):
        pass


def _reached_by_main(snap, scene) -> bool:
    """Is a module on the light a member of the largest group?"""
    label = metrics.group_labels(snap)
    main = np.bincount(label[label >= 0]).argmax()
    near = np.linalg.norm(snap.positions - np.asarray(scene.light), axis=1) <= scene.reach_radius
    return bool((near & (label == main)).any())


def _run(name, sets, seed, steps=None, stop=None):
    """Run with the invariant checker on (about 1% of a step): none may fail."""
    watch = Watch()
    result = run(worlds.load(name, sets), "physics", seed=seed, steps=steps, stop_at_light=stop,
                 observers=[watch], progress=False, check=True)
    assert result.summary["violation"] is None, result.summary["violation"]
    return result, watch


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
    disks (README). A run that reaches the light never stood still for 100 steps on the way."""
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
