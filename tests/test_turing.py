"""The controller's pieces, each against values worked out by hand."""

import dataclasses
from math import comb

import numpy as np
import pytest

from conftest import ScriptedRng, face_view, lattice_view
from physswarm.core.contract import PerfectChannel
from physswarm.controllers import turing
from physswarm.controllers.turing import TuringParams
from physswarm.core.view import FACE_DIRECTIONS, LIGHT_LIT, LIGHT_NONE, LIGHT_SHADOWED

# --- token exchange ------------------------------------------------------------------------


def exchange(view, picks, **params):
    prm = TuringParams(**params)
    return turing.exchange_tokens(view, PerfectChannel(), prm, ScriptedRng(picks))


def test_two_modules_three_rounds_by_hand():
    view = lattice_view([(5, 4), (6, 4)])  # B is on A's face 0, A on B's face 3
    counts = exchange(view, [[0, 0, 0], [3, 3, 3]], X=4, rounds=3)
    # round 1: [1,1]; round 2: [1,1] + [0,1,1] = [1,2,1]; round 3: [1,2,1] + [0,1,2,1]
    np.testing.assert_array_equal(counts, [[1, 3, 3, 1], [1, 3, 3, 1]])
    # P = tokens 1..2 - w * tokens 1..4 = 4 - 0.2 * 8
    np.testing.assert_allclose(turing.potential(counts, 0.2), [2.4, 2.4])


def test_two_modules_twenty_rounds_give_binomial_counts():
    view = lattice_view([(5, 4), (6, 4)])
    counts = exchange(view, np.array([[0] * 20, [3] * 20]), X=20, rounds=20)
    expected = [comb(20, j) for j in range(20)]  # value v counts C(20, v-1); value 21 drops out
    np.testing.assert_array_equal(counts[0], expected)
    # sum_{j<10} C(20, j) = (2^20 - C(20, 10)) / 2 = 431910; all kept tokens 2^20 - 1
    assert turing.potential(counts, 0.2)[0] == pytest.approx(431910 - 0.2 * 1048575)


def test_line_of_three_by_hand():
    view = lattice_view([(5, 4), (6, 4), (7, 4)])  # A - B - C along face 0
    # A reads B twice; B reads C, then an empty face; C reads B twice.
    counts = exchange(view, [[0, 0], [0, 1], [3, 3]], X=4, rounds=2)
    np.testing.assert_array_equal(counts, [[1, 2, 1, 0], [1, 1, 0, 0], [1, 2, 1, 0]])
    np.testing.assert_allclose(turing.potential(counts, 0.25), [3 - 1, 2 - 0.5, 3 - 1])


def test_full_hexagon_of_seven_by_hand():
    centre = (10, 10)  # even row
    ring = [(11, 10), (10, 11), (9, 11), (9, 10), (9, 9), (10, 9)]  # centre's faces 0..5
    view = lattice_view([centre] + ring)
    assert list(view._routing.neighbour[0]) == [1, 2, 3, 4, 5, 6] and view.occupied[0].all()
    k = np.arange(6)
    # Round 1 all read the centre (ring k sees it on face k+3) / the centre reads ring 0.
    # Round 2 even ring modules read ring k+1 (face k+2), odd ones an empty outer face (k);
    # the centre reads ring 1. Round 3 all read the centre again; the centre reads ring 2.
    ring_picks = np.stack([(k + 3) % 6, np.where(k % 2 == 0, (k + 2) % 6, k), (k + 3) % 6], axis=1)
    counts = exchange(view, np.vstack([[0, 1, 2], ring_picks]), X=4, rounds=3)
    # after 1: everyone [1,1]; after 2: centre, even ring [1,2,1], odd ring [1,1];
    # after 3: centre [1,2,1]+[0,1,2,1], even ring the same, odd ring [1,1]+[0,1,2,1].
    np.testing.assert_array_equal(counts[0], [1, 3, 3, 1])
    np.testing.assert_array_equal(counts[1::2], [[1, 3, 3, 1]] * 3)
    np.testing.assert_array_equal(counts[2::2], [[1, 2, 2, 1]] * 3)


def test_tokens_older_than_X_drop_out():
    view = lattice_view([(5, 4), (6, 4)])
    counts = exchange(view, [[0, 0, 0], [3, 3, 3]], X=2, rounds=3)
    # [1,1] -> [1,2] (value 3 dropped) -> [1,3]
    np.testing.assert_array_equal(counts, [[1, 3], [1, 3]])


def test_program_variant_loses_own_token_and_isolated_module_has_zero_potential():
    view = lattice_view([(5, 4), (6, 4), (15, 15)])
    counts = exchange(view, [[0, 0], [3, 3], [0, 0]], X=4, rounds=2, exchange="program")
    # round 1: only what was read, [0,1]; round 2: buffer [0,1] + read [0,0,1]
    np.testing.assert_array_equal(counts, [[0, 1, 1, 0], [0, 1, 1, 0], [0, 0, 0, 0]])
    assert turing.potential(counts, 0.2)[2] == 0.0


def test_program_variant_gives_a_neighbour_only_to_its_first_reader():
    view = lattice_view([(5, 4), (6, 4), (7, 4)])  # A and C both read B; A comes first
    counts = exchange(view, [[0], [3], [3]], X=4, rounds=1, exchange="program")
    np.testing.assert_array_equal(counts, [[0, 1, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0]])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_program_variant_on_a_crowd_matches_a_by_hand_reading(seed):
    # 40 of the 64 cells of an 8 x 8 patch, random faces read over 6 rounds, scan ranks
    # shuffled: each round the buffer (never cleared) gains, for each module read, its reader
    # first by rank only
    rng = np.random.default_rng(seed)
    n, rounds, X = 40, 6, 8
    cells = [divmod(int(c), 8) for c in rng.permutation(64)[:n]]
    view = lattice_view(cells)
    rank = rng.permutation(n)
    view = dataclasses.replace(view, _routing=dataclasses.replace(view._routing, scan_rank=rank))
    picks = rng.integers(0, 6, size=(n, rounds))
    sources = np.take_along_axis(view._routing.neighbour, picks, axis=1)  # -1: nothing
    assert (sources >= 0).mean() > 0.3  # a crowd: many reads find a neighbour
    counts = np.zeros((n, X))
    counts[:, 0] = 1
    buffer = np.zeros_like(counts)
    for t in range(rounds):
        for s in set(sources[:, t]) - {-1}:
            first = min(np.flatnonzero(sources[:, t] == s), key=lambda i: rank[i])
            buffer[first, 1:] += counts[s, :-1]
        counts = buffer.copy()
    np.testing.assert_array_equal(exchange(view, picks, X=X, rounds=rounds, exchange="program"),
                                  counts)


def test_a_neighbour_outside_the_exchange_sends_no_tokens():
    view = lattice_view([(5, 4), (6, 4)], rows=[0])  # module 1 on face 0 is not in the view
    counts = exchange(view, [[0, 0, 0]], X=4, rounds=3)
    np.testing.assert_array_equal(counts, [[1, 0, 0, 0]])


# --- guard and candidates -------------------------------------------------------------------


def allowed(neighbour_faces, blocked_faces=(), unlinked=(), guard="program"):
    nb = np.full((1, 6), -1)
    nb[0, list(neighbour_faces)] = 1
    blocked = np.zeros((1, 6), bool)
    blocked[0, list(blocked_faces)] = True
    occ = nb >= 0
    linked = occ & np.roll(occ, -1, axis=1)
    for k in unlinked:
        linked[0, k] = False
    view = face_view(nb, blocked=blocked, linked=linked)
    bits = turing.allowed_targets(view, guard)[0]
    rule = turing.guard_rule(view.occupied, view.empty, view.linked, guard)[0]
    assert bits == turing.face_bits(rule[None])[0]
    return set(np.flatnonzero(rule))


@pytest.mark.parametrize("faces, expected", [
    ((0,), {1, 5}),  # one neighbour: slide round it either way
    ((0, 1), {2, 5}),  # one contiguous run
    ((0, 2), {1}),  # two runs, one empty face between: only that face
    ((0, 3), set()),  # two runs, no single-face gap
    ((0, 2, 4), set()),  # three runs
    ((0, 1, 3), {2}),
    ((0, 1, 2, 4), {3, 5}),  # four neighbours: no guard in the program
])
def test_guard_at_two_and_three_neighbours(faces, expected):
    assert allowed(faces) == expected


def test_walls_and_dormant_modules_are_not_targets():
    assert allowed((0,), blocked_faces=(1,)) == {5}


def test_link_aware_contiguity():
    assert allowed((0, 1), unlinked=(0,)) == set()  # two disks that do not touch: two runs
    # four neighbours in three runs: unguarded in the program, held by guard="every"
    assert allowed((0, 1, 3, 4), unlinked=(0,)) == {2, 5}
    assert allowed((0, 1, 3, 4), unlinked=(0,), guard="every") == set()


def test_guard_table_matches_rule_on_random_views(rng):
    occ = rng.random((2000, 6)) < 0.5
    empty = ~occ & (rng.random((2000, 6)) < 0.8)
    linked = occ & np.roll(occ, -1, axis=1) & (rng.random((2000, 6)) < 0.8)
    nb = np.where(occ, 1, -1)
    view = face_view(nb, blocked=~occ & ~empty, linked=linked)
    for guard in ("program", "every"):
        rule = turing.guard_rule(occ, empty, linked, guard)
        np.testing.assert_array_equal(turing.allowed_targets(view, guard), turing.face_bits(rule))


def test_candidate_choice_is_uniform(rng):
    bits = np.full(30000, turing.face_bits(np.array([[0, 1, 0, 0, 1, 1]], bool))[0])
    faces = turing.choose_face(bits, rng.random(bits.size))
    counts = np.bincount(faces, minlength=6)
    assert counts[[0, 2, 3]].sum() == 0
    np.testing.assert_allclose(counts[[1, 4, 5]] / bits.size, 1 / 3, atol=0.015)


# --- forces and the decision ----------------------------------------------------------------


def test_potential_attraction_by_hand():
    nb = np.array([[1, -1, -1, -1, 2, -1]])
    P = np.array([10.0, 20.0, 5.0])
    view = face_view(nb, broadcast=P)
    force = turing.move_force(view, P[[0]], *PerfectChannel().read(view), np.array([1]), np.zeros(1),
                              TuringParams(p=8, r=0))
    # face 0 beside target 1: 0.866 * (1 + 8 * 10/10); face 4 opposite: -1 * (1 + 8 * -5/10)
    assert force[0] == pytest.approx(0.866 * 9 + 3.0)


@pytest.mark.parametrize("target, expected", [(3, 10.0), (2, 10.0), (4, 10.0), (0, -0.1), (1, -0.1)])
def test_light_term_towards_the_brightest_face(target, expected):
    view = face_view([[-1] * 6], light_dir=[[-1.0, 0.0]], light=[LIGHT_LIT])
    assert turing.light_term(view, np.array([target]), TuringParams(l=10))[0] == pytest.approx(expected)


def test_light_term_in_shadows():
    view = face_view([[-1] * 6] * 2, light_dir=[[-1.0, 0.0]] * 2, light=[LIGHT_SHADOWED, LIGHT_NONE])
    term = turing.light_term(view, np.array([3, 3]), TuringParams(l=10, shadow_transmission=0.25))
    np.testing.assert_allclose(term, [2.5, 0.0])


def test_random_force_decides_a_balanced_move():
    # one neighbour on face 0 with the same potential: target 1 or 5 gets 0.866 * 1
    P = np.array([5.0, 5.0, 5.0])
    view = face_view([[1, -1, -1, -1, -1, -1]] * 3, broadcast=P)
    noise = np.array([[0.1, -1.0], [0.1, 0.0], [0.1, 1.0]])
    faces = turing.choose_moves(view, PerfectChannel(), P, noise, TuringParams(r=1))
    np.testing.assert_array_equal(faces, [-1, 1, 1])  # 0.866 - 1 < 0 stays


def test_modules_without_positive_potential_never_move():
    P = np.array([0.0, -1.0, 5.0])
    view = face_view([[1, -1, -1, -1, -1, -1]] * 2, broadcast=P)
    faces = turing.choose_moves(view, PerfectChannel(), P[:2], np.array([[0.5, 1.0]] * 2),
                                TuringParams(p=0, r=10))
    np.testing.assert_array_equal(faces, [-1, -1])


@pytest.mark.parametrize("guard", ["every", "program", "program_scan"])
@pytest.mark.parametrize("candidate", ["uniform", "program"])
@pytest.mark.parametrize("force_division", ["positive", "program"])
@pytest.mark.parametrize("sensed_dots", [False, True])
def test_compiled_decision_is_choose_moves_to_the_bit(rng, guard, candidate, force_division,
                                                     sensed_dots):
    # random faces, potentials (with 0, -0 and negatives: the program's force divides by
    # them), light (with the view's own dots, rounded so that two faces tie for the
    # brightest) and exposure: one module at a time, the compiled kernel answers as the
    # vectorised rule does for every row
    n = 3000
    occ = rng.random((n, 6)) < 0.45
    blocked = ~occ & (rng.random((n, 6)) < 0.2)
    linked = occ & np.roll(occ, -1, axis=1) & (rng.random((n, 6)) < 0.9)
    neighbour = np.where(occ, rng.integers(0, n, size=(n, 6)), -1)
    angle = rng.uniform(0, 2 * np.pi, n)
    P = rng.choice([0.0, -0.0, -1.2, 0.4, 1.6, 2.0, 3.8, 6.0], size=n)
    view = face_view(neighbour, blocked, linked, np.stack([np.cos(angle), np.sin(angle)], 1),
                     rng.integers(0, 3, n), broadcast=P)
    if sensed_dots:
        view = dataclasses.replace(view, light_dots=np.round(view.light_dir @ FACE_DIRECTIONS.T, 1))
    prm = TuringParams(p=8, l=10, r=1, guard=guard, candidate=candidate,
                       force_division=force_division, shadow_transmission=0.5)
    noise = turing.draw_move_noise(rng, n, prm)
    expected = turing.choose_moves(view, PerfectChannel(), P, noise, prm)
    moves = turing.TuringController({**vars(prm)}).compiled_moves()
    bits = [turing.face_bits(f) for f in (view.occupied, view.empty, view.linked)]
    heard_value, heard = PerfectChannel().read(view)
    dots = view.light_dots if sensed_dots else view.light_dir @ FACE_DIRECTIONS.T  # all rows at once, as choose_moves
    got = [moves.kernel(bits[0][i], bits[1][i], bits[2][i], P[i], heard_value[i], heard[i],
                        dots[i], view.light[i], noise[i], moves.rule) for i in range(n)]
    np.testing.assert_array_equal(got, expected)
    assert (expected >= 0).sum() > n // 10  # the case is not all stays


# --- revival, dormancy, dormant walk ----------------------------------------------------------


def test_revival_needs_an_active_neighbour():
    view = face_view([[-1] * 6, [-1, -1, 3, -1, -1, -1]])
    np.testing.assert_array_equal(turing.revives(view), [False, True])


def test_fixed_dormancy_threshold(rng):
    P = np.array([-0.5, 0.0, 3.0])
    np.testing.assert_array_equal(turing.goes_dormant(P, TuringParams(), rng), [True, False, False])


def test_random_dormancy_threshold_frequencies(rng):
    prm = TuringParams(dormancy="random", dormancy_range=(-7, 1))
    n = 18000
    # t uniform on -7..1: P = 0.5 is below t only for t = 1 (1/9); P = -3.5 for t >= -3 (5/9)
    for P, prob in [(0.5, 1 / 9), (-3.5, 5 / 9), (2.0, 0.0), (-8.0, 1.0)]:
        rate = turing.goes_dormant(np.full(n, P), prm, rng).mean()
        assert rate == pytest.approx(prob, abs=0.015)


def test_dormant_walk_is_uniform_over_empty_faces(rng):
    n = 30000
    view = face_view([[2, -1, -1, -1, -1, -1]] * n, blocked=[[False, True, False, False, False, False]] * n)
    faces = turing.dormant_steps(view, rng.random(n))
    counts = np.bincount(faces, minlength=6) / n
    assert counts[0] == 0 and counts[1] == 0
    np.testing.assert_allclose(counts[2:], 0.25, atol=0.015)


def test_both_guards_agree_wherever_adjacent_neighbours_touch():
    """On the lattice (adjacent neighbours always touch) guard="every" allows exactly what the
    program's guard allows, for every pattern of neighbours and empty faces."""
    codes = np.arange(64 * 64)
    occ = (codes[:, None] >> np.arange(6)) & 1 == 1
    empty = ((codes[:, None] >> np.arange(6, 12)) & 1 == 1) & ~occ
    linked = occ & np.roll(occ, -1, axis=1)
    np.testing.assert_array_equal(turing.guard_rule(occ, empty, linked, "program"),
                                  turing.guard_rule(occ, empty, linked, "every"))
    unlinked = linked & (np.arange(6) == 0)  # break one contact: now they differ
    assert (turing.guard_rule(occ, empty, linked & ~unlinked, "program")
            != turing.guard_rule(occ, empty, linked & ~unlinked, "every")).any()
