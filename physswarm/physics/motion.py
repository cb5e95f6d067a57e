"""Moves by thrust: a mover pivots into its slot, a dormant module random-walks.

A move starts on a face the controller chose. The mover keeps its bond to the pivot (the
neighbour beside the target face) and releases the others, then its motor thrusts it along the
arc around the pivot, one diameter from it, to the slot; within reach it brakes onto the slot
(bounded proportional-derivative thrust) and latches there on arrival.

Flanked moves (both faces beside the target occupied) cannot follow an arc: the flankers leave
a gap of 0.73 diameters. Here the mechanism is the *magnetic squeeze*: the mover keeps its bonds
to both flankers and drives straight at the point touching both; its wedge pushes them apart
against their own compliant bonds, it passes, and the bonds and springs close the pair again
behind it. The slot is held where it was, relative to the pivot, when the move began, so a
flanker that yields does not drag it along.

A move that has not arrived within `move_timeout` substeps is abandoned: the mover drives back
to where it started (relative to its pivot) until its move round ends (see the substrate).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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

    def towards(self, target: np.ndarray, position: np.ndarray, velocity: np.ndarray,
                final: np.ndarray | bool = True) -> np.ndarray:
        """Thrust (m, 2) towards `target`; where `final` is False the target is a waypoint to
        pass through, not a place to stop at."""
        reach = BRAKE_RANGE * self.contact
        gain = self.thrust / reach
        offset = target - position
        dist = np.linalg.norm(offset, axis=1, keepdims=True)
        brake = gain * offset - 2.0 * np.sqrt(gain) * velocity
        cruise = self.thrust * offset / np.maximum(dist, 1e-12)
        force = np.where(np.asarray(final)[..., None] & (dist < reach), brake, cruise)
        norm = np.linalg.norm(force, axis=1, keepdims=True)
        return force * np.minimum(1.0, self.thrust / np.maximum(norm, 1e-12))


class Moves:
    """State of the moves in progress (one slot per module, vectorised over movers)."""

    def __init__(self, n: int, drive: Drive, timeout: int):
        self.drive, self.timeout = drive, timeout
        self.moving = np.zeros(n, dtype=bool)
        self.returning = np.zeros(n, dtype=bool)
        self.pivot = np.full(n, -1, dtype=np.int64)
        self.flank = np.full(n, -1, dtype=np.int64)  # second flanker of a flanked move
        self.goal = np.zeros(n)  # world bearing of the slot seen from the pivot
        self.home = np.zeros((n, 2))  # start position relative to the pivot
        self.elapsed = np.zeros(n, dtype=np.int64)  # substeps since the move began
        self.completed = self.abandoned = 0  # counters over the run

    def start(self, movers: np.ndarray, pivot: np.ndarray, flank: np.ndarray,
              slot: np.ndarray, positions: np.ndarray) -> None:
        """Begin moves of `movers` around `pivot` (and `flank`, -1 if none) into `slot`."""
        rel = slot - positions[pivot]
        self.moving[movers] = True
        self.returning[movers] = False
        self.pivot[movers], self.flank[movers] = pivot, flank
        self.goal[movers] = np.arctan2(rel[:, 1], rel[:, 0])
        self.home[movers] = positions[movers] - positions[pivot]
        self.elapsed[movers] = 0

    def stop(self, modules: np.ndarray) -> None:
        """End the moves of `modules` where they are."""
        self.moving[modules] = False
        self.returning[modules] = False

    def slots(self, movers: np.ndarray, positions: np.ndarray) -> np.ndarray:
        """Where each mover is headed now (its slot, or home if returning), from where its
        pivot is now."""
        piv = positions[self.pivot[movers]]
        home = piv + self.home[movers]
        ahead = piv + self.drive.contact * np.stack([np.cos(self.goal[movers]),
                                                     np.sin(self.goal[movers])], axis=1)
        return np.where(self.returning[movers, None], home, ahead)

    def forces(self, positions: np.ndarray, velocities: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """(movers, thrust (m, 2)) of the moves in progress, for one substep."""
        movers = np.flatnonzero(self.moving)
        if movers.size == 0:
            return movers, np.zeros((0, 2))
        target = self.slots(movers, positions)
        piv = positions[self.pivot[movers]]
        rel = positions[movers] - piv
        now = np.arctan2(rel[:, 1], rel[:, 0])
        # An arc move aims at a waypoint ahead on the circle round its pivot; a flanked move or
        # a return drives straight (the squeeze goes through the flankers' gap).
        to_target = target - piv
        want = np.arctan2(to_target[:, 1], to_target[:, 0])
        step = np.clip((want - now + np.pi) % (2 * np.pi) - np.pi, -ARC_LEAD, ARC_LEAD)
        lead = now + step
        arc = piv + self.drive.contact * np.stack([np.cos(lead), np.sin(lead)], axis=1)
        straight = (self.flank[movers] >= 0) | self.returning[movers]
        final = straight | (np.abs(step) < ARC_LEAD)  # the waypoint is the slot itself
        waypoint = np.where(final[:, None], target, arc)
        return movers, self.drive.towards(waypoint, positions[movers], velocities[movers], final)

    def arrivals(self, positions: np.ndarray, velocities: np.ndarray) -> np.ndarray:
        """Advance the clocks; returns the movers that are in their slot (or back home), at
        rest. Movers that time out turn back (counted as abandoned)."""
        movers = np.flatnonzero(self.moving)
        if movers.size == 0:
            return movers
        there = np.linalg.norm(positions[movers] - self.slots(movers, positions), axis=1)
        slow = np.linalg.norm(velocities[movers], axis=1) < SETTLED * self.drive.thrust
        there = (there < ARRIVAL * self.drive.contact) & slow
        self.completed += int((there & ~self.returning[movers]).sum())
        self.elapsed[movers] += 1
        turn = movers[~there & ~self.returning[movers] & (self.elapsed[movers] >= self.timeout)]
        self.abandoned += turn.size
        self.returning[turn] = True
        return movers[there]


def walk_forces(drive: Drive, targets: np.ndarray, positions: np.ndarray,
                velocities: np.ndarray) -> np.ndarray:
    """Thrust of dormant modules towards the face they walk to this step."""
    return drive.towards(targets, positions, velocities)
