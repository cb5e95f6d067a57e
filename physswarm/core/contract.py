"""The contracts between the parts of a run: controller, message channel, substrate, observer.

A *controller* is a module program vectorised over modules. It sees only a `FaceView` (what is
on each of a module's six faces, and its light sensing), its own per-row inputs (its potential,
its draws) and the numpy `Generator` it is handed; what its neighbours send it reaches it only
through the `MessageChannel` the substrate hands it, by face. No module index reaches it: its
per-module inputs and outputs are one per row of the view it is handed, in the rows' order,
and the substrate keeps which module each row is (the view's private `Routing`). A
*substrate* owns positions, geometry and physics: it builds views, carries out the
controller's decisions and shows snapshots.

One control step runs the phases in the order of the paper (`control_step`); the substrates
differ only in how they carry out a phase, never in the order.
"""

from __future__ import annotations

import traceback
from typing import Protocol

import numpy as np

from physswarm.core.keys import Key
from physswarm.core.snapshot import Scene, Snapshot
from physswarm.core.view import FACES, FaceView, memory_words


class Exchange(Protocol):
    """The rounds of one token exchange among the rows of a view (`MessageChannel.exchange`)."""

    def round(self, t: int, held: np.ndarray, fill=0) -> tuple[np.ndarray, np.ndarray]:
        """(what each row receives in round t, (n,) whether it arrived): the `held` row of the
        module on the face it reads this round; `fill` where nothing arrives. `held` has one
        row per row of the view: what each module holds at the start of the round."""
        ...


class MessageChannel(Protocol):
    """How messages from face neighbours reach a module: the only way a controller reads them,
    always by face.

    Perfect hardware (`PerfectChannel`) delivers every message; an imperfect one may lose some
    without the controller's rule changing.
    """

    def exchange(self, view: FaceView, faces: np.ndarray, first_reader_only: bool = False
                 ) -> Exchange:
        """The token exchange in which row i reads face ``faces[i, t]`` in round t (`faces`:
        (n, rounds)); a message comes only from a module that is itself a row of the view.
        With `first_reader_only` (the published program's exchange), of the rows reading one
        module in a round only the first in the program's sweep receives."""
        ...

    def read(self, view: FaceView, fill=0) -> tuple[np.ndarray, np.ndarray]:
        """((n, 6) what the neighbour on each face broadcasts this step (its potential),
        (n, 6) whether it arrived); faces where nothing arrived read `fill`."""
        ...


class Rounds:
    """An `Exchange` by the substrate's routing: the row on each face read, per round.

    `senders` (n, rounds) are the modules whose messages the channel lets through (-1: none);
    a sender that is not a row of the view (asleep, or not in the exchange) sends nothing.
    """

    def __init__(self, view: FaceView, senders: np.ndarray, first_reader_only: bool):
        routing, n = view._routing, len(view)
        size = max(int(senders.max(initial=-1)), int(routing.rows.max(initial=-1))) + 2
        local = np.full(size, n)  # row of each module, n for none (the last entry: sender -1)
        local[routing.rows] = np.arange(n)
        read = local[senders.T]  # by round, contiguous: the row each row reads, n for none
        if first_reader_only:
            read = np.where(first_readers(read.T, routing.scan_rank).T, read, n)
        self._read, self._arrived = read, read < n
        # what is held and a last row, the fill, gathered from in one take (built for the
        # held arrays' shape and dtype and the fill in `_kind`)
        self._padded: np.ndarray | None = None
        self._kind: tuple = ()

    def round(self, t: int, held: np.ndarray, fill=0) -> tuple[np.ndarray, np.ndarray]:
        kind = (held.shape, held.dtype, fill)
        if kind != self._kind:
            n = self._read.shape[1]
            if held.ndim == 0 or len(held) != n:
                raise ValueError(f"an exchange round was handed {held.shape} held values for "
                                 f"a view of {n} rows (one row each)")
            self._kind = kind
            self._padded = np.empty((n + 1,) + held.shape[1:], np.result_type(held.dtype, fill))
            self._padded[n] = fill
        self._padded[:-1] = held
        return self._padded.take(self._read[t], axis=0), self._arrived[t]


def first_readers(sources: np.ndarray, scan_rank: np.ndarray) -> np.ndarray:
    """(n, rounds): is row i, reading row ``sources[i, t]`` in round t (n: none), the first
    of that row's readers in `scan_rank` order (ties: the lower row)."""
    n, rounds = sources.shape
    turn = np.broadcast_to(np.arange(rounds), (n, rounds)).ravel()
    source = sources.ravel()
    order = np.lexsort((np.repeat(scan_rank, rounds), source, turn))
    first = np.ones(order.size, dtype=bool)
    first[1:] = (turn[order][1:] != turn[order][:-1]) | (source[order][1:] != source[order][:-1])
    out = np.zeros(order.size, dtype=bool)
    out[order[first]] = True
    return out.reshape(n, rounds)


def routed_senders(view: FaceView, faces: np.ndarray) -> np.ndarray:
    """(n, reads) the module on face ``faces[i, t]`` of row i (-1: none), by the routing."""
    return view._routing.neighbour[np.arange(len(view))[:, None], faces]


class PerfectChannel:
    """Every message from an active neighbour arrives."""

    def exchange(self, view: FaceView, faces: np.ndarray, first_reader_only: bool = False
                 ) -> Rounds:
        return Rounds(view, routed_senders(view, faces), first_reader_only)

    def read(self, view: FaceView, fill=0) -> tuple[np.ndarray, np.ndarray]:
        return deliver(view, view.occupied, fill)


def deliver(view: FaceView, arrived: np.ndarray, fill=0) -> tuple[np.ndarray, np.ndarray]:
    """`MessageChannel.read` for the messages that `arrived` ((n, 6), only on occupied faces):
    the broadcasts of the modules on the faces, by the view's routing."""
    routing = view._routing
    if routing is None or routing.broadcast is None:
        raise ValueError("this view carries no broadcasts to read (the substrate builds "
                         "views with them)")
    gathered = routing.broadcast[np.maximum(routing.neighbour, 0)]
    return np.where(arrived, gathered, fill), arrived


class Controller(Protocol):
    """A module program, run by every module alike, vectorised over the modules of a view.

    Built from the resolved world parameters (``Controller(params)``); `KEYS` declares the world
    keys it reads, with their defaults and allowed ranges. Faces are numbered as in
    `physswarm.core.view`; a face choice is 0..5, or -1 for "stay". A method called with a view
    takes and returns one value per row of the view, in its rows' order; a row has no name
    or number, and a decision must not depend on the rows' order or on modules beyond the
    faces (`physswarm.testing.assert_local` checks a controller for that).

    A controller may also offer ``compiled_moves()``: its `moves` for one module at a time, as a
    numba function (see `physswarm.controllers.turing.CompiledMoves`), which the lattice then
    calls from its own compiled loop; it must answer as `moves` does. And ``idle_potential``:
    the potential of a module that takes no part in a step's exchange (dormant), 0.0 if not
    given. And ``MEMORY_WORDS``: how many integers each module keeps from one call to the
    next (0 if not given); the substrate then hands each view's rows their own memory
    (`physswarm.core.view.RowMemory`, ``view.memory``), which the controller reads and
    writes.
    """

    name: str
    KEYS: dict[str, Key]

    def __init__(self, params: dict) -> None: ...

    def dormant_steps(self, view: FaceView, pick: np.ndarray) -> np.ndarray:
        """The face each dormant module of the view walks through (-1: stays); `pick` is one
        `draw_uniform` draw per row."""
        ...

    def potentials(self, view: FaceView, channel: MessageChannel, rng: np.random.Generator
                   ) -> np.ndarray:
        """(n,) the value each active module of the view computes this step and broadcasts
        (the Turing potential), one per row; the draws from `rng` are one row per module
        (shape (n, ...))."""
        ...

    def revives(self, view: FaceView) -> np.ndarray:
        """Which dormant modules of the view become active."""
        ...

    def moves(self, view: FaceView, channel: MessageChannel, own_potential: np.ndarray,
              noise: np.ndarray) -> np.ndarray:
        """The face each module of the view moves through (-1: stays), an empty face of its
        view. `own_potential` is each row's own potential; the neighbours' arrive through
        ``channel.read(view)``. `noise` is the rows' `draw_move_noise`, drawn once a step, so
        that a decision taken again on a changed neighbourhood uses the same draws."""
        ...

    def goes_dormant(self, own_potential: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Which active modules go dormant, from their own potential."""
        ...

    def draw_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """One uniform draw in [0, 1) per module, for `dormant_steps`."""
        ...

    def draw_move_noise(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, k) the random draws of one step's move decisions, per module."""
        ...


class Hardware(Protocol):
    """The modules' hardware as a substrate and `control_step` use it: which modules have failed
    and which are awake this step (`physswarm.hardware.imperfect.Hardware` is the model)."""

    failed: np.ndarray
    awake: np.ndarray

    def begin_step(self, sub: "Substrate") -> None:
        """This step's failures (marked on `sub`) and skipped steps."""
        ...

    def actuate(self, force: np.ndarray) -> np.ndarray:
        """(n, 2) the thrust the motors give for the commanded `force` of every module."""
        ...


class Substrate(Protocol):
    """Where modules live: builds their views and carries out their controller's decisions.

    ``Substrate(world, controller, rng)``; `active` and `potential` are indexed by module.
    `control_step` calls the phase methods in order; `snapshot` shows the result.
    """

    name: str
    controller: Controller
    channel: MessageChannel
    scene: Scene
    active: np.ndarray
    potential: np.ndarray

    @property
    def hardware(self) -> Hardware: ...

    @property
    def n_modules(self) -> int: ...

    def view(self, rows: np.ndarray) -> FaceView:
        """The current face view of modules `rows`."""
        ...

    def walk_dormant(self, dormant: np.ndarray, rng: np.random.Generator) -> None:
        """Phase 1: the dormant modules' random walk (carried out, or planned for `move`);
        `dormant` may be empty, and then nothing is drawn from `rng`."""
        ...

    def sense_light(self) -> None:
        """Phase 2: every active module's light direction and exposure."""
        ...

    def move(self, noise: np.ndarray, dormant: np.ndarray, rng: np.random.Generator) -> None:
        """Phases 4 and 5: revival of the modules dormant at the start of the step, and the
        moves, decided by the controller from `noise` (its `draw_move_noise`)."""
        ...

    def fall_dormant(self, sleepers: np.ndarray) -> None:
        """Phase 6, after `sleepers` were marked dormant: what else that changes (bonds)."""
        ...

    def fail(self, modules: np.ndarray, release_bonds: bool) -> None:
        """What else it changes that `modules` failed, after they were marked inactive:
        their moves stop (and, if `release_bonds`, their bonds go)."""
        ...

    def snapshot(self, step: int) -> Snapshot:
        """The state at the end of control step `step`, for metrics and drawing."""
        ...


class Observer(Protocol):
    """Something that watches a run: gets every snapshot (step 0 first), then `close()`."""

    def on_step(self, snapshot: Snapshot, scene: Scene) -> None: ...

    def close(self) -> None: ...


def control_step(sub: Substrate, rng: np.random.Generator) -> None:
    """One control step, in the paper's order: 1 dormant walk, 2 light, 3 token exchange and
    potential, 4 revival, 5 moves, 6 dormancy. A module revived in this step took no part in
    its exchange: its potential is the controller's ``idle_potential`` (0), so it stays put
    until the next. The controller's potentials come one per row of the view of the modules
    in the exchange; the substrate's `potential` holds them by module.

    Before it the hardware (`physswarm.hardware.imperfect`) lets modules fail and picks those that skip
    the step: a failed module is neither active nor dormant; a module that skips takes no
    part in the exchange and keeps its potential (its decisions are dropped by the hardware)."""
    ctl, hw = sub.controller, sub.hardware
    hw.begin_step(sub)
    dormant = np.flatnonzero(~sub.active & ~hw.failed)
    sub.walk_dormant(dormant, rng)
    sub.sense_light()
    active = np.flatnonzero(sub.active & hw.awake)
    computed = np.full(sub.n_modules, float(getattr(ctl, "idle_potential", 0.0)))
    computed[active] = ctl.potentials(sub.view(active), sub.channel, rng)
    sub.potential = np.where(hw.awake, computed, sub.potential)
    noise = ctl.draw_move_noise(rng, sub.n_modules)
    sub.move(noise, dormant, rng)
    active = np.flatnonzero(sub.active)
    sleepers = active[ctl.goes_dormant(sub.potential[active], rng)]
    sleepers = sleepers[hw.awake[sleepers]]
    sub.active[sleepers] = False
    sub.potential[sleepers] = 0.0
    sub.fall_dormant(sleepers)


class ControllerError(ValueError):
    """A controller that cannot be found or breaks the contract; the message names it."""


#: What a method must return, by the numpy dtype kinds it may have, in words.
_KINDS = {"iu": "integer faces, 0..5 or -1 to stay (convert with .astype(int))",
          "b": "booleans", "iuf": "numbers"}


def _raised(label: str, method: str, exc: Exception) -> ControllerError:
    """The one-line error for a plug-in's `method` that raised `exc`, naming where."""
    frames = traceback.extract_tb(exc.__traceback__)
    at = f" (at {frames[-1].filename}, line {frames[-1].lineno})" if frames else ""
    return ControllerError(f"controller '{label}': {method} raised {type(exc).__name__}: "
                           f"{exc}{at}")


class _Guarded:
    """A plug-in controller whose methods raise only `ControllerError`: an exception its own
    code raises becomes one naming the controller, the method and the line."""

    def __init__(self, controller: Controller, label: str):
        self._controller, self._label = controller, label

    def __getattr__(self, name: str):
        found = getattr(self._controller, name)
        if not callable(found):
            return found

        def guarded(*args, **kwargs):
            try:
                return found(*args, **kwargs)
            except ControllerError:
                raise
            except Exception as exc:
                raise _raised(self._label, name, exc) from exc
        return guarded


class CheckedController:
    """A controller whose every answer is checked against the contract before a substrate
    acts on it, so that a broken plug-in is an error naming it, not a crash deep in a
    substrate (or a lattice module moved onto another); what its own code raises is one too."""

    def __init__(self, controller: Controller, label: str):
        self.inner, self.label = _Guarded(controller, label), label
        self.name, self.KEYS = getattr(controller, "name", label), controller.KEYS
        self.noise_columns: int | None = None  # of the first draw_move_noise: every one's
        self.idle_potential = float(getattr(controller, "idle_potential", 0.0))
        self.MEMORY_WORDS = memory_words(controller)

    @classmethod
    def build(cls, controller_class: type, params: dict, label: str) -> "CheckedController":
        """The plug-in `controller_class` built from `params` and checked; an exception its
        ``__init__`` raises is a `ControllerError` naming it."""
        try:
            controller = controller_class(params)
        except Exception as exc:
            raise _raised(label, "__init__", exc) from exc
        return cls(controller, label)

    def _fail(self, method: str, problem: str):
        raise ControllerError(f"controller '{self.label}': {method} {problem}")

    def _call(self, method: str, *args):
        """The inner controller's answer; a write into a (read-only) view is an error naming
        it, not numpy's traceback."""
        try:
            return getattr(self.inner, method)(*args)
        except ValueError as error:
            if "read-only" not in str(error):
                raise
            problem = str(error)
        self._fail(method, f"wrote into its view, whose arrays are read-only ({problem}): "
                           f"compute on a copy")

    def _per_row(self, method: str, out, n: int, kinds: str) -> np.ndarray:
        out = np.asarray(out)
        if out.shape != (n,):
            self._fail(method, f"returned shape {out.shape} for {n} modules (expected ({n},))")
        if out.dtype.kind not in kinds:
            first = f" ({out[:1].tolist()[0]!r} for the view's first module)" if n else ""
            self._fail(method, f"returned {out.dtype} values{first}: it must return "
                               f"{_KINDS[kinds]}, one per module of the view")
        return out

    def _faces(self, method: str, view: FaceView, *args) -> np.ndarray:
        """`method`'s faces, each 0..5 or -1 and empty in the view as it was handed: `empty` is
        computed before the controller runs, so nothing it does to the view reaches the check
        (under imperfect hardware it is the sensed view: a controller moves on what it sensed)."""
        empty = view.empty
        faces = self._per_row(method, self._call(method, view, *args), len(view), "iu")
        bad = np.flatnonzero((faces < -1) | (faces >= FACES))
        if bad.size:
            self._fail(method, f"returned face {faces[bad[0]]} (faces are 0..5, -1 to stay)")
        going = np.flatnonzero(faces >= 0)
        full = going[~empty[going, faces[going]]]
        if full.size:
            self._fail(method, f"chose face {faces[full[0]]}, which is not empty in the view")
        return faces

    def dormant_steps(self, view: FaceView, pick: np.ndarray) -> np.ndarray:
        return self._faces("dormant_steps", view, pick)

    def potentials(self, view, channel, rng) -> np.ndarray:
        out = self._per_row("potentials", self._call("potentials", view, channel, rng),
                            len(view), "iuf").astype(float)
        if not np.isfinite(out).all():
            self._fail("potentials", "returned a value that is not finite (NaN or inf)")
        return out

    def revives(self, view: FaceView) -> np.ndarray:
        return self._per_row("revives", self._call("revives", view), len(view), "b")

    def moves(self, view, channel, own_potential, noise) -> np.ndarray:
        return self._faces("moves", view, channel, own_potential, noise)

    def goes_dormant(self, own_potential, rng) -> np.ndarray:
        return self._per_row("goes_dormant", self.inner.goes_dormant(own_potential, rng),
                             own_potential.size, "b")

    def draw_uniform(self, rng, n):
        picks = self._per_row("draw_uniform", self.inner.draw_uniform(rng, n), n, "iuf")
        if not ((picks >= 0) & (picks < 1)).all():  # NaN too
            self._fail("draw_uniform", "returned a value outside [0, 1)")
        return picks

    def draw_move_noise(self, rng, n):
        noise = np.asarray(self.inner.draw_move_noise(rng, n))
        if noise.ndim != 2 or noise.shape[0] != n or noise.shape[1] == 0:
            self._fail("draw_move_noise", f"returned shape {noise.shape} for {n} modules "
                                          f"(expected ({n}, k), k >= 1 draws per module)")
        if noise.dtype.kind not in "iuf" or not np.isfinite(noise).all():
            self._fail("draw_move_noise", "returned a value that is not a finite number")
        if self.noise_columns not in (None, noise.shape[1]):
            self._fail("draw_move_noise", f"returned {noise.shape[1]} draws per module, "
                                          f"{self.noise_columns} before (one shape a run)")
        self.noise_columns = noise.shape[1]
        return noise
