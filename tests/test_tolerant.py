"""The tolerant controller: a missed neighbour no longer lets a bridge go; against its
committed baseline; and, over seeds, a group that holds where the paper's rule splits."""

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import mannwhitneyu

from physswarm.controllers import tolerant as tolerant_rule
from physswarm.controllers import turing as turing_rule
from physswarm.controllers.tolerant import TolerantController
from physswarm.controllers.turing import TuringController
from physswarm.core.contract import PerfectChannel
from physswarm.core.view import Memory, routed_view
from physswarm.runner.run import make_substrate, run
from physswarm.scenario import world as worlds
from physswarm.testing import assert_no_regression

BASELINE = Path(__file__).parent / "baselines" / "tolerant-quick.json"

#: World keys of both controllers, the random force off (the decision is the guard's alone).
PARAMS = {key: spec.default for key, spec in TolerantController.KEYS.items()} | {"r": 0.0}


def one_module(neighbour: list[int], memory: Memory | None):
    """The view of module 0 with `neighbour` on its faces; module 1 broadcasts a potential
    of 2, the others 1 (module 0's own), so that a move round module 1 has a positive force."""
    nb = np.array([neighbour])
    occupied = nb >= 0
    return routed_view(np.array([0]), nb, np.array([0]), np.array([1.0, 2.0, 1.0, 1.0]), memory,
                       blocked=np.zeros((1, 6), bool), wall=np.zeros((1, 6), bool),
                       linked=occupied & np.roll(occupied, -1, axis=1),
                       light_dir=np.zeros((1, 2)), light=np.zeros(1, np.int8))


def decide(controller, views, noise) -> int:
    """The controller's move on the last of `views`, after a potential on each before it."""
    rng = np.random.default_rng(0)
    for view in views[:-1]:
        controller.potentials(view, PerfectChannel(), rng)
    return int(controller.moves(views[-1], PerfectChannel(), np.ones(1), noise)[0])


def test_a_missed_neighbour_lets_turing_break_a_bridge_and_tolerant_not():
    bridge, missed = [1, -1, -1, 2, -1, -1], [1, -1, -1, -1, -1, -1]  # face 3 missed
    noise = TuringController(PARAMS).draw_move_noise(np.random.default_rng(1), 1)
    turing = TuringController(PARAMS)
    assert decide(turing, [one_module(missed, None)], noise) in (1, 5)
    assert decide(turing, [one_module(bridge, None)], noise) == -1  # the guard, told the truth
    tolerant = TolerantController(PARAMS)
    memory = Memory.of_controller(tolerant, 1)
    assert decide(tolerant, [one_module(bridge, memory), one_module(missed, memory)], noise) == -1


def test_a_neighbour_remembered_after_it_left_refuses_no_safe_move_it_cannot_merge_runs():
    # faces 1 and 3 are two runs round face 2: only face 2 fills the gap. A neighbour once
    # remembered on face 2 would join them into one run and allow faces 0 and 4: refused.
    two_runs, stale = [-1, 1, -1, 2, -1, -1], [-1, 1, 3, 2, -1, -1]
    for seed in range(10):
        noise = TuringController(PARAMS).draw_move_noise(np.random.default_rng(seed), 1)
        tolerant = TolerantController(PARAMS)
        memory = Memory.of_controller(tolerant, 1)
        face = decide(tolerant, [one_module(stale, memory), one_module(two_runs, memory)], noise)
        assert face in (-1, 2)


def test_a_face_whose_neighbour_has_left_is_a_target_again():
    # a neighbour on face 2 was remembered and has left: faces 0 and 1 are one run, and the
    # guard allows face 2 with that neighbour gone (were it still there, the move would bump
    # into it), so the tolerant rule decides as the paper's rule does on what it senses now
    before, now = [2, 1, 3, -1, -1, -1], [2, 1, -1, -1, -1, -1]
    into_the_face = 0
    for seed in range(20):
        noise = TuringController(PARAMS).draw_move_noise(np.random.default_rng(seed), 1)
        expected = decide(TuringController(PARAMS), [one_module(now, None)], noise)
        into_the_face += expected == 2
        tolerant = TolerantController(PARAMS)
        memory = Memory.of_controller(tolerant, 1)
        assert decide(tolerant, [one_module(before, memory), one_module(now, memory)],
                      noise) == expected
    assert into_the_face >= 3  # the paper's rule does pick face 2 from here


def test_with_recall_0_and_on_a_safe_spot_it_moves_as_the_paper_s_rule():
    one_run = [1, 2, -1, -1, -1, -1]
    moved = 0
    for seed in range(10):
        noise = TuringController(PARAMS).draw_move_noise(np.random.default_rng(seed), 1)
        expected = decide(TuringController(PARAMS), [one_module(one_run, None)], noise)
        moved += expected >= 0
        for recall in (0, 1, 3):
            tolerant = TolerantController(PARAMS | {"recall": recall})
            memory = Memory.of_controller(tolerant, 1)
            views = [one_module(one_run, memory), one_module(one_run, memory)]
            assert decide(tolerant, views, noise) == expected
    assert moved >= 3  # the paper's rule does move from this spot


def test_a_view_of_no_modules_reads_and_writes_no_memory():
    """The disks ask for the moves of no module when none may move in a round."""
    tolerant = TolerantController(PARAMS)
    memory = Memory.of_controller(tolerant, 3)
    view = routed_view(np.zeros(0, int), np.zeros((0, 6), int), np.zeros(3, int), np.ones(3),
                       memory, blocked=np.zeros((0, 6), bool), wall=np.zeros((0, 6), bool),
                       linked=np.zeros((0, 6), bool), light_dir=np.zeros((0, 2)),
                       light=np.zeros(0, np.int8))
    noise = tolerant.draw_move_noise(np.random.default_rng(0), 0)
    assert tolerant.moves(view, PerfectChannel(), np.zeros(0), noise).shape == (0,)
    assert tolerant.potentials(view, PerfectChannel(), np.random.default_rng(0)).shape == (0,)


def ring_round_a_failed_module(leave_out: int | None = None):
    """A lattice with six active modules round an inactive one (a failed module: its cell
    reads blocked), every other module far away and alone; with `leave_out`, that member of
    the ring too. Returns the ring's view and, per row, the face its blocked cell is on."""
    sub = make_substrate("lattice", worlds.validate({"R": 2, "light": False,
                                                     "controller": "tolerant"}),
                         np.random.default_rng(0))
    around = sub.grid.neighbours
    centre = next(m for m in range(sub.n_modules) if (sub.occupant[around[sub.cell[m]]] >= 0).all())
    ring = [int(m) for m in sub.occupant[around[sub.cell[centre]]]]
    blocked_face = [(k + 3) % 6 for k in range(6)]  # the member on the centre's face k
    if leave_out is not None:
        del ring[leave_out], blocked_face[leave_out]
    alone = [m for m in range(sub.n_modules) if m != centre and m not in ring]
    for i, m in enumerate(alone):
        sub.occupant[sub.cell[m]] = -1
        sub.cell[m] = sub.grid.cell(2 + 4 * i, 2)
        sub.occupant[sub.cell[m]] = m
    sub.active[centre] = False
    return sub.view(np.array(ring)), blocked_face


def test_a_ring_round_a_failed_module_is_found_closed_and_only_one_member_may_leave_it():
    view, blocked_face = ring_round_a_failed_module()
    rings = tolerant_rule.closed_rings(view, PerfectChannel())
    assert rings.tolist() == [1 << face for face in blocked_face]
    # the paper's rule: each member sees two runs, one each side of the failed module: frozen
    assert turing_rule.allowed_targets(view).tolist() == [0] * 6
    allowed = turing_rule.allowed_targets(tolerant_rule.ring_merged(view, rings))
    leaves = [face == tolerant_rule.RING_EXIT_FACE for face in blocked_face]
    assert [bool(a) for a in allowed] == leaves
    # and with a member gone the ring is open: no count comes round, nothing changes
    view, _ = ring_round_a_failed_module(leave_out=2)
    rings = tolerant_rule.closed_rings(view, PerfectChannel())
    assert rings.tolist() == [0] * 5
    np.testing.assert_array_equal(
        turing_rule.allowed_targets(tolerant_rule.ring_merged(view, rings)),
        turing_rule.allowed_targets(view))


#: The quick suite's small light case: 37 modules, 14 cells from the light.
SMALL_LIGHT = ["R=3", "width=30", "height=20", "start=[24,10]", "light_source=[10,10]"]


def largest_share(controller: str, seed: int) -> float:
    world = worlds.load("light", [*SMALL_LIGHT, "face_miss_rate=0.2", "stop_at_light=false",
                                  f"controller={controller}"])
    return run(world, substrate="lattice", seed=seed, steps=400).summary[
        "largest_group_share_final"]


def test_with_a_fifth_of_the_faces_missed_the_group_holds_where_turing_splits():
    """Seeds 0-7, lattice, 400 steps: the largest group's share at the end is higher with
    tolerant (one-sided Mann-Whitney) and at least 0.9 (holds) in 6 of the 8 seeds; the
    paper's rule, with the same misses, holds in at most half of them (2 of 8 when written,
    its shares 0.76-0.97; tolerant 8 of 8, 0.97-1)."""
    seeds = range(8)
    tolerant = [largest_share("tolerant", seed) for seed in seeds]
    paper = [largest_share("turing", seed) for seed in seeds]
    assert mannwhitneyu(tolerant, paper, alternative="greater").pvalue < 0.01, (tolerant, paper)
    assert sum(share >= 0.9 for share in tolerant) >= 6, tolerant
    assert sum(share >= 0.9 for share in paper) <= 4, paper


@pytest.mark.parametrize("substrate", [
    "lattice", pytest.param("physics", marks=pytest.mark.skipif(
        not os.environ.get("PHYSSWARM_SLOW"), reason="opt-in: PHYSSWARM_SLOW=1"))])
def test_tolerant_passes_its_committed_baseline(substrate, tmp_path):
    assert_no_regression(BASELINE, controller="tolerant", substrates=[substrate],
                         store=tmp_path / "store")
