"""Per-step metrics and the run summary, computed from snapshots (any substrate).

Shape index (the paper's "morphological evaluation index"): mean distance of the active modules
from their centroid (plain mean, no wrap), divided by the same for as many modules packed as
tightly as possible on the hex lattice (the N cells nearest a cell centre).
"""

from __future__ import annotations

import csv
import io
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.stats import rankdata

from physswarm.core.geometry import hex_centre
from physswarm.core.snapshot import Scene, Snapshot

#: Groups of at most this many modules count as "small" (stray fragments).
SMALL_GROUP = 3
#: A run *holds* (stays one working group) when its largest group at the end has at least this
#: share of the modules that have not failed (`largest_group_share`).
HOLDS_SHARE = 0.9

COLUMNS = ("step", "active", "dormant", "failed", "groups", "small_groups", "potential_region",
           "shape_index", "shape_raw", "light_reached", "moves", "moves_started",
           "steps_since_move", "largest_group_share")
#: What each column of metrics.csv holds (one row per control step; step 0 is the start).
COLUMN_HELP = {
    "step": "the control step (0: the start, before any step)",
    "active": "active modules",
    "dormant": "dormant modules",
    "failed": "modules failed for good (neither active nor dormant; imperfect hardware)",
    "groups": "groups of touching active modules (connected components)",
    "small_groups": f"groups of at most {SMALL_GROUP} active modules (stray fragments)",
    "potential_region": "active modules with a positive potential",
    "shape_index": "the paper's morphological evaluation index: the active modules' mean distance "
                   "from their centroid, divided by the same for as many modules packed as "
                   "tightly as the hex lattice allows (1 for a compact disk)",
    "shape_raw": "the undivided mean distance from the centroid, in module diameters (the paper's "
                 "Fig. 7 table uses this value)",
    "light_reached": "1 when an active module is on the light (within its reach, or on a goal cell) "
                     "in this step, else 0",
    "moves": "moves completed in this step",
    "moves_started": "moves begun in this step: on the lattice a move is made the moment it is "
                     "decided, so the two are equal; on disks a move can be abandoned and drive "
                     "back (started = completed + abandoned)",
    "steps_since_move": "control steps since a move was last completed anywhere in the swarm (0 in "
                        "a step that completes one, and at step 0); moves started and abandoned "
                        "do not reset it",
    "largest_group_share": "the active modules of the largest group divided by the modules that "
                           "have not failed (a dormant module counts as lost from the group; 0 "
                           "when none is left)",
}


def read_metrics(path: Path) -> list[dict]:
    """The rows of a metrics.csv file (ours has `COLUMNS`, the program's its own) as dicts of
    numbers, whole numbers as ints; ValueError naming the file and line where it is not a table
    of numbers, or its last line has no end (a file cut short, say)."""
    try:
        with open(path, newline="") as fh:
            text = fh.read()
        reader = csv.reader(io.StringIO(text))
        header = next(reader, [])
        lines = [(reader.line_num, line) for line in reader]
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"'{path}' is not a metrics table: {exc}") from None
    rows = []
    for number, line in lines:
        try:
            if len(line) != len(header):
                raise ValueError
            rows.append({k: _number(v) for k, v in zip(header, line)})
        except ValueError:
            raise ValueError(f"'{path}' line {number} is not a row of {len(header)} numbers "
                             "(cut short?)") from None
    if text and not text.endswith("\n"):  # a number cut short still reads as one
        last = text.count("\n") + 1
        raise ValueError(f"'{path}' line {last} has no end (cut short?)")
    return rows


def _number(text: str) -> int | float:
    try:
        return int(text)
    except ValueError:
        return float(text)


def mean_distance(points: np.ndarray) -> float:
    """Mean distance of points from their centroid (0 for fewer than two)."""
    if len(points) < 2:
        return 0.0
    return float(np.linalg.norm(points - points.mean(axis=0), axis=1).mean())


def compact_cells(n: int) -> np.ndarray:
    """(n, 2) centres of the n hex cells nearest a cell centre at the origin: the tightest
    packing of n modules (ties broken by angle, reproducibly)."""
    radius = int(np.ceil(np.sqrt(n / 2.5))) + 3  # hex ball of this radius holds > n cells
    j, i = np.mgrid[-radius : radius + 1, -radius : radius + 1]
    centres = np.stack(hex_centre(i, j), axis=-1).reshape(-1, 2)
    dist = np.round(np.linalg.norm(centres, axis=1), 9)
    angle = np.arctan2(centres[:, 1], centres[:, 0])
    return centres[np.lexsort((angle, dist))[:n]]


@lru_cache(maxsize=None)
def compact_mean_distance(n: int) -> float:
    """Mean distance from the centroid of the n hex cells nearest a cell centre."""
    return mean_distance(compact_cells(n))


def shape(positions: np.ndarray) -> tuple[float, float]:
    """(normalised shape index, raw mean distance) of a set of module centres."""
    raw = mean_distance(positions)
    norm = compact_mean_distance(len(positions)) if len(positions) >= 2 else 0.0
    return (raw / norm if norm > 0 else 1.0), raw


def group_labels(snapshot: Snapshot) -> np.ndarray:
    """(M,) the connected group of each active module (0, 1, ...); -1 for dormant ones."""
    rows = np.flatnonzero(snapshot.active)
    labels = np.full(len(snapshot.active), -1)
    if rows.size == 0:
        return labels
    local = np.full(len(snapshot.active), -1)
    local[rows] = np.arange(rows.size)
    edges = local[snapshot.contacts] if len(snapshot.contacts) else np.zeros((0, 2), int)
    edges = edges[(edges >= 0).all(axis=1)]
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(rows.size,) * 2)
    _, labels[rows] = connected_components(graph, directed=False)
    return labels


def group_sizes(snapshot: Snapshot) -> np.ndarray:
    """Sizes of the connected groups of active modules (largest first)."""
    labels = group_labels(snapshot)
    return np.sort(np.bincount(labels[labels >= 0]))[::-1]


def largest_group_share(snapshot: Snapshot, sizes: np.ndarray | None = None) -> float:
    """The largest group of active modules over the modules that have not failed (active or
    dormant: a dormant module counts as lost); 0.0 when none is left. `sizes`: the snapshot's
    `group_sizes`, when the caller has them."""
    sizes = group_sizes(snapshot) if sizes is None else sizes
    left = int((~snapshot.failed_mask).sum())
    return float(sizes[0]) / left if sizes.size and left else 0.0


def holds(summary: dict) -> bool:
    """Does a run hold: its largest group at the end at least `HOLDS_SHARE` of the modules
    left (the summary's ``largest_group_share_final``)?"""
    return summary["largest_group_share_final"] >= HOLDS_SHARE


#: How close to a goal point a module centre counts as on it (cell centres are exact).
GOAL_TOLERANCE = 1e-6


def light_reached(snapshot: Snapshot, scene: Scene) -> bool:
    """True when an active module is on the light (within the scene's reach radius, or on one
    of its goal points)."""
    if scene.light is None or not snapshot.active.any():
        return False
    active = snapshot.positions[snapshot.active]
    if scene.goal_points is not None:
        d = np.linalg.norm(active[:, None] - scene.goal_points[None], axis=2)
        return bool(d.min() <= GOAL_TOLERANCE)
    d = np.linalg.norm(active - np.asarray(scene.light), axis=1)
    return bool(d.min() <= scene.reach_radius)


def potential_rho(positions: np.ndarray, potential: np.ndarray) -> float:
    """Spearman rank correlation of potential against distance from the centroid (Fig. 5:
    negative when the potential rises towards the group's centre); 0 when either is constant."""
    if len(positions) < 3:
        return 0.0
    distance = np.linalg.norm(positions - positions.mean(axis=0), axis=1)
    a, b = rankdata(distance), rankdata(potential)
    a, b = a - a.mean(), b - b.mean()
    norm = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / norm) if norm > 0 else 0.0


def final(snapshot: Snapshot) -> dict:
    """Run-level figures of the last snapshot that the per-step rows do not hold."""
    active = snapshot.active
    sizes = group_sizes(snapshot)
    return {
        "potential_rho_final": potential_rho(snapshot.positions[active],
                                             snapshot.potential[active]),
        # a net (Fig. 10B) has thin strands: fewer neighbours per module than round spots
        "neighbours_final": 2.0 * len(snapshot.contacts) / max(int(active.sum()), 1),
        "largest_group_final": int(sizes[0]) if sizes.size else 0,
        "largest_group_share_final": largest_group_share(snapshot, sizes),
    }


def row(snapshot: Snapshot, scene: Scene, previous: dict | None = None) -> dict:
    """One metrics.csv row for a snapshot; `previous` is the row of the step before (None at
    the start). `steps_since_move` counts the control steps since a move was last completed
    anywhere in the swarm (0 in a step that completes one, and at the start): a group that
    cannot move shows it growing step by step, a slow one keeps it small."""
    active, dead = snapshot.active, snapshot.failed_mask
    sizes = group_sizes(snapshot)
    index, raw = shape(snapshot.positions[active])
    return {
        "step": snapshot.step,
        "active": int(active.sum()),
        "dormant": int((~active & ~dead).sum()),
        "failed": int(dead.sum()),
        "groups": int(sizes.size),
        "small_groups": int((sizes <= SMALL_GROUP).sum()),
        "potential_region": int((snapshot.potential[active] > 0).sum()),
        "shape_index": index,
        "shape_raw": raw,
        "light_reached": light_reached(snapshot, scene),
        "moves": int(snapshot.moves_completed),
        "moves_started": int(snapshot.moves_started),
        "steps_since_move": (0 if previous is None or snapshot.moves_completed
                             else previous["steps_since_move"] + 1),
        "largest_group_share": largest_group_share(snapshot, sizes),
    }


def summary(rows: list[dict]) -> dict:
    """Run-level figures from the metric rows (steps 1..T, T the goal step or the last)."""
    steps_to_light = next((r["step"] for r in rows if r["light_reached"]), None)
    upto = [r for r in rows if r["step"] >= 1 and (steps_to_light is None or r["step"] <= steps_to_light)]
    last = rows[-1]
    return {
        "steps_run": last["step"],
        "active_final": last["active"],
        "dormant_final": last["dormant"],
        "failed_final": last["failed"],
        "groups_final": last["groups"],
        "small_groups_final": last["small_groups"],
        "large_groups_final": last["groups"] - last["small_groups"],
        "steps_to_light": steps_to_light,
        "shape_index_mean": mean_of(upto, "shape_index"),
        "shape_raw_mean": mean_of(upto, "shape_raw"),
        "moves_per_step": mean_of(upto, "moves"),
        "moves_started_per_step": mean_of(upto, "moves_started"),
        "steps_since_move_final": last["steps_since_move"],
        "longest_stall": max(r["steps_since_move"] for r in rows),
    }


def mean_of(rows: list[dict], field: str, empty=None):
    """Mean of `field` over the rows where it is not None, as a float; `empty` (what the
    caller shows for no value) when there is none."""
    values = [r[field] for r in rows if r[field] is not None]
    return float(np.mean(values)) if values else empty
