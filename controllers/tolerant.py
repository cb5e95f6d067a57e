"""The paper's rule, tolerant of face sensors that miss neighbours and of modules that fail:
its connectivity guard reads the faces a module has seen occupied lately, not only what this
sensing reports, and a ring of modules round a failed one may open.

Why, misses: a face sensor that misses a neighbour reports the face empty. A module that holds
two parts of the group together (neighbours in two runs round it, which the guard keeps in
place) then sees one run and is let go, and the group splits at the bridge it was. Misses are
drawn afresh at every sensing, so a module that remembers its last sensings seldom misses the
same neighbour in all of them.

The rule for misses: at each token exchange a module keeps, for its last `recall` exchanges,
which faces it saw occupied and which pairs of neighbours beside each other touched (12 bits
a sensing, in one integer of its own memory). A face that reads empty now but was occupied in
a remembered sensing (and does not now read blocked: a wall, an inactive module or a slot that
does not fit) holds a neighbour that was missed or one that has left. A move must be allowed
by the guard on what is sensed now (all such neighbours left) and on the remembered faces
(all still there; `guarded_view`), where a move into such a face is judged as if its own
neighbour had left and the others were still there: if it has not left, the move bumps into
it (`remembered_allowed`). With both readings required, a stale memory can only refuse a
move, never allow one the present sensing refuses; so a module keeps its memory when it
moves. It is written at the exchange only, once a step, so that a decision reads the same
memory however often the substrate asks for it.

Why, failures: a failed module stays where it is, a blocked cell to its neighbours. Each of
the six modules round it sees two runs, one each side of it, and the guard keeps it in place:
the ring never moves again and anchors the group, which is drawn out from it until a later
failure cuts it. The rule for failures (`rings`): the ring's members pass a count round it
through the channel (`closed_rings`); a count that comes round to six says the ring is closed,
so the two runs are joined the other way round, and the one member with the blocked cell on
`RING_EXIT_FACE` may leave (`ring_merged`).

The potentials, the force and everything else are the paper's rule on what the module senses
now; with recall = 0 and rings = false it is the paper's rule exactly. What it costs: two
integers of memory per module, and, while a module is on a ring, 30 more exchange rounds a
step of one small integer per face. A module's memory is its own
(`physswarm.core.view.RowMemory`): no identity, coordinate or count enters it; the face
numbers it reads are every module's alike (a shared compass, as on the lattice and between
disks whose rotation is locked).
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
    "rings": Key(bool, True, "true or false", lambda v: isinstance(v, bool),
                 "tolerant: a module on a closed ring of six round a blocked cell, found by a "
                 "message passed round it, may leave the ring (false: the paper's rule)"),
}

#: Hops a ring message needs to come round a ring of six to where it started.
RING_HOPS = FACES - 1
#: The one face a ring may be left by: the blocked cell on it (see `closed_rings`).
RING_EXIT_FACE = 3


def ring_members(view: FaceView) -> np.ndarray:
    """(n, 6) is the module on a ring round its face b: b blocked, b - 1 and b + 1 occupied."""
    return view.blocked & view.occupied[:, turing.PREVIOUS] & view.occupied[:, NEXT_FACE]


def closed_rings(view: FaceView, channel: MessageChannel) -> np.ndarray:
    """(n,) face bits: the blocked faces b round which a ring of six active modules is closed.

    Round a blocked cell D, the module on D's face b + 3 (this module) has the next module of
    the ring on its face b + 1, and that one has D on its face b - 1: the blocked face's number
    falls by one a hop, and after six hops the ring is back where it started. Each member
    counts the members before it in a row (itself 1, then one more than the count the module
    on its face b - 1 holds for its face b + 1), hop by hop through the channel; a count of six
    is a closed ring, every member heard. A miss or a lost message only shortens a count.
    """
    member = ring_members(view)
    # opened in every step, since an imperfect channel draws its losses here; read only when
    # some module is on a ring
    hops = channel.exchange(view, np.tile(np.arange(FACES), (len(view), RING_HOPS)))
    if not member.any():
        return np.zeros(len(view), dtype=np.int64)
    count = member.astype(np.int64)
    for hop in range(RING_HOPS):
        before = np.zeros_like(count)
        for face in range(FACES):  # read face b - 1 for the ring round face b = face + 1
            held, _ = hops.round(hop * FACES + face, count)
            ring = (face + 1) % FACES
            before[:, ring] = held[:, (ring + 1) % FACES]
        count = np.where(member, np.minimum(1 + before, FACES), 0)
    return turing.face_bits(count >= FACES)


def ring_merged(view: FaceView, rings: np.ndarray) -> FaceView:
    """`view` with the ring round `RING_EXIT_FACE` (when closed, in `rings`, and still seen
    so) counted as one run through the blocked cell: the guard then lets the module leave it.

    Only the ring's member with the blocked cell on that face may: the six faces are the same
    for every module (a shared compass), so a ring has one such member, and two members never
    leave one ring in the same step on a count made before either moved."""
    exit_face = turing.faces_of(rings)[:, RING_EXIT_FACE] & ring_members(view)[:, RING_EXIT_FACE]
    if not exit_face.any():
        return view
    through = np.zeros_like(view.occupied)
    through[:, RING_EXIT_FACE] = exit_face
    linked = view.linked | through | through[:, NEXT_FACE]
    return dataclasses.replace(view, occupied=view.occupied | through, linked=linked)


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
    """The view the guard reads on the remembered faces: a face occupied now or in a remembered
    sensing (and not blocked now) is occupied, and two such neighbours side by side touch if
    they touch now or did in a remembered sensing."""
    occupied_bits, linked_bits = recalled(words, recall)
    occupied = view.occupied | (turing.faces_of(occupied_bits) & ~view.blocked)
    return with_occupied(view, occupied, view.linked | turing.faces_of(linked_bits))


def with_occupied(view: FaceView, occupied: np.ndarray, linked: np.ndarray) -> FaceView:
    """`view` with these faces occupied, two side by side touching where `linked` says so and
    both are occupied."""
    return dataclasses.replace(view, occupied=occupied,
                               linked=linked & occupied & occupied[:, NEXT_FACE])


def remembered_allowed(present: FaceView, guarded: FaceView, guard: str) -> np.ndarray:
    """Face bits the guard allows if the remembered neighbours are still there; and, for a
    face remembered occupied that now reads empty, that face if its neighbour has left and
    the others are still there (if it has not left, the move bumps into it)."""
    allowed = turing.allowed_targets(guarded, guard)
    gone = guarded.occupied & ~present.occupied
    for face in range(FACES):
        rows = gone[:, face]
        if not rows.any():
            continue
        occupied = guarded.occupied.copy()
        occupied[:, face] = False
        without = with_occupied(guarded, occupied, guarded.linked)
        left = (turing.allowed_targets(without, guard) >> face) & 1 == 1
        allowed |= np.where(rows & left, 1 << face, 0)
    return allowed


class TolerantController(turing.TuringController):
    """The paper's rule with a guard that remembers and rings that open (see the module's
    docstring)."""

    name = "tolerant"
    KEYS = KEYS
    #: Words of memory: the remembered sensings, the closed rings found at the exchange.
    MEMORY_WORDS = 2

    def __init__(self, params: dict):
        super().__init__(params)
        self.recall = int(params["recall"])
        self.rings = bool(params["rings"])

    def potentials(self, view: FaceView, channel: MessageChannel, rng: np.random.Generator
                   ) -> np.ndarray:
        """Step 3, as the paper's rule; the sensing is remembered, the closed rings found."""
        if view.memory is not None:
            words = view.memory.read()
            if self.recall:
                words[:, 0] = remembered(words[:, 0], view, self.recall)
            words[:, 1] = closed_rings(view, channel) if self.rings else 0
            view.memory.write(words)
        return super().potentials(view, channel, rng)

    def moves(self, view: FaceView, channel: MessageChannel, own_potential: np.ndarray,
              noise: np.ndarray) -> np.ndarray:
        """Step 5: a target the guard allows both on what is sensed now and on the remembered
        faces (`remembered_allowed`), a closed ring counted as one run in both
        (`ring_merged`); the force on what is sensed now (`turing.choose_moves`)."""
        if view.memory is None or not (self.recall or self.rings):
            return super().moves(view, channel, own_potential, noise)
        prm, words = self.params, view.memory.read()
        present = ring_merged(view, words[:, 1])
        if self.recall:
            guarded = ring_merged(guarded_view(view, words[:, 0], self.recall), words[:, 1])
            allowed = turing.allowed_targets(present, prm.guard) & remembered_allowed(
                present, guarded, prm.guard)
            if prm.candidate == "uniform" and prm.guard != "program_scan":
                target = turing.choose_face(allowed, noise[:, 0])
            else:  # the program's scans choose, on what is sensed now; the memory may refuse
                target = turing.choose_target(present, noise, prm)
                target = np.where((allowed >> np.maximum(target, 0)) & 1 == 1, target, -1)
        else:
            target = turing.choose_target(present, noise, prm)
        return turing.choose_moves(view, channel, own_potential, noise, prm, target)

    def dormant_steps(self, view: FaceView, pick: np.ndarray) -> np.ndarray:
        """A dormant module walks as in the paper's rule, and forgets: where it wakes, its
        neighbours are new."""
        if view.memory is not None:
            view.memory.write(np.zeros((len(view), self.MEMORY_WORDS), dtype=np.int64))
        return turing.dormant_steps(view, pick)


#: The class the registry finds this module's controller by.
CONTROLLER = TolerantController
