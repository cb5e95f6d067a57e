"""Locality: after k exchange rounds a module's potential depends only on modules within k faces."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ScriptedRng, ScriptedUniform, lattice_view
from physswarm.core.contract import PerfectChannel
from physswarm.hardware.imperfect import HardwareParams, LossyChannel, sense
from physswarm.controllers import turing
from physswarm.controllers.turing import TuringParams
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
