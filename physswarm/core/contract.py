"""The contracts between the parts of a run: controller, message channel, substrate, observer.

A *controller* is a module program vectorised over modules. It sees only a `FaceView` (what is
on each of a module's six faces, and its light sensing), its own state (arrays indexed like the
substrate's modules, read and written at the view's ``rows``) and the numpy `Generator` it is
handed; what its neighbours send it reaches it only through the `MessageChannel` the substrate
hands it. A *substrate* owns positions, geometry and physics: it builds views, carries out the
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
from physswarm.core.view import FACES, FaceView


class MessageChannel(Protocol):
    """How messages from face neighbours reach a module: the only way a controller reads them.

    Perfect hardware (`PerfectChannel`) delivers every message; an imperfect one may lose some
    without the controller's rule changing.
    """

    def senders(self, view: FaceView, faces: np.ndarray) -> np.ndarray:
        """Routing index of the module whose message arrives on face ``faces[i, t]`` of row i
        (-1: nothing arrives); `faces` is (n, reads). A controller gathers what those modules
        broadcast with the index, never using it as an identity."""
        ...

    def read(self, view: FaceView, values: np.ndarray, fill=0) -> tuple[np.ndarray, np.ndarray]:
        """(what each face's neighbour broadcasts, (n, 6) whether it arrived): ``values`` is
        indexed by module; faces where nothing arrived read `fill`."""
        ...


class PerfectChannel:
    """Every message from an active neighbour arrives."""

    def senders(self, view: FaceView, faces: np.ndarray) -> np.ndarray:
        return np.take_along_axis(view.neighbour, faces, axis=1)

    def read(self, view: FaceView, values: np.ndarray, fill=0) -> tuple[np.ndarray, np.ndarray]:
        return deliver(view, values, view.occupied, fill)


def deliver(view: FaceView, values: np.ndarray, arrived: np.ndarray, fill=0
            ) -> tuple[np.ndarray, np.ndarray]:
    """`MessageChannel.read` for the messages that `arrived` ((n, 6), only on occupied faces)."""
    gathered = values[np.maximum(view.neighbour, 0)]
    mask = arrived.reshape(arrived.shape + (1,) * (values.ndim - 1))
    return np.where(mask, gathered, fill), arrived


class Controller(Protocol):
    """A module program, run by every module alike, vectorised over the modules of a view.

    Built from the resolved world parameters (``Controller(params)``); `KEYS` declares the world
    keys it reads, with their defaults and allowed ranges. Faces are numbered as in
    `physswarm.core.view`; a face choice is 0..5, or -1 for "stay". Methods called with a view return
    one value per row of the view.

    A controller may also offer ``compiled_moves()``: its `moves` for one module at a time, as a
    numba function (see `physswarm.controllers.turing.CompiledMoves`), which the lattice then
    calls from its own compiled loop; it must answer as `moves` does.
    """

    name: str
    KEYS: dict[str, Key]

    def __init__(self, params: dict) -> None: ...

    def dormant_steps(self, view: FaceView, pick: np.ndarray) -> np.ndarray:
        """The face each dormant module of the view walks through (-1: stays); `pick` is one
        `draw_uniform` draw per row."""
        ...

    def potentials(self, view: FaceView, channel: MessageChannel, n_modules: int,
                   rng: np.random.Generator) -> np.ndarray:
        """(n_modules,) the value each active module of the view computes this step and
        broadcasts (the Turing potential); 0 outside the view."""
        ...

    def revives(self, view: FaceView) -> np.ndarray:
        """Which dormant modules of the view become active."""
        ...

    def moves(self, view: FaceView, channel: MessageChannel, potential_of: np.ndarray,
              noise: np.ndarray) -> np.ndarray:
        """The face each module of the view moves through (-1: stays), an empty face of its
        view. `noise` is the rows' `draw_move_noise`, drawn once a step, so that a decision
        taken again on a changed neighbourhood uses the same draws."""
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
    its exchange: its potential is 0, so it stays put until the next.

    Before it the hardware (`physswarm.hardware.imperfect`) lets modules fail and picks those that skip
    the step: a failed module is neither active nor dormant; a module that skips takes no
    part in the exchange and keeps its potential (its decisions are dropped by the hardware)."""
    ctl, hw = sub.controller, sub.hardware
    hw.begin_step(sub)
    dormant = np.flatnonzero(~sub.active & ~hw.failed)
    sub.walk_dormant(dormant, rng)
    sub.sense_light()
    active = np.flatnonzero(sub.active & hw.awake)
    sub.potential = np.where(hw.awake, ctl.potentials(sub.view(active), sub.channel,
                                                      sub.n_modules, rng), sub.potential)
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

    def _per_row(self, method: str, out, n: int, kinds: str) -> np.ndarray:
        out = np.asarray(out)
        if out.shape != (n,):
            self._fail(method, f"returned shape {out.shape} for {n} modules (expected ({n},))")
        if out.dtype.kind not in kinds:
            first = f" ({out[:1].tolist()[0]!r} for the view's first module)" if n else ""
            self._fail(method, f"returned {out.dtype} values{first}: it must return "
                               f"{_KINDS[kinds]}, one per module of the view")
        return out

    def _faces(self, method: str, out, view: FaceView) -> np.ndarray:
        faces = self._per_row(method, out, len(view), "iu")
        bad = np.flatnonzero((faces < -1) | (faces >= FACES))
        if bad.size:
            self._fail(method, f"returned face {faces[bad[0]]} (faces are 0..5, -1 to stay)")
        going = np.flatnonzero(faces >= 0)
        full = going[~view.empty[going, faces[going]]]
        if full.size:
            self._fail(method, f"chose face {faces[full[0]]}, which is not empty in the view")
        return faces

    def dormant_steps(self, view: FaceView, pick: np.ndarray) -> np.ndarray:
        return self._faces("dormant_steps", self.inner.dormant_steps(view, pick), view)

    def potentials(self, view, channel, n_modules, rng) -> np.ndarray:
        out = self._per_row("potentials", self.inner.potentials(view, channel, n_modules, rng),
                            n_modules, "iuf").astype(float)
        if not np.isfinite(out).all():
            self._fail("potentials", "returned a value that is not finite (NaN or inf)")
        return out

    def revives(self, view: FaceView) -> np.ndarray:
        return self._per_row("revives", self.inner.revives(view), len(view), "b")

    def moves(self, view, channel, potential_of, noise) -> np.ndarray:
        return self._faces("moves", self.inner.moves(view, channel, potential_of, noise), view)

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
