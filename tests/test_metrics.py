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
