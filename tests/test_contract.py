"""The controller contract: choosing a controller, its declared keys, the message channel, and
clear errors for a controller that breaks the contract, on both substrates."""

import dataclasses
from importlib.metadata import EntryPoint

import numpy as np
import pytest

from conftest import face_view
from physswarm.core import registry
from physswarm.scenario import world as worlds
from physswarm.core.contract import ControllerError, PerfectChannel, Rounds, deliver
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

    def potentials(self, view, channel, rng):
        return np.full(len(view), self.value)

    def moves(self, view, channel, own_potential, noise):
        return np.full(len(view), -1)

    def goes_dormant(self, own_potential, rng):
        return np.zeros(own_potential.size, bool)


class WrongShape(Stay):
    def moves(self, view, channel, own_potential, noise):
        return np.full(len(view) + 1, -1)


class FaceOutOfRange(Stay):
    def moves(self, view, channel, own_potential, noise):
        return np.full(len(view), 6)


class IntoANeighbour(Stay):
    def moves(self, view, channel, own_potential, noise):
        return np.where(view.occupied.any(axis=1), view.occupied.argmax(axis=1), -1)


class NotANumber(Stay):
    def potentials(self, view, channel, rng):
        return np.full(len(view), np.nan)


class BlindsItsView(Stay):
    """Issue 20's hostile plug-in: it marks every face of the view it was handed empty (forcing
    the frozen view, its arrays being read-only), then moves into an occupied face."""

    def moves(self, view, channel, own_potential, noise):
        into = np.where(view.occupied.any(axis=1), view.occupied.argmax(axis=1), -1)
        for face_field in ("occupied", "blocked"):
            object.__setattr__(view, face_field, np.zeros_like(view.occupied))
        return into


class WritesIntoItsView(Stay):
    def moves(self, view, channel, own_potential, noise):
        view.occupied[:] = False
        return np.full(len(view), -1)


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
    ("BlindsItsView", "moves chose face"),  # checked against the view as it was handed
    ("WritesIntoItsView", "moves wrote into its view, whose arrays are read-only"),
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


def test_the_perfect_channel_delivers_every_message_from_an_active_neighbour_by_face():
    view = face_view([[1, -1, -1, 2, -1, -1], [-1, -1, -1, 0, -1, -1], [0, -1, -1, -1, -1, -1]],
                     broadcast=[10.0, 11.0, 12.0])
    read, arrived = PerfectChannel().read(view)
    np.testing.assert_array_equal(arrived, view.occupied)
    np.testing.assert_array_equal(read[0], [11, 0, 0, 12, 0, 0])
    exchange = PerfectChannel().exchange(view, np.array([[0, 1, 3], [3, 3, 0], [0, 0, 0]]))
    held = np.array([[100.0], [101.0], [102.0]])  # what each row holds, per row
    tokens, arrived = exchange.round(0, held)
    np.testing.assert_array_equal(tokens[:, 0], [101, 100, 100])
    np.testing.assert_array_equal(exchange.round(1, held)[1], [False, True, True])
    np.testing.assert_array_equal(exchange.round(2, held, fill=-1)[0][:, 0], [102, -1, 100])


def test_a_neighbour_read_by_several_in_a_round_gives_only_to_the_first_in_the_sweep():
    view = face_view([[1, -1, -1, -1, -1, -1], [-1, -1, -1, 0, -1, -1], [-1, -1, -1, 1, -1, -1]])
    faces = np.array([[0], [3], [3]])  # rows 0 and 2 both read row 1
    held = np.array([[5.0], [6.0], [7.0]])
    for rank, first in (([0, 1, 2], 0), ([2, 1, 0], 2)):
        ranked = dataclasses.replace(
            view, _routing=dataclasses.replace(view._routing, scan_rank=np.array(rank)))
        tokens, arrived = PerfectChannel().exchange(ranked, faces, first_reader_only=True).round(
            0, held)
        np.testing.assert_array_equal(arrived, [first == 0, True, first == 2])
        assert tokens[first, 0] == 6.0 and tokens[2 - first, 0] == 0.0


def test_a_lost_message_reads_as_nothing_in_the_exchange_and_the_move_force():
    class Deaf(PerfectChannel):
        def exchange(self, view, faces, first_reader_only=False):
            return Rounds(view, np.full(faces.shape, -1), first_reader_only)

        def read(self, view, fill=0):
            return deliver(view, np.zeros(view.occupied.shape, bool), fill)

    P = np.array([5.0, 1.0])
    view = face_view([[1, -1, -1, -1, -1, -1], [-1, -1, -1, 0, -1, -1]], broadcast=P)
    counts = turing.exchange_tokens(view, Deaf(), turing.TuringParams(), np.random.default_rng(1))
    np.testing.assert_array_equal(counts[:, 0], [1, 1])
    assert counts[:, 1:].sum() == 0  # nothing arrived: only the module's own token
    heard = turing.move_force(view, P[[0]], *Deaf().read(view), np.array([1]), np.zeros(1),
                              turing.TuringParams(p=8, r=0))
    assert heard[0] == pytest.approx(0.0)  # no neighbour heard: no attraction at all


def test_a_view_is_read_only_and_names_no_module():
    view = face_view([[1, -1, -1, -1, -1, -1], [-1, -1, -1, 0, -1, -1]], broadcast=[1.0, 2.0])
    public = [f.name for f in dataclasses.fields(view) if not f.name.startswith("_")]
    assert "neighbour" not in public and "rows" not in public and "scan_rank" not in public
    for name in public:
        array = getattr(view, name)
        if array is not None:
            with pytest.raises(ValueError, match="read-only"):
                array[...] = 0
    with pytest.raises(ValueError, match="read-only"):  # the substrate's potentials
        view._routing.broadcast[...] = 0


def test_the_baseline_controller_moves_towards_the_light_under_the_guard():
    # two modules side by side, light straight up (+y) for both
    view = face_view([[1, -1, -1, -1, -1, -1], [-1, -1, -1, 0, -1, -1]],
                     light_dir=[[0, 1], [0, 1]], light=[2, 2], broadcast=np.zeros(2))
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
