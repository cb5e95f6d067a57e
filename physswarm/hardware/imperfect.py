"""Imperfect hardware: lost messages, sensing and thrust errors, slow clocks, failing modules.

Imperfection enters only where the hardware is, never in the controller's rule:

- the message channel (`LossyChannel`): each message read from a face arrives with probability
  ``msg_success_rate``; a lost one reads as nothing on that face, for that read only;
- the sensors (`Hardware.sense`): the view a substrate builds is what the world is; what a
  module's sensors report is that view with faults: a neighbour missed (the face reads empty),
  an empty face read as blocked, noise on the light direction, the lit / shadowed reading wrong;
- the motors (`Hardware.actuate`, disks only): a thrust factor and a direction bias drawn once
  per module (as ARGoS's actuator ``factor`` and ``bias``), and noise on the thrust direction
  drawn once per control step;
- the clock and the module itself (`Hardware.begin_step`): a module skips a control step with
  ``skip_rate`` (it senses, computes and moves nothing that step; it keeps its potential), and
  fails for good with ``failure_rate`` per step (up to ``failure_cap`` failures). A failed
  module is neither active nor dormant: it never senses, computes, walks, revives or thrusts
  again; on the lattice it stays in its cell, on disks it is a body its neighbours see as
  blocked, with or without its bonds (``failed_bonds``).

A decision the controller takes on a faulty view is carried out only where the world allows
it: a move or walk into a face that is not in fact empty (a missed neighbour) bumps into it
and does not happen.

Every draw comes from the hardware's own generator, spawned from the run's (which spawning
does not advance), so the run's own random streams are the same with or without imperfection.
With every key at its default the hardware is perfect and not installed at all: the run is
the same, byte for byte, as one of the code without these keys.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from physswarm.core.contract import MessageChannel, Rounds, deliver, routed_senders
from physswarm.core.geometry import NEXT_FACE
from physswarm.core.keys import Key, one_of
from physswarm.core.view import LIGHT_LIT, LIGHT_NONE, LIGHT_SHADOWED, FaceView, memory_words

_number = (int, float)


def _probability(default: float, help: str) -> Key:
    return Key(_number, default, "0 <= value <= 1", lambda v: 0 <= v <= 1, help)


def _degrees(limit: float, help: str) -> Key:
    return Key(_number, 0.0, f"0 <= value <= {limit:g} (degrees)", lambda v: 0 <= v <= limit,
               help)


#: The hardware's world keys; their defaults are perfect hardware.
KEYS: dict[str, Key] = {
    "msg_success_rate": _probability(1.0, "probability that a message read from a face arrives "
                                          "(each token read, each potential read)"),
    "face_miss_rate": _probability(0.0, "probability that a face sensor misses the active "
                                        "neighbour on it (the face reads empty)"),
    "face_phantom_rate": _probability(0.0, "probability that an empty face reads blocked "
                                           "(an obstacle that sends nothing)"),
    "light_noise": _degrees(180, "standard deviation of the noise on the sensed light direction"),
    "light_flip_rate": _probability(0.0, "probability that the lit / shadowed reading is the "
                                         "wrong one"),
    "thrust_factor_sd": Key(_number, 0.0, "0 <= value <= 1", lambda v: 0 <= v <= 1,
                            "disks: spread of each module's thrust factor, drawn once from "
                            "N(1, value) (at least 0)"),
    "thrust_bias": _degrees(90, "disks: spread of each module's thrust direction bias, drawn "
                                "once from N(0, value)"),
    "thrust_noise": _degrees(180, "disks: standard deviation of the thrust direction noise, "
                                  "drawn per module and control step"),
    "skip_rate": _probability(0.0, "probability that a module skips a control step (slow clock)"),
    "failure_rate": _probability(0.0, "probability per module and control step that a module "
                                      "fails for good"),
    "failure_cap": Key(int, -1, "integer >= -1 (-1: no cap)", lambda v: v >= -1,
                       "most modules that fail in a run"),
    "failed_bonds": Key(str, "release", "'release' or 'keep'", one_of("release", "keep"),
                        "disks: a failed module releases its bonds (an inert obstacle) or keeps "
                        "them (dead weight)"),
}


@dataclass(frozen=True)
class HardwareParams:
    """The hardware keys of a world (`KEYS`, with their defaults)."""

    msg_success_rate: float = KEYS["msg_success_rate"].default
    face_miss_rate: float = KEYS["face_miss_rate"].default
    face_phantom_rate: float = KEYS["face_phantom_rate"].default
    light_noise: float = KEYS["light_noise"].default
    light_flip_rate: float = KEYS["light_flip_rate"].default
    thrust_factor_sd: float = KEYS["thrust_factor_sd"].default
    thrust_bias: float = KEYS["thrust_bias"].default
    thrust_noise: float = KEYS["thrust_noise"].default
    skip_rate: float = KEYS["skip_rate"].default
    failure_rate: float = KEYS["failure_rate"].default
    failure_cap: int = KEYS["failure_cap"].default
    failed_bonds: str = KEYS["failed_bonds"].default

    @classmethod
    def from_world(cls, params: dict) -> "HardwareParams":
        return cls(**{f.name: params[f.name] for f in fields(cls)})

    @property
    def perfect(self) -> bool:
        return self == HardwareParams()


class LossyChannel:
    """A `MessageChannel` that delivers each message read with probability `success`: one draw
    per module and read, all of an exchange's rounds at once ((n, rounds)), then one per face
    for a `read` ((n, 6))."""

    def __init__(self, success: float, rng: np.random.Generator):
        self.success, self.rng = success, rng

    def exchange(self, view: FaceView, faces: np.ndarray, first_reader_only: bool = False
                 ) -> Rounds:
        sent = routed_senders(view, faces)
        return Rounds(view, np.where(self.rng.random(faces.shape) < self.success, sent, -1),
                      first_reader_only)

    def read(self, view: FaceView, fill=0) -> tuple[np.ndarray, np.ndarray]:
        arrived = view.occupied & (self.rng.random(view.occupied.shape) < self.success)
        return deliver(view, arrived, fill)


class Hardware:
    """The modules' hardware in one run: which have failed, which are awake this step, and
    their sensor and motor faults. Perfect when `rng` is None (nothing is drawn or changed)."""

    def __init__(self, params: HardwareParams, n_modules: int,
                 rng: np.random.Generator | None):
        self.params, self.rng = params, rng
        self.failed = np.zeros(n_modules, dtype=bool)
        self.awake = np.ones(n_modules, dtype=bool)
        self.factor = np.ones(n_modules)
        self.bias = np.zeros(n_modules)
        if rng is not None:  # drawn once, in this order, whatever the levels
            spread = params.thrust_factor_sd * rng.standard_normal(n_modules)
            self.factor = np.maximum(1.0 + spread, 0.0)
            self.bias = np.radians(params.thrust_bias) * rng.standard_normal(n_modules)
        self.heading = self.bias.copy()  # this step's thrust rotation, radians

    def begin_step(self, sub) -> None:
        """Failures and skipped steps of this control step, and its thrust direction noise."""
        if self.rng is None:
            return
        p, n = self.params, self.failed.size
        draw = self.rng.random(n)
        failing = np.flatnonzero(~self.failed & (draw < p.failure_rate))
        if p.failure_cap >= 0:  # the cap is met by the lowest draws, not the lowest indices
            room = max(p.failure_cap - int(self.failed.sum()), 0)
            failing = np.sort(failing[np.argsort(draw[failing], kind="stable")[:room]])
        if failing.size:
            self.failed[failing] = True
            sub.active[failing] = False
            sub.potential[failing] = 0.0
            sub.fail(failing, release_bonds=p.failed_bonds == "release")
        self.awake = (self.rng.random(n) >= p.skip_rate) & ~self.failed
        self.heading = self.bias + np.radians(p.thrust_noise) * self.rng.standard_normal(n)

    def sense(self, view: FaceView) -> FaceView:
        """What the sensors of the view's modules report of it."""
        return view if self.rng is None else sense(view, self.params, self.rng)

    def carried_out(self, view: FaceView, faces: np.ndarray) -> np.ndarray:
        """The faces chosen on a sensed view that the modules do go through: none for a
        module asleep this step or failed, none into a face that is not in fact empty."""
        faces = np.where(self.awake[view._routing.rows], faces, -1)
        going = faces >= 0
        into = view.empty[np.arange(len(view)), np.maximum(faces, 0)]
        return np.where(going & into, faces, -1)

    @property
    def exact_motors(self) -> bool:
        """Whether the motors give exactly the thrust commanded (`actuate` changes nothing)."""
        return self.rng is None

    def actuate(self, force: np.ndarray) -> np.ndarray:
        """(n, 2) the thrust the motors give for the commanded `force` of every module."""
        if self.exact_motors:
            return force
        return rotate(force, self.heading) * self.factor[:, None]


def sense(view: FaceView, p: HardwareParams, rng: np.random.Generator) -> FaceView:
    """`view` as faulty sensors report it: each neighbour missed with ``face_miss_rate`` (the
    face reads empty), each empty face read blocked with ``face_phantom_rate``, the light
    direction turned by Gaussian noise, and lit and shadowed swapped with ``light_flip_rate``
    (no light, or a wall's shadow, stays so). Each draw is one module's own (a row). A missed
    neighbour's messages do not arrive either (the routing loses it too)."""
    routing, blocked = view._routing, view.blocked
    neighbour = routing.neighbour
    if p.face_miss_rate > 0:
        neighbour = np.where(rng.random(neighbour.shape) < p.face_miss_rate, -1, neighbour)
    if p.face_phantom_rate > 0:
        blocked = blocked | (view.empty & (rng.random(blocked.shape) < p.face_phantom_rate))
    occupied = neighbour >= 0
    light_dir, light = view.light_dir, view.light
    if p.light_noise > 0:
        light_dir = rotate(light_dir, np.radians(p.light_noise) * rng.standard_normal(len(view)))
    if p.light_flip_rate > 0:
        flip = rng.random(len(view)) < p.light_flip_rate
        swapped = np.where(light == LIGHT_LIT, LIGHT_SHADOWED, LIGHT_LIT)
        light = np.where(flip & (light != LIGHT_NONE), swapped, light).astype(view.light.dtype)
    return replace(view, occupied=occupied, blocked=blocked,
                   linked=view.linked & occupied & occupied[:, NEXT_FACE],
                   light_dir=light_dir, light=light,
                   _routing=replace(routing, neighbour=neighbour))


def rotate(vectors: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(n, 2) each vector turned by its angle (radians)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * vectors[:, 0] - s * vectors[:, 1],
                     s * vectors[:, 0] + c * vectors[:, 1]], axis=1)


class HardwareController:
    """A controller run on imperfect hardware: its rule reads what the sensors report, and
    its decisions are carried out as the motors and the world allow (`Hardware`)."""

    def __init__(self, controller, hardware: Hardware):
        self.inner, self.hardware = controller, hardware
        self.name, self.KEYS = controller.name, controller.KEYS
        self.idle_potential = float(getattr(controller, "idle_potential", 0.0))
        self.MEMORY_WORDS = memory_words(controller)

    def dormant_steps(self, view: FaceView, pick: np.ndarray) -> np.ndarray:
        hw = self.hardware
        return hw.carried_out(view, self.inner.dormant_steps(hw.sense(view), pick))

    def potentials(self, view: FaceView, channel: MessageChannel, rng: np.random.Generator
                   ) -> np.ndarray:
        return self.inner.potentials(self.hardware.sense(view), channel, rng)

    def revives(self, view: FaceView) -> np.ndarray:
        hw = self.hardware
        return self.inner.revives(hw.sense(view)) & hw.awake[view._routing.rows]

    def moves(self, view: FaceView, channel: MessageChannel, own_potential: np.ndarray,
              noise: np.ndarray) -> np.ndarray:
        hw = self.hardware
        return hw.carried_out(view, self.inner.moves(hw.sense(view), channel, own_potential,
                                                     noise))

    def goes_dormant(self, own_potential: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return self.inner.goes_dormant(own_potential, rng)

    def draw_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.inner.draw_uniform(rng, n)

    def draw_move_noise(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.inner.draw_move_noise(rng, n)


def fit(sub, params: dict, rng: np.random.Generator, imperfect: bool | None = None) -> None:
    """Give substrate `sub` (just built from `params` with `rng`) its hardware: perfect unless
    a hardware key says otherwise (or `imperfect`: tests install it at zero levels)."""
    settings = HardwareParams.from_world(params)
    if imperfect is None:
        imperfect = not settings.perfect
    sub.hardware = Hardware(settings, sub.n_modules, rng.spawn(1)[0] if imperfect else None)
    if imperfect:
        sub.controller = HardwareController(sub.controller, sub.hardware)
        sub.channel = LossyChannel(settings.msg_success_rate, sub.hardware.rng)
