"""Runs of the paper's scenarios on disks with the invariant checker on, and what the checks
need of them: shared by the physics scenario tests (split over two files, so that the two
test workers share their time)."""

from __future__ import annotations

import numpy as np

from physswarm.core import metrics
from physswarm.runner.run import run
from physswarm.scenario import world as worlds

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


def run_checked(name, sets, seed, steps=None, stop=None):
    """Run with the invariant checker on (about 1% of a step): none may fail."""
    watch = Watch()
    result = run(worlds.load(name, sets), "physics", seed=seed, steps=steps, stop_at_light=stop,
                 observers=[watch], progress=False, check=True)
    assert result.summary["violation"] is None, result.summary["violation"]
    return result, watch
