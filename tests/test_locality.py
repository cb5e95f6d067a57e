"""Locality: after k exchange rounds a module's potential depends only on modules within k faces;
and `physswarm.testing.assert_local`, the check a controller author runs, passes the bundled
controllers and fails one that reads beyond its faces."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ScriptedRng, ScriptedUniform, lattice_view
from physswarm.core.contract import PerfectChannel
from physswarm.hardware.imperfect import HardwareParams, LossyChannel, sense
from physswarm.controllers import turing
from physswarm.core import registry
from physswarm.controllers.baseline import LightBaseline
from physswarm.controllers.turing import TuringController, TuringParams
from physswarm.testing import assert_local
from physswarm.core.geometry import HexGrid

SIZE = 30
GRID = HexGrid(SIZE, SIZE)
CENTRE = GRID.cell(15, 14)


def distances_from(cell: int, upto: int) -> np.ndarray:
    """Hex distance of every cell from `cell`, capped at upto + 1."""
    dist = np.full(GRID.size, upto + 1)
    dist[cell] = 0
    frontier = np.array([cell])
    for d in range(1, upto + 1):
        frontier = np.unique(GRID.neighbours[frontier])
        frontier = frontier[dist[frontier] > d]
        dist[frontier] = d
    return dist


def centre_potential(occupied: np.ndarray, picks_by_cell: np.ndarray, rounds: int,
                     hardware=None) -> float:
    """The centre module's potential; `hardware` = (msg_success_rate, face_miss_rate, loss
    draws by cell, miss draws by cell) reads through imperfect sensors and a lossy channel."""
    cells = np.flatnonzero(occupied)
    cells = np.r_[CENTRE, cells[cells != CENTRE]]  # the watched module is row 0
    view = lattice_view([tuple(GRID.col_row(c)) for c in cells], width=SIZE, height=SIZE)
    channel = PerfectChannel()
    if hardware is not None:
        success, miss, loss_draws, miss_draws = hardware
        view = sense(view, HardwareParams(face_miss_rate=miss), ScriptedUniform(miss_draws[cells]))
        channel = LossyChannel(success, ScriptedUniform(loss_draws[cells]))
    counts = turing.exchange_tokens(view, channel, TuringParams(X=8, rounds=rounds),
                                    ScriptedRng(picks_by_cell[cells]))
    return turing.potential(counts, 0.3)[0]


@settings(max_examples=150, deadline=None)
@given(k=st.integers(1, 4), seed=st.integers(0, 2**32 - 1), density=st.floats(0.3, 0.9))
def test_potential_ignores_modules_beyond_k_faces(k, seed, density):
    rng = np.random.default_rng(seed)
    dist = distances_from(CENTRE, k)
    occupied = (rng.random(GRID.size) < density) & (dist <= k + 3)
    occupied[CENTRE] = True
    picks = rng.integers(0, 6, size=(GRID.size, k))
    before = centre_potential(occupied, picks, k)
    changed = occupied.copy()
    far = dist > k
    changed[far] = rng.random(far.sum()) < 0.5  # rearrange everything beyond k faces
    assert centre_potential(changed, picks, k) == before


@settings(max_examples=60, deadline=None)
@given(k=st.integers(1, 4), seed=st.integers(0, 2**32 - 1), density=st.floats(0.3, 0.9),
       success=st.floats(0.3, 1.0), miss=st.floats(0.0, 0.3))
def test_locality_holds_with_lost_messages_and_missed_neighbours(k, seed, density, success, miss):
    """Each module's sensing and message draws are its own: still nothing beyond k faces
    reaches the centre's potential."""
    rng = np.random.default_rng(seed)
    dist = distances_from(CENTRE, k)
    occupied = (rng.random(GRID.size) < density) & (dist <= k + 3)
    occupied[CENTRE] = True
    picks = rng.integers(0, 6, size=(GRID.size, k))
    hardware = (success, miss, rng.random((GRID.size, k)), rng.random((GRID.size, 6)))
    before = centre_potential(occupied, picks, k, hardware)
    changed = occupied.copy()
    far = dist > k
    changed[far] = rng.random(far.sum()) < 0.5
    assert centre_potential(changed, picks, k, hardware) == before


def test_a_module_within_k_faces_does_change_it():
    dist = distances_from(CENTRE, 2)
    occupied = dist <= 2
    picks = np.zeros((GRID.size, 2), dtype=int)  # everyone reads its east face
    before = centre_potential(occupied, picks, 2)
    east_of_east = GRID.neighbours[GRID.neighbours[CENTRE, 0], 0]
    occupied[east_of_east] = False  # two faces away: its tokens arrive in round 2
    assert centre_potential(occupied, picks, 2) != before


# --- the author's check: physswarm.testing.assert_local ------------------------------------


#: Exchange rounds the generic check runs (a controller's default may be 20: slow to check).
ROUNDS = 3


def bundled_case(name: str) -> tuple[dict, int]:
    """The params and reach a bundled controller is checked with: a controller with a token
    exchange (a ``rounds`` key) runs `ROUNDS` rounds, whose tokens reach as many faces; one
    without reads its own faces only."""
    keys = registry.controller_class(name).KEYS
    return ({"rounds": ROUNDS}, ROUNDS) if "rounds" in keys else ({}, 1)


def test_every_bundled_controller_is_found_for_the_check():
    assert {"turing", "baseline"} <= set(registry.BUNDLED)


@pytest.mark.parametrize("name", sorted(registry.BUNDLED))
def test_every_bundled_controller_is_local(name):
    """Every controller the registry bundles, a new one too, without naming it here."""
    params, reach = bundled_case(name)
    assert_local(name, params=params, reach=reach)


@pytest.mark.parametrize("controller, params, reach", [
    (TuringController, {"rounds": 2, **TuringController.PROGRAM_COMPAT}, 3),  # first reader
    (LightBaseline, {}, 1),  # a class, not a name
    ("baseline", {"move_probability": 0.8}, 1),
])
def test_the_bundled_controllers_are_local_in_their_other_settings(controller, params, reach):
    assert_local(controller, params=params, reach=reach)


class UsesItsRowNumber(TuringController):
    def moves(self, view, channel, own_potential, noise):
        faces = super().moves(view, channel, own_potential, noise)
        return np.where(np.arange(len(view)) % 2 == 0, faces, -1)


class UsesTheNumberOfRows(TuringController):
    def potentials(self, view, channel, rng):
        return super().potentials(view, channel, rng) + 0.001 * len(view)


class ReadsAnotherRowsPotential(TuringController):
    def moves(self, view, channel, own_potential, noise):
        return super().moves(view, channel, np.roll(own_potential, 1), noise)


class ReadsTheRouting(TuringController):
    def revives(self, view):
        return view._routing.rows % 2 == 0


class DrawsOneNumberForAll(TuringController):
    def goes_dormant(self, own_potential, rng):
        return own_potential < rng.random()


@pytest.mark.parametrize("controller, problem", [
    (UsesItsRowNumber, "moves is not local"),
    (UsesTheNumberOfRows, "potentials is not local"),
    (ReadsAnotherRowsPotential, "moves is not local"),
    (ReadsTheRouting, "revives is not local"),
    (DrawsOneNumberForAll, "goes_dormant draws rng.random of size None, not one row per module"),
])
def test_a_controller_that_reads_beyond_its_faces_fails_the_check(controller, problem):
    with pytest.raises(AssertionError, match=problem) as info:
        assert_local(controller, params={"rounds": 3}, reach=3)
    assert controller.__qualname__ in str(info.value)


def test_a_potential_that_reaches_further_than_told_fails_the_check():
    """Three exchange rounds carry tokens three faces: checked as if they reached one, the
    potential changes with modules two and three faces away."""
    with pytest.raises(AssertionError, match="potentials is not local .+modules more than 1 face"):
        assert_local(TuringController, params={"rounds": 3}, reach=1)
