"""Subclassing the bundled rule: an overridden phase is what runs, on both substrates; the
lattice's compiled moves stand in for the parent's `moves` only while nothing they cover is
overridden; a subclass keeps its parent's world keys."""

from __future__ import annotations

import numpy as np
import pytest

from physswarm.controllers.turing import TuringController
from physswarm.core import registry
from physswarm.core.contract import ControllerError
from physswarm.core.keys import Key
from physswarm.scenario import world as worlds
from physswarm.substrates.lattice import substrate as lattice

#: 19 modules, the light 8 cells away; on the lattice `compat = "program"` gives the light in
#: the program's frame, where the bundled controller's moves take the compiled loop.
SMALL = {"R": 2, "width": 20, "height": 20, "start": [12, 10], "light_source": [4, 10]}


class Frozen(TuringController):
    """No module ever moves: `moves` overridden (and counted)."""

    name = "frozen"

    def __init__(self, params):
        super().__init__(params)
        self.calls = 0

    def moves(self, view, channel, own_potential, noise):
        self.calls += 1
        return np.full(len(view), -1)


class OwnNoise(TuringController):
    """Its own move draws: the compiled decision, which reads the parent's, cannot stand in."""

    def draw_move_noise(self, rng, n):
        return super().draw_move_noise(rng, n)


class NeverDormant(TuringController):
    """A phase the compiled decision does not cover: it may still be used."""

    def goes_dormant(self, own_potential, rng):
        return np.zeros(own_potential.size, dtype=bool)


class OwnCompiled(Frozen):
    """Overrides `moves` and offers its own compiled decision, which is then used."""

    def compiled_moves(self):
        return TuringController.compiled_moves(self)


class Forwarding:
    """A wrapper that hands on every attribute of the controller inside (as a checking or an
    imperfect-hardware wrapper might)."""

    def __init__(self, inner):
        self.inner = inner

    def __getattr__(self, name):
        return getattr(self.inner, name)


def _build(substrate: str, controller_class, wrap=False, **params):
    world = worlds.validate({**SMALL, **params})
    controller = controller_class(world.params)
    built = registry.substrate(substrate).build(world, Forwarding(controller) if wrap else
                                                controller, np.random.default_rng(0))
    return built, controller


@pytest.mark.parametrize("substrate, params, wrap", [
    ("lattice", {"compat": "program"}, False),  # where the bundled rule's moves are compiled
    ("lattice", {"compat": "program"}, True),
    ("lattice", {}, False),
    ("physics", {}, False),
])
def test_an_overridden_moves_is_what_moves_the_modules(substrate, params, wrap):
    sub, controller = _build(substrate, Frozen, wrap, **params)
    rng = np.random.default_rng(1)
    start = sub.snapshot(0).positions.copy()
    for step in range(1, 16):
        sub.step(rng)
        assert sub.snapshot(step).moves_started == 0
    assert controller.calls >= 15  # at least once a step
    np.testing.assert_allclose(sub.snapshot(15).positions, start, atol=0.3)


def test_the_bundled_rule_itself_does_move_in_that_world():
    """(So that the frozen runs above say something.)"""
    sub, _ = _build("lattice", TuringController, compat="program")
    rng = np.random.default_rng(1)
    moved = 0
    for step in range(1, 16):
        sub.step(rng)
        moved += sub.snapshot(step).moves_started
    assert moved > 15


@pytest.mark.parametrize("controller_class, compiled", [
    (TuringController, True), (NeverDormant, True), (OwnCompiled, True),
    (Frozen, False), (OwnNoise, False),
])
def test_the_compiled_moves_are_used_only_when_nothing_they_cover_is_overridden(
        controller_class, compiled, monkeypatch):
    world = worlds.validate({**SMALL, "compat": "program"})
    offered = lattice.compiled_offer(controller_class(world.params))
    assert (offered is not None) == compiled
    calls = []
    act = lattice.LatticeSubstrate._act_compiled
    monkeypatch.setattr(lattice.LatticeSubstrate, "_act_compiled",
                        lambda self, *a: calls.append(1) or act(self, *a))
    sub, _ = _build("lattice", controller_class, compat="program")
    rng = np.random.default_rng(1)
    for _ in range(5):
        sub.step(rng)
    assert len(calls) == (5 if compiled else 0)


def test_a_subclass_that_does_not_merge_its_parents_keys_is_told_to():
    class Forgetful(TuringController):
        KEYS = {"calm": Key(int, 3, "0..6", lambda v: 0 <= v <= 6, "own key")}

    class Merged(TuringController):
        KEYS = {**TuringController.KEYS,
                "calm": Key(int, 3, "0..6", lambda v: 0 <= v <= 6, "own key")}

    with pytest.raises(ControllerError) as info:
        registry._check(Forgetful, "mine.py:Forgetful")
    message = str(info.value)
    assert message.startswith("'mine.py:Forgetful' declares KEYS without its parent "
                              "TuringController's (p, l, r, ")
    assert message.endswith("merge them, KEYS = {**TuringController.KEYS, ...}")
    assert "\n" not in message
    registry._check(Merged, "mine.py:Merged")  # no error
