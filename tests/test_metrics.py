"""Metrics: the stall counter, control steps since a move was last completed anywhere."""

import numpy as np
import pytest

from physswarm.core import metrics
from physswarm.scenario import world as worlds
from physswarm.runner.run import run
from physswarm.core.snapshot import Scene, Snapshot


def test_steps_since_move_counts_the_steps_without_a_completed_move():
    scene = Scene(size=(10.0, 10.0), walls=np.zeros((0, 4)), light=None, reach_radius=1.05)
    rows = []
    for step, completed in enumerate([0, 2, 0, 0, 1, 0]):  # moves started alone do not count
        snap = Snapshot(step=step, positions=np.array([[0.0, 0.0], [1.0, 0.0]]),
                        angles=np.zeros(2), active=np.ones(2, bool), potential=np.zeros(2),
                        light=np.zeros(2, np.int8), contacts=np.array([[0, 1]]),
                        moves_started=3, moves_completed=completed)
        rows.append(metrics.row(snap, scene, rows[-1] if rows else None))
    assert [r["steps_since_move"] for r in rows] == [0, 0, 1, 2, 0, 1]
    summary = metrics.summary(rows)
    assert summary["steps_since_move_final"] == 1 and summary["longest_stall"] == 2


@pytest.mark.parametrize("substrate", ["lattice", "physics"])
def test_a_module_that_cannot_move_stalls_for_the_whole_run(substrate):
    """A lone module has no face beside a neighbour to move into: every step adds to the stall."""
    result = run(worlds.load("aggregate", ["R=0"]), substrate, seed=1, steps=20, progress=False)
    assert result.summary["modules_initial"] == 1
    assert [r["steps_since_move"] for r in result.rows] == list(range(21))
    assert result.summary["longest_stall"] == result.summary["steps_since_move_final"] == 20


def _snapshot(active, failed, contacts) -> Snapshot:
    n = len(active)
    return Snapshot(step=0, positions=np.c_[np.arange(n, dtype=float), np.zeros(n)],
                    angles=np.zeros(n), active=np.array(active, bool), potential=np.zeros(n),
                    light=np.zeros(n, np.int8), contacts=np.array(contacts, int).reshape(-1, 2),
                    failed=np.array(failed, bool))


@pytest.mark.parametrize("active, failed, contacts, share", [
    # six modules: a group of three and one of one; one dormant, one failed -> 3 of 5 left
    ([1, 1, 1, 1, 0, 0], [0, 0, 0, 0, 0, 1], [[0, 1], [1, 2]], 3 / 5),
    ([1, 1, 1], [0, 0, 0], [[0, 1], [1, 2]], 1.0),  # one group, nothing lost
    ([0, 0], [0, 0], [], 0.0),  # every module dormant: no group, two left
    ([0, 0], [1, 1], [], 0.0),  # every module failed: none left
])
def test_the_largest_group_share_counts_dormant_modules_as_lost_and_failed_ones_not(
        active, failed, contacts, share):
    scene = Scene(size=(10.0, 10.0), walls=np.zeros((0, 4)), light=None, reach_radius=1.05)
    snap = _snapshot(active, failed, contacts)
    assert metrics.largest_group_share(snap) == share
    assert metrics.row(snap, scene)["largest_group_share"] == share
    assert metrics.final(snap)["largest_group_share_final"] == share
    assert metrics.holds({"largest_group_share_final": share}) == (share >= metrics.HOLDS_SHARE)


def test_a_run_writes_the_share_as_its_last_column_and_in_its_summary():
    result = run(worlds.load("light", ["R=2"]), "lattice", seed=0, steps=5, progress=False)
    last = result.rows[-1]
    assert list(last)[-1] == metrics.COLUMNS[-1] == "largest_group_share"
    assert result.summary["largest_group_share_final"] == last["largest_group_share"]
    left = last["active"] + last["dormant"]
    assert last["largest_group_share"] == result.summary["largest_group_final"] / left
