"""Moves by thrust: a mover pivots into its slot, a dormant module random-walks.

A move starts on a face the controller chose. The mover keeps its bond to the pivot (the
neighbour beside the target face) and releases the others, then its motor thrusts it along the
arc around the pivot, one diameter from it, to the slot; within reach it brakes onto the slot
(bounded proportional-derivative thrust) and latches there on arrival.

Flanked moves (both faces beside the target occupied) cannot follow an arc: the flankers leave
a gap of 0.73 diameters. Here the mechanism is the *magnetic squeeze*: the mover keeps its bonds
to both flankers and drives straight at the point touching both; its wedge pushes them apart
against their own compliant bonds, it passes, and the bonds and springs close the pair again
behind it. A gap-closing squeeze (see `physswarm.substrates.physics.sensing`) is a flanked move that stops
where the mover touches the module across a hole too small for it.

Every slot is held where it was, when the move began, relative to what the mover does not push
aside: an arc move's relative to its pivot (its *anchor*); a flanked move's relative to the
midpoint of its two flankers, which yield about equally, so that neither drags the slot its
way; a gap-closing squeeze's relative to the module it goes to touch (its anchor). Holding a
flanked slot relative to one flanker, always the one on the face before, made every squeeze
lean the same way round, and groups drifted sideways of where they headed
(docs/explanation/continuous-substrate.md, "Rings").

A move that has not arrived within `move_timeout` substeps is abandoned: the mover drives back
to where it started (relative to its anchor) until its move round ends (see the substrate).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physswarm.core.jit import njit

#: The brake takes over this close to the goal (fraction of a contact distance).
BRAKE_RANGE = 0.25
#: A mover is there when its centre is this close to the slot (fraction of a contact distance).
ARRIVAL = 0.1
#: ... and has slowed below this fraction of the thrust (a speed: the module mass is 1).
SETTLED = 0.05
#: Largest step along the pivot arc the waypoint is put ahead of the mover (radians).
ARC_LEAD = 0.6


@dataclass(frozen=True)
class Drive:
    """The motor: full thrust towards a far waypoint; near the goal, a critically damped
    proportional-derivative brake onto it, still bounded by the thrust."""

    thrust: float
    contact: float


@njit(cache=True)
def _thrust(tx, ty, position, velocity, final, thrust, reach):
    """The motor's thrust (x, y) towards the target (tx, ty); where `final` is False the target
    is a waypoint to pass through at full thrust, not a place to stop at."""
    ox, oy = tx - position[0], ty - position[1]
    dist = np.sqrt(ox * ox + oy * oy)
    if final and dist < reach:
        gain = thrust / reach
        fx = gain * ox - 2.0 * np.sqrt(gain) * velocity[0]
        fy = gain * oy - 2.0 * np.sqrt(gain) * velocity[1]
    else:
        fx, fy = thrust * ox / max(dist, 1e-12), thrust * oy / max(dist, 1e-12)
    scale = min(1.0, thrust / max(np.sqrt(fx * fx + fy * fy), 1e-12))
    return fx * scale, fy * scale


class Moves:
    """State of the moves in progress (one slot per module)."""

    def __init__(self, n: int, drive: Drive, timeout: int):
        self.drive, self.timeout = drive, timeout
        self.moving = np.zeros(n, dtype=bool)
        self.returning = np.zeros(n, dtype=bool)
        self.anchor = np.full(n, -1, dtype=np.int64)  # the slot is held relative to it ...
        self.flank = np.full(n, -1, dtype=np.int64)  # second flanker of a flanked move
        self.between = np.zeros(n, dtype=bool)  # ... or to its midpoint with the flank
        self.goal = np.zeros((n, 2))  # the slot relative to where it is held
        self.home = np.zeros((n, 2))  # the start relative to where the slot is held
        self.elapsed = np.zeros(n, dtype=np.int64)  # substeps since the move began
        self.completed = self.abandoned = 0  # counters over the run

    def start(self, movers: np.ndarray, anchor: np.ndarray, flank: np.ndarray,
              between: np.ndarray, slot: np.ndarray, positions: np.ndarray) -> None:
        """Begin moves of `movers` into `slot`, flanked by `flank` (-1 if none) and held
        relative to `anchor` (the pivot an arc move goes round), or where `between`, to the
        midpoint of `anchor` and `flank`."""
        held = np.where(between[:, None], 0.5 * (positions[anchor] + positions[flank]),
                        positions[anchor])
        self.moving[movers] = True
        self.returning[movers] = False
        self.anchor[movers], self.flank[movers], self.between[movers] = anchor, flank, between
        self.goal[movers] = slot - held
        self.home[movers] = positions[movers] - held
        self.elapsed[movers] = 0

    def stop(self, modules: np.ndarray) -> None:
        """End the moves of `modules` where they are."""
        self.moving[modules] = False
        self.returning[modules] = False

    def count_cut_short(self, modules: np.ndarray) -> None:
        """Count the moves of `modules` still on their way to the slot (not yet turned back)
        as abandoned: their round ends before they arrive."""
        self.abandoned += int(np.count_nonzero(self.moving[modules] & ~self.returning[modules]))

    def advance(self, positions: np.ndarray, velocities: np.ndarray, walkers: np.ndarray,
                walk_pivot: np.ndarray, walk_target: np.ndarray, force: np.ndarray
                ) -> tuple[np.ndarray, bool]:
        """One substep of the moves in progress and of the dormant walk: (arrived, thrusting).

        `arrived` are the movers in their slot (or back home) and at rest: the caller ends
        their moves. The other movers advance their clocks (turning back, counted as abandoned,
        on timing out) and, with the `walkers` (heading for `walk_target`, relative to their
        `walk_pivot` where it is not -1), get this substep's thrust, written into `force`
        (n, 2; zero elsewhere). `thrusting` says whether any thrust was given.
        """
        there, completed, abandoned, thrusting = _advance(
            self.moving, self.anchor, self.flank, self.between, self.goal, self.home,
            self.returning, self.elapsed, positions, velocities, walkers, walk_pivot,
            walk_target, force, self.drive.thrust, self.drive.contact, self.timeout)
        self.completed += completed
        self.abandoned += abandoned
        return there, thrusting


@njit(cache=True)
def _advance(moving, anchor, flank, between, goal, home, returning, elapsed, positions,
             velocities, walkers, walk_pivot, walk_target, force, thrust, contact, timeout):
    """`Moves.advance`, in one compiled pass over the modules (a substep's control costs one
    call): updates `returning`, `elapsed` and `force` in place.

    An arc move aims at a waypoint at most ARC_LEAD ahead on the circle round its pivot; a
    flanked move or a return drives straight at its goal (the squeeze goes through the
    flankers' gap). The slot is held where it was, relative to the anchor (or the midpoint of
    anchor and flank), when the move began. A walker drives to its target and stops there.
    """
    force[:] = 0.0
    reach = BRAKE_RANGE * contact
    thrusting = False
    for k in range(walkers.size):  # scalars: a thousand walkers allocate nothing
        i = walkers[k]
        tx, ty = walk_target[i, 0], walk_target[i, 1]
        if walk_pivot[i] >= 0:
            tx, ty = tx + positions[walk_pivot[i], 0], ty + positions[walk_pivot[i], 1]
        force[i, 0], force[i, 1] = _thrust(tx, ty, positions[i], velocities[i], True, thrust,
                                           reach)
        thrusting = True
    there = np.zeros(moving.size, dtype=np.bool_)
    completed = abandoned = 0
    for i in range(moving.size):
        if not moving[i]:
            continue
        held = positions[anchor[i]]
        if between[i]:
            held = 0.5 * (held + positions[flank[i]])
        if returning[i]:
            target = held + home[i]
        else:
            target = held + goal[i]
        off = positions[i] - target
        speed = np.sqrt(velocities[i, 0] ** 2 + velocities[i, 1] ** 2)
        if np.sqrt(off[0] ** 2 + off[1] ** 2) < ARRIVAL * contact and speed < SETTLED * thrust:
            there[i] = True
            completed += not returning[i]
            continue
        elapsed[i] += 1
        if not returning[i] and elapsed[i] >= timeout:
            returning[i] = True
            abandoned += 1
            target = held + home[i]
        waypoint, final = target, True
        if flank[i] < 0 and not returning[i]:
            now = np.arctan2(positions[i, 1] - held[1], positions[i, 0] - held[0])
            want = np.arctan2(target[1] - held[1], target[0] - held[0])
            lead = (want - now + np.pi) % (2 * np.pi) - np.pi
            if abs(lead) >= ARC_LEAD:
                lead = ARC_LEAD if lead > 0 else -ARC_LEAD
                final = False
                waypoint = held + contact * np.array([np.cos(now + lead), np.sin(now + lead)])
        force[i, 0], force[i, 1] = _thrust(waypoint[0], waypoint[1], positions[i],
                                           velocities[i], final, thrust, reach)
        thrusting = True
    return np.flatnonzero(there), completed, abandoned, thrusting
