"""The controller contract: choosing a controller, its declared keys, the message channel, and
clear errors for a controller that breaks the contract, on both substrates."""

from importlib.metadata import EntryPoint

import numpy as np
import pytest

from conftest import face_view
from physswarm.core import registry
from physswarm.scenario import world as worlds
from physswarm.core.contract import ControllerError, PerfectChannel
from physswarm.controllers import turing
from physswarm.core.keys import Key
from physswarm.runner.run import SUBSTRATES, run


class Stay:
    """A plug-in controller that never moves: the smallest thing that meets the contract."""

    name = "stay"
    KEYS = {"stay_value": Key((int, float), 1.0, "any number", lambda v: True,
                                     "what it broadcasts")}

    def __init__(self, params):
        self.value = params["stay_value"]

    revives = staticmethod(turing.revives)
    dormant_steps = staticmethod(turing.dormant_steps)
    draw_uniform = staticmethod(turing.draw_uniform)
    draw_move_noise = staticmethod(turing.draw_move_noise)

    def potentials(self, view, channel, n_modules, rng):
        out = np.zeros(n_modules)
        out[view.rows] = self.value
        return out

    def moves(self, view, channel, potential_of, noise):
        return np.full(len(view), -1)

    def goes_dormant(self, own_potential, rng):
        return np.zeros(own_potential.size, bool)


class WrongShape(Stay):
    def moves(self, view, channel, potential_of, noise):
        return np.full(len(view) + 1, -1)


class FaceOutOfRange(Stay):
    def moves(self, view, channel, potential_of, noise):
        return np.full(len(view), 6)


class IntoANeighbour(Stay):
    def moves(self, view, channel, potential_of, noise):
        return np.where(view.occupied.any(axis=1), view.occupied.argmax(axis=1), -1)


class NotANumber(Stay):
    def potentials(self, view, channel, n_modules, rng):
        return np.full(n_modules, np.nan)


class NoKeys:
    revives = dormant_steps = draw_uniform = draw_move_noise = potentials = moves = \
        goes_dormant = staticmethod(lambda *a: None)


class NotAController:
    pass


class OwnsSteps(Stay):
    KEYS = {**Stay.KEYS, "steps": Stay.KEYS["stay_value"]}


def _world(controller, *overrides):
    return worlds.load("light", ["R=2", f'controller="{controller}"', *overrides])


@pytest.mark.parametrize("substrate", SUBSTRATES)
def test_a_plugin_controller_by_module_and_class_runs_and_declares_its_keys(substrate):
    world = _world("test_contract:Stay", "stay_value=3")
    assert world.params["stay_value"] == 3.0 and "p" not in world.params  # Turing's keys left out
    result = run(world, substrate=substrate, seed=0, steps=5, progress=False)
    assert result.summary["moves_per_step"] == 0.0
    assert result.summary["params"]["controller"] == "test_contract:Stay"


@pytest.mark.parametrize("broken, problem", [
    ("WrongShape", "moves returned shape"),
    ("FaceOutOfRange", "moves returned face 6"),
    ("IntoANeighbour", "not empty in the view"),
    ("NotANumber", "potentials returned a value that is not finite"),
])
@pytest.mark.parametrize("substrate", SUBSTRATES)
def test_a_controller_that_breaks_the_contract_is_a_clear_error_naming_it(broken, problem,
                                                                         substrate):
    with pytest.raises(ControllerError) as info:
        run(_world(f"test_contract:{broken}"), substrate=substrate, seed=0, steps=3,
            progress=False)
    message = str(info.value)
    assert f"controller 'test_contract:{broken}'" in message and problem in message
    assert "\n" not in message


@pytest.mark.parametrize("name, problem", [
    ("nowhere", "unknown controller"),
    ("no_such_module:Thing", "cannot load"),
    ("test_contract:Missing", "cannot load"),
    ("test_contract:NoKeys", "does not declare its world keys"),
    ("test_contract:NotAController", "is not a controller: it lacks dormant_steps"),
    ("test_contract:OwnsSteps", "keys the simulator owns (steps)"),
])
def test_a_controller_that_cannot_be_used_is_a_one_line_world_error(name, problem):
    with pytest.raises(worlds.WorldError) as info:
        _world(name)
    assert "'controller'" in str(info.value) and problem in str(info.value)


def test_a_controller_registered_under_the_entry_point_group_is_found(monkeypatch):
    found = [EntryPoint("stay-here", "test_contract:Stay", registry.ENTRY_POINT_GROUP)]
    monkeypatch.setattr(registry, "entry_points",
                        lambda group: found if group == registry.ENTRY_POINT_GROUP else [])
    registry.controller_class.cache_clear()
    try:
        assert registry.controller_class("stay-here") is Stay
    finally:
        registry.controller_class.cache_clear()


def test_keys_of_another_controller_are_left_out_from_a_file_but_refused_from_the_command_line(
        tmp_path):
    world = worlds.load("aggregate", ['controller="baseline"'])  # aggregate.toml sets p, r, w
    assert "p" not in world.params and world.params["move_probability"] == 0.5
    with pytest.raises(worlds.WorldError, match="'p' is not read by controller 'baseline'"):
        worlds.load("aggregate", ['controller="baseline"', "p=0"])
    path = tmp_path / "odd.toml"
    path.write_text('controller = "baseline"\np = -1\n')  # still checked against its declaration
    with pytest.raises(worlds.WorldError, match="'p' = -1 is out of range"):
        worlds.load(str(path))


def test_every_default_is_the_declared_one():
    params = worlds.load("light").params
    assert turing.TuringParams() == turing.TuringParams.from_world(
        {**params, **{key: spec.default for key, spec in turing.KEYS.items()}})
    assert all(worlds.validate({}).params[key] == spec.default
               for key, spec in worlds.schema().items())


def test_the_perfect_channel_delivers_every_message_from_an_active_neighbour():
    view = face_view([[1, -1, -1, 2, -1, -1], [-1, -1, -1, 0, -1, -1], [0, -1, -1, -1, -1, -1]])
    values = np.array([10.0, 11.0, 12.0])
    read, arrived = PerfectChannel().read(view, values)
    np.testing.assert_array_equal(arrived, view.occupied)
    np.testing.assert_array_equal(read[0], [11, 0, 0, 12, 0, 0])
    senders = PerfectChannel().senders(view, np.array([[0, 1, 3], [3, 3, 0], [0, 0, 0]]))
    np.testing.assert_array_equal(senders, [[1, -1, 2], [0, 0, -1], [0, 0, 0]])


def test_a_lost_message_reads_as_nothing_in_the_exchange_and_the_move_force():
    class Deaf(PerfectChannel):
        def senders(self, view, faces):
            return np.full(faces.shape, -1)

        def read(self, view, values, fill=0):
            heard = np.zeros(view.neighbour.shape, bool)
            return np.full(view.neighbour.shape, float(fill)), heard

    view = face_view([[1, -1, -1, -1, -1, -1], [-1, -1, -1, 0, -1, -1]])
    counts = turing.exchange_tokens(view, Deaf(), 2, turing.TuringParams(), np.random.default_rng(1))
    np.testing.assert_array_equal(counts[:, 0], [1, 1])
    assert counts[:, 1:].sum() == 0  # nothing arrived: only the module's own token
    P = np.array([5.0, 1.0])
    heard = turing.move_force(view, P[[0]], *Deaf().read(view, P), np.array([1]), np.zeros(1),
                              turing.TuringParams(p=8, r=0))
    assert heard[0] == pytest.approx(0.0)  # no neighbour heard: no attraction at all


def test_the_baseline_controller_moves_towards_the_light_under_the_guard():
    # two modules side by side, light straight up (+y) for both
    view = face_view([[1, -1, -1, -1, -1, -1], [-1, -1, -1, 0, -1, -1]],
                     light_dir=[[0, 1], [0, 1]], light=[2, 2])
    ctl = registry.controller_class("baseline")({"move_probability": 1.0})
    faces = ctl.moves(view, PerfectChannel(), np.zeros(2), np.zeros((2, 2)))
    np.testing.assert_array_equal(faces, [1, 2])  # the allowed faces nearest to "up"
    assert (ctl.moves(view, PerfectChannel(), np.zeros(2), np.ones((2, 2))) == -1).all()


@pytest.mark.parametrize("substrate", SUBSTRATES)
def test_moves_completed_and_started_mean_the_same_on_both_substrates(substrate):
    from physswarm.runner.run import make_substrate

    sub = make_substrate(substrate, worlds.load("light", ["R=3"]), np.random.default_rng(2))
    abandoned_before, started, completed = 0, 0, 0
    for step in range(1, 31):
        sub.step(np.random.default_rng(step))
        snap = sub.snapshot(step)
        abandoned = snap.extra.get("moves_abandoned", 0)
        # every move ends within its step: it arrives or, on disks only, is abandoned
        assert snap.moves_started == snap.moves_completed + abandoned - abandoned_before
        abandoned_before = abandoned
        started, completed = started + snap.moves_started, completed + snap.moves_completed
    assert completed > 30
    if substrate == "lattice":
        assert started == completed
