"""The face view: everything a module may know, and the contract between substrates and controllers.

Each module has six faces, numbered 0..5 counter-clockwise in its own body frame; face k points
at angle 60k degrees, so faces k and k+1 (mod 6) are side by side. A substrate (the hex lattice,
or Pymunk disks) builds a `FaceView` for some of its modules; a controller reads nothing else.

A view is face-relative: its rows are modules with no name or number (row i is only "the i-th
module handed in this call", and the rows come in any order), and each face says what is there,
not who. What a neighbour sends reaches a controller only through the substrate's
`physswarm.core.contract.MessageChannel`, by face. Which modules the rows are and which module
sits on each face is the substrate's `Routing`, which rides on the view for the channel in the
private field ``_routing``: the channel, the substrate and the hardware read it, a controller
never does (Python cannot stop one that tries; `physswarm.testing.assert_local` catches one
whose decisions change with it).

Every array of a view is read-only, so that a controller cannot change what the contract check
(`physswarm.core.contract.CheckedController`) and the substrate act on.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

FACES = 6
FACE_ANGLES = np.arange(FACES) * (np.pi / 3.0)
#: Unit vectors of the six faces in a module's own frame, shape (6, 2).
FACE_DIRECTIONS = np.stack([np.cos(FACE_ANGLES), np.sin(FACE_ANGLES)], axis=1)

#: Light exposure codes in `FaceView.light`.
LIGHT_NONE = 0  # no light source in the world, or in a wall's shadow
LIGHT_SHADOWED = 1  # in another module's shadow (reached by diffraction / reflection)
LIGHT_LIT = 2


def _freeze(obj, names: tuple[str, ...]) -> None:
    """Make the array fields `names` of the frozen dataclass `obj` read-only views (the arrays
    themselves stay writeable for their owner). Set in its ``__dict__``: the frozen
    ``__setattr__`` refuses, and a view is built often."""
    fields_of = obj.__dict__
    for name in names:
        value = fields_of[name]
        if value is not None:
            value = np.asarray(value).view()
            value.setflags(write=False)
            fields_of[name] = value


@dataclass(frozen=True)
class Routing:
    """The substrate's side of a view: who the rows and the faces' neighbours are. Built
    afresh with each view, it is private to the substrate, the channel and the hardware; only
    `broadcast`, the substrate's own array, is made read-only here.

    rows:      (n,) the module of each row.
    neighbour: (n, 6) the module whose messages arrive on each face (the active module there,
               as the view's sensors see it), -1 if none.
    scan_rank: (n,) the order in which the published program's sweep visits the rows: the
               first-reader rule of its token exchange (`MessageChannel.exchange`).
    broadcast: (n_modules,) what every module broadcasts this step (its potential), by module;
               None where the view is not for the moves.
    """

    rows: np.ndarray
    neighbour: np.ndarray
    scan_rank: np.ndarray
    broadcast: np.ndarray | None = None

    def __post_init__(self) -> None:
        _freeze(self, ("broadcast",))

    def take(self, rows: np.ndarray, broadcast: np.ndarray | None = None) -> "Routing":
        """The routing of the rows `rows` (positions in this one), with `broadcast`."""
        return Routing(self.rows[rows], self.neighbour[rows], self.scan_rank[rows], broadcast)


@dataclass(frozen=True)
class FaceView:
    """Per-face local view of `len(view)` modules, one row each (read-only arrays).

    occupied:  (n, 6) True where an active module sits on the face (one that sends messages).
    blocked:   (n, 6) True where the face holds something that is not an active module
               (a wall, a dormant module, or, in continuous space, a slot that does not fit):
               it is neither a neighbour nor a place to move into.
    wall:      (n, 6) True where the face touches a wall.
    linked:    (n, 6) True where the neighbours on faces k and k+1 touch each other
               (always so on the lattice; not always between disks).
    light_dir: (n, 2) unit vector towards the light in the module's own frame (zeros if none).
    light:     (n,) exposure code, LIGHT_NONE / LIGHT_SHADOWED / LIGHT_LIT.
    light_dots: (n, 6) or None: the light direction's dot product with each face as the
               module's own sensors give it, when a substrate models sensors that are not
               exact (the program's lattice); None: computed from light_dir.
    memory:    the rows' own `RowMemory`, for a controller that declares ``MEMORY_WORDS``
               (None for one that does not).
    _routing:  the substrate's `Routing`, for the message channel only (not a controller's).
    """

    occupied: np.ndarray
    blocked: np.ndarray
    wall: np.ndarray
    linked: np.ndarray
    light_dir: np.ndarray
    light: np.ndarray
    light_dots: np.ndarray | None = None
    memory: "RowMemory | None" = field(default=None, repr=False, compare=False)
    _routing: Routing | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        _freeze(self, FACE_FIELDS)

    @property
    def empty(self) -> np.ndarray:
        """(n, 6) True where nothing at all is on the face: a place a module could move into."""
        return ~self.occupied & ~self.blocked

    def __len__(self) -> int:
        return int(self.occupied.shape[0])


#: The face fields of a view (its arrays), all but the memory and the routing.
FACE_FIELDS = tuple(f.name for f in fields(FaceView) if f.name not in ("memory", "_routing"))


class Memory:
    """Each module's own memory: the ``MEMORY_WORDS`` integers per module that a controller
    keeps from one call to the next, held by the substrate by module and handed to the
    controller with every view, for the view's rows alone (`FaceView.memory`). A module reads
    and writes only its own: memory is a module's state, not a message."""

    def __init__(self, n_modules: int, words: int):
        self._words = np.zeros((n_modules, words), dtype=np.int64)

    @classmethod
    def of_controller(cls, controller, n_modules: int) -> "Memory | None":
        """The memory `controller` declares (`memory_words`), None if it keeps none."""
        words = memory_words(controller)
        return cls(n_modules, words) if words > 0 else None

    def rows(self, modules: np.ndarray) -> "RowMemory":
        return RowMemory(self._words, np.asarray(modules))


class RowMemory:
    """The memory of a view's rows, one row each: `read` gives a copy, `write` keeps new
    values."""

    __slots__ = ("_words", "_modules")

    def __init__(self, words: np.ndarray, modules: np.ndarray):
        self._words, self._modules = words, modules

    def read(self) -> np.ndarray:
        """(n, words) the rows' memory."""
        return self._words[self._modules]

    def write(self, values: np.ndarray) -> None:
        """Keep `values` ((n, words), or (n,) for one word) as the rows' memory."""
        self._words[self._modules] = np.asarray(values, dtype=np.int64).reshape(
            len(self._modules), self._words.shape[1])


def memory_words(controller) -> int:
    """The integers per module `controller` keeps (its ``MEMORY_WORDS``; 0 if it declares
    none)."""
    return int(getattr(controller, "MEMORY_WORDS", 0))


def memory_rows(memory: Memory | None, modules: np.ndarray) -> RowMemory | None:
    """The `RowMemory` of `modules` in a substrate's `memory` (None when there is none)."""
    return None if memory is None else memory.rows(modules)


def routed_view(rows: np.ndarray, neighbour: np.ndarray, scan_rank: np.ndarray,
                broadcast: np.ndarray | None = None, memory: Memory | None = None,
                **faces) -> FaceView:
    """How a substrate builds a view: `faces` are its face fields; a face is occupied where
    `neighbour` names a module (-1: none; `occupied` may be given, if it is already at
    hand); the routing and the rows' memory (in the substrate's `memory`) go with it."""
    if "occupied" not in faces:
        faces["occupied"] = neighbour >= 0
    return FaceView(**faces, memory=memory_rows(memory, rows),
                    _routing=Routing(rows, neighbour, scan_rank, broadcast))
