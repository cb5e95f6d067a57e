"""The paper's rule, tolerant of face sensors that miss neighbours: its connectivity guard
reads the faces a module has seen occupied lately, not only what this sensing reports.

Why: a face sensor that misses a neighbour reports the face empty. A module that holds two
parts of the group together (neighbours in two runs round it, which the guard keeps in place)
then sees one run and is let go, and the group splits at the bridge it was. Misses are drawn
afresh at every sensing, so a module that remembers its last few sensings almost never misses
the same neighbour in all of them: at a miss rate m, in m ** (k + 1) of its decisions with k
sensings remembered, against m with none.

The rule: each module keeps, for its last `recall` sensings, which faces it saw occupied and
which pairs of neighbours beside each other touched (12 bits a sensing, in one integer of its
own memory). For the guard and the choice of a target, a face counts as occupied if it is so
now or was in any remembered sensing (unless it now reads blocked: a wall, a dormant module or
a slot that does not fit), and such a face is no target. The target must also be one the
guard allows on what is sensed now: a remembered neighbour may have left (or the module
itself may have moved since), and a face it filled can join two runs of neighbours into one,
which would let a real bridge go. With both readings required, a stale memory can only refuse
a move, never allow one the present sensing refuses; so a module keeps its memory when it
moves (forgetting on a move was tried, and so was waiting after a move until the memory is
all of the new place: docs/explanation/tolerant-controller.md). The potentials, the force
and everything else are the paper's rule on what the module senses now; with recall = 0 it
is the paper's rule exactly.

What it costs: one integer of memory per module, no message. A module's memory is its own
(`physswarm.core.view.RowMemory`): no identity, coordinate or count enters it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from physswarm.controllers import turing
from physswarm.core.contract import MessageChannel
from physswarm.core.geometry import NEXT_FACE
from physswarm.core.keys import Key
from physswarm.core.view import FACES, FaceView

#: Bits a sensing takes in memory: the occupied faces, then the touching pairs (face k, k+1).
SENSING_BITS = 2 * FACES
#: The most sensings one 64-bit word holds.
MOST_RECALLED = 63 // SENSING_BITS

KEYS: dict[str, Key] = {
    **turing.KEYS,
    "recall": Key(int, 1, f"integer 0..{MOST_RECALLED}",
                  lambda v: 0 <= v <= MOST_RECALLED,
                  "tolerant: sensings a module remembers for its connectivity guard (0: the "
                  "paper's rule)"),
}


def recalled(words: np.ndarray, recall: int) -> tuple[np.ndarray, np.ndarray]:
    """(occupied, linked) face bits seen in any of the `recall` sensings in `words`."""
    occupied = np.zeros(words.shape, dtype=np.int64)
    linked = np.zeros(words.shape, dtype=np.int64)
    for k in range(recall):
        sensing = words >> (SENSING_BITS * k)
        occupied |= sensing & 63
        linked |= (sensing >> FACES) & 63
    return occupied, linked


def remembered(words: np.ndarray, view: FaceView, recall: int) -> np.ndarray:
    """`words` with the view's sensing added as the newest, the oldest beyond `recall` gone."""
    now = turing.face_bits(view.occupied) | turing.face_bits(view.linked) << FACES
    return ((words << SENSING_BITS) | now) & ((1 << (SENSING_BITS * recall)) - 1)


def guarded_view(view: FaceView, words: np.ndarray, recall: int) -> FaceView:
    """The view the guard and the target choice read: a face occupied now or in a remembered
    sensing (and not blocked now) is occupied, and two such neighbours side by side touch if
    they touch now or did in a remembered sensing."""
    occupied_bits, linked_bits = recalled(words, recall)
    occupied = view.occupied | (turing.faces_of(occupied_bits) & ~view.blocked)
    linked = (view.linked | turing.faces_of(linked_bits)) & occupied & occupied[:, NEXT_FACE]
    return dataclasses.replace(view, occupied=occupied, linked=linked)


class TolerantController(turing.TuringController):
    """The paper's rule with a guard that remembers (see the module's docstring)."""

    name = "tolerant"
    KEYS = KEYS
    MEMORY_WORDS = 1

    def __init__(self, params: dict):
        super().__init__(params)
        self.recall = int(params["recall"])

    def _words(self, view: FaceView) -> np.ndarray | None:
        if view.memory is None or self.recall == 0:
            return None
        return view.memory.read()[:, 0]

    def potentials(self, view: FaceView, channel: MessageChannel, rng: np.random.Generator
                   ) -> np.ndarray:
        """Step 3, as the paper's rule; the sensing is remembered."""
        words = self._words(view)
        if words is not None:
            view.memory.write(remembered(words, view, self.recall))
        return super().potentials(view, channel, rng)

    def moves(self, view: FaceView, channel: MessageChannel, own_potential: np.ndarray,
              noise: np.ndarray) -> np.ndarray:
        """Step 5: the target chosen on the remembered faces (`guarded_view`) and kept if the
        guard allows it on what is sensed now too; the force on what is sensed now
        (`turing.choose_moves`)."""
        words = self._words(view)
        if words is None:
            return super().moves(view, channel, own_potential, noise)
        prm = self.params
        target = turing.choose_target(guarded_view(view, words, self.recall), noise, prm)
        sensed = turing.allowed_targets(view, prm.guard)
        target = np.where((sensed >> np.maximum(target, 0)) & 1 == 1, target, -1)
        faces = turing.choose_moves(view, channel, own_potential, noise, prm, target)
        view.memory.write(remembered(words, view, self.recall))
        return faces

    def dormant_steps(self, view: FaceView, pick: np.ndarray) -> np.ndarray:
        """A dormant module walks as in the paper's rule, and forgets: where it wakes, its
        neighbours are new."""
        if view.memory is not None:
            view.memory.write(np.zeros(len(view), dtype=np.int64))
        return turing.dormant_steps(view, pick)


#: The class the registry finds this module's controller by.
CONTROLLER = TolerantController
