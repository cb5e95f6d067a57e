"""The physics substrate's pieces: start layout, world keys, face view, single and flanked
moves, move exclusion and its contention, neighbour queries, determinism across processes."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from physswarm.core import metrics
from physswarm.scenario import world as worlds
from physswarm.controllers.turing import TuringController, allowed_targets
from physswarm.substrates.lattice.substrate import LatticeSubstrate
from physswarm.substrates.physics.substrate import PhysicsSubstrate
from physswarm.substrates.physics.contention import neighbour_lists, take_turns
from physswarm.substrates.physics.neighbours import Grid, pairs_near
from physswarm.substrates.physics.sensing import FaceDirections
from physswarm.substrates.physics.substrate import EXCLUSION
from physswarm.core.view import FACES

SEEDS = [0, 1, 2, 3, 4]


def _controller(world):
    return TuringController(world.params)


def _placed(positions, world=None, active=None):
    """A substrate holding modules at `positions` (all active unless told)."""
    world = world or worlds.load("aggregate")
    positions = np.asarray(positions, float)
    active = np.ones(len(positions), bool) if active is None else np.asarray(active)
    return PhysicsSubstrate(world, _controller(world), np.random.default_rng(0),
                            layout=(positions, active))


def _command_move(sub, module, face):
    """Start a move of `module` through `face` as if its controller chose it, if the face is a
    candidate (empty, beside an occupied face) and the module is still; whether it started."""
    view = sub.sensed.view
    beside = view.occupied[module, [(face - 1) % FACES, (face + 1) % FACES]].any()
    if not (view.empty[module, face] and beside) or sub.moves.moving[module]:
        return False
    sub.begin_moves(np.array([module]), np.array([face]))
    return True


def _advance(sub, substeps):
    """`substeps` of physics with no new decisions, then the view sensed afresh."""
    sub.substeps(substeps)
    sub.sense_bodies()


def _unit(angle):
    return np.array([np.cos(angle), np.sin(angle)])


@pytest.mark.parametrize("name,sets", [("light", []), ("growth", []), ("wall_gap3", ["q=0.05"])])
def test_start_matches_the_lattice(name, sets):
    world = worlds.load(name, sets)
    lat = LatticeSubstrate(world, _controller(world), np.random.default_rng(7)).snapshot(0)
    phy = PhysicsSubstrate(world, _controller(world), np.random.default_rng(7)).snapshot(0)
    np.testing.assert_array_equal(lat.positions, phy.positions)
    np.testing.assert_array_equal(lat.active, phy.active)
    assert len(phy.contacts) == len(lat.contacts)  # hex packing: every lattice contact touches


@pytest.mark.parametrize("override", ["module_radius=0.7", "substeps=61", "move_timeout=40",
                                      "thrust=-1", "latch_distance=1.0", "break_force=0",
                                      "break_force=50"])  # 50 < load of a bond latched at 1.3
def test_physics_keys_are_validated(override):
    with pytest.raises(worlds.WorldError):
        worlds.load("light", [override])


def test_view_faces_follow_bearings_in_the_body_frame():
    hexagon = [[10, 10]] + [list(np.array([10, 10]) + _unit(k * np.pi / 3)) for k in range(6)]
    sub = _placed(hexagon)
    view = sub.view(np.arange(7))
    np.testing.assert_array_equal(view._routing.neighbour[0], np.arange(1, 7))
    assert view.linked[0].all() and not view.blocked[0].any()
    # turn the centre module's body: the same neighbours now sit one face lower
    sub.bonds.bodies[0].angle = np.pi / 3
    sub.sense_bodies()
    np.testing.assert_array_equal(sub.view(np.arange(1))._routing.neighbour[0], np.roll(np.arange(1, 7), -1))


def test_neighbours_that_do_not_touch_are_not_linked():
    # faces 0 and 1 hold modules 1.35 diameters apart (beyond latching): adjacent faces that
    # are not one contiguous run
    sub = _placed([[10, 10], [11, 10], list(np.array([10, 10]) + _unit(np.radians(85)))])
    view = sub.view(np.arange(1))
    assert view._routing.neighbour[0, 0] == 1 and view._routing.neighbour[0, 1] == 2
    assert not view.linked[0, 0]


def _trio(rng):
    """A mover beside a touching pair, in a random orientation and place."""
    turn, origin = rng.uniform(0, 2 * np.pi), rng.uniform(20, 60, size=2)
    pair = [origin, origin + _unit(turn)]
    mover = origin + _unit(turn + np.pi / 3)
    return np.array(pair + [mover]), turn


@pytest.mark.parametrize("seed", SEEDS)
def test_single_move_arrives_touches_its_pivot_and_latches(seed):
    rng = np.random.default_rng(seed)
    positions, _ = _trio(rng)
    sub = _placed(positions)
    view = sub.view(np.arange(3))
    candidates = [f for f in range(FACES) if view.empty[2, f]
                  and (view.occupied[2, (f - 1) % 6] or view.occupied[2, (f + 1) % 6])]
    face = candidates[rng.integers(len(candidates))]
    slot = sub.sensed.slots[2, face].copy()
    pivot = view._routing.neighbour[2, (face - 1) % 6]
    pivot = pivot if pivot >= 0 else view._routing.neighbour[2, (face + 1) % 6]
    assert _command_move(sub, 2, face)
    _advance(sub, sub.params.move_timeout)
    assert not sub.moves.moving[2] and sub.moves.completed == 1
    pos = sub.positions
    moved = np.linalg.norm(pos[2] - pos[pivot])
    assert abs(moved - 1.0) < 0.05  # touching its pivot
    assert np.linalg.norm(pos[2] - slot) < 0.2  # where the slot was (the pair may drift a bit)
    assert sub.bonds.has(np.array([2]), np.array([pivot]))[0]
    assert np.linalg.norm(positions[2] - pos[2]) > 0.8  # it really went


@pytest.mark.parametrize("seed", SEEDS)
def test_no_move_into_an_occupied_or_walled_slot(seed):
    rng = np.random.default_rng(seed)
    positions, turn = _trio(rng)
    # a fourth module fills the slot on the far side of the pair
    filled = np.vstack([positions, positions[1] + _unit(turn + np.pi / 3)])
    sub = _placed(filled)
    view = sub.view(np.arange(4))
    occupied_face = next(f for f in range(FACES) if view._routing.neighbour[2, f] == 3)
    assert not _command_move(sub, 2, occupied_face)
    # a wall where the slot would be: the face is blocked, the module stays. The mover and its
    # pivot stand one behind the other along the wall, so that of the two candidate faces
    # beside the pivot one has its slot in the wall and the other in the open.
    world = worlds.load("aggregate", ["wall=true", "wall_x=[39, 43]"])
    x_wall = world.wall_rects()[0, 0]
    mover = np.array([x_wall - 1.0, rng.uniform(10, 30)])
    pivot = mover + _unit(np.radians(rng.choice([90, 270])))
    sub = _placed(np.vstack([pivot, mover]), world=world)
    view = sub.view(np.arange(2))
    start = sub.positions[1].copy()
    candidates = [f for f in range(FACES) if not view.occupied[1, f]
                  and view.occupied[1, [(f - 1) % FACES, (f + 1) % FACES]].any()]
    in_wall = {f: sub.sensed.slots[1, f, 0] + 0.5 * 0.9 > x_wall for f in candidates}
    walled = [f for f in candidates if in_wall[f]]
    free = [f for f in candidates if not in_wall[f]]
    assert len(walled) == len(free) == 1
    assert all(view.blocked[1, f] == view.wall[1, f] == in_wall[f] for f in candidates)
    assert not _command_move(sub, 1, walled[0])
    _advance(sub, sub.params.move_timeout)
    assert np.linalg.norm(sub.positions[1] - start) < 0.05
    assert _command_move(_placed(np.vstack([pivot, mover]), world=world), 1, free[0])  # it could


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("backed", [False, True])
def test_flanked_move_squeezes_through_without_splitting_the_trio(seed, backed):
    """Both faces beside the target are occupied: the mover passes between its flankers, and
    the modules end where they were on the whole, leaning towards neither flanker (a slot held
    relative to one flanker shifted them 0.05-0.09 diameters its way at every squeeze)."""
    rng = np.random.default_rng(seed)
    turn, origin = rng.uniform(0, 2 * np.pi), rng.uniform(20, 60, size=2)
    flank_a, flank_b = origin + _unit(turn - np.pi / 3), origin + _unit(turn + np.pi / 3)
    modules = [origin, flank_a, flank_b]
    if backed:  # each flanker held by a further neighbour on its outer side
        modules += [flank_a + _unit(turn - np.pi / 3), flank_b + _unit(turn + np.pi / 3)]
    sub = _placed(modules)
    view = sub.view(np.arange(1))
    face = next(f for f in range(FACES) if view.empty[0, f] and view.occupied[0, (f - 1) % 6]
                and view.occupied[0, (f + 1) % 6])
    slot = sub.sensed.slots[0, face].copy()
    np.testing.assert_allclose(slot, origin + _unit(turn), atol=1e-9)  # touches both flankers
    start = sub.positions.copy()
    assert _command_move(sub, 0, face)
    _advance(sub, sub.params.move_timeout)
    across = _unit(turn - np.pi / 2)  # from flank_b's side to flank_a's
    assert abs((sub.positions - start).mean(axis=0) @ across) < 0.01
    assert not sub.moves.moving[0] and sub.moves.completed == 1 and sub.moves.abandoned == 0
    pos = sub.positions
    assert np.linalg.norm(pos[0] - slot) < 0.25
    assert sub.bonds.has(np.array([0, 0]), np.array([1, 2])).all()
    assert np.all(np.abs(np.linalg.norm(pos[[1, 2]] - pos[0], axis=1) - 1.0) < 0.05)
    if backed:
        assert sub.bonds.has(np.array([1, 2]), np.array([3, 4])).all()
    assert sub.bonds.broken == 0


def _ring(n: int, turn: float = np.radians(7)) -> np.ndarray:
    """Centres of n modules in a regular ring, each touching the next."""
    angles = turn + 2 * np.pi * np.arange(n) / n
    return np.array([30.0, 30.0]) + 0.5 / np.sin(np.pi / n) * np.stack(
        [np.cos(angles), np.sin(angles)], axis=1)


def test_a_hole_no_disk_fits_offers_a_gap_closing_slot():
    """A ring of four: the slot touching module 0's two neighbours is where module 2 is. The
    face offers instead the place on the way there where module 0 first touches module 2; not
    to a dormant module 0, which has no bonds to squeeze in with."""
    sub = _placed(_ring(4))
    view = sub.view(np.arange(1))
    face = next(f for f in range(FACES) if view.occupied[0, (f - 1) % 6]
                and view.occupied[0, (f + 1) % 6])
    assert not view.blocked[0, face]
    slot, pos = sub.sensed.slots[0, face], sub.positions
    assert sub.sensed.anchor[0, face] == 2
    assert abs(np.linalg.norm(slot - pos[2]) - 1.0) < 1e-9  # touching module 2
    assert np.linalg.norm(slot - pos[0]) == pytest.approx(np.sqrt(2) - 1.0)  # on the diagonal
    dormant = _placed(_ring(4), active=[False, True, True, True]).view(np.arange(1))
    assert dormant.occupied[0, (face - 1) % 6] and dormant.occupied[0, (face + 1) % 6]
    assert dormant.blocked[0, face]


def test_a_slot_where_the_module_already_is_is_no_move():
    """Neighbours 176 degrees apart on faces 1 and 3: the place touching both (the module's
    mirror image across them) is 0.07 diameters away, within a mover's arrival distance."""
    sub = _placed([[10, 10], list(np.array([10, 10]) + _unit(np.radians(32))),
                   list(np.array([10, 10]) + _unit(np.radians(208)))])
    view = sub.view(np.arange(1))
    assert view._routing.neighbour[0, 1] == 1 and view._routing.neighbour[0, 3] == 2
    assert view.blocked[0, 2] and not allowed_targets(view)[0]


@pytest.mark.parametrize("n", [4, 5, 7, 8])
def test_a_ring_the_guard_holds_moves_on(n):
    """A closed ring of n disks and nothing else. Each module's two neighbours do not touch,
    so the guard lets it move only into the gap between them, into the ring. Rings of 4 and 5
    hold a hole no disk fits in; in rings of 7 and 8 the bends are wider than the lattice's
    120 degrees, so the place touching both neighbours is nearer than a diameter to the module
    itself. (A ring of 6 is the lattice's, whose hole takes a module.) Such rings used to freeze
    for good; now one control step moves a module, the ring stays one group and, in most seeds,
    gains a contact across it."""
    view = _placed(_ring(n)).view(np.arange(n))
    assert (view.occupied.sum(axis=1) == 2).all() and not view.linked.any()
    assert allowed_targets(view).any()
    crossed = 0
    for seed in SEEDS:
        sub = _placed(_ring(n))
        sub.step(np.random.default_rng(seed))
        snap = sub.snapshot(1)
        assert snap.moves_completed >= 1
        assert len(metrics.group_sizes(snap)) == 1
        gap = (snap.contacts[:, 1] - snap.contacts[:, 0]) % n
        crossed += int(((gap != 1) & (gap != n - 1)).any())
    assert crossed >= 3


# Where the 17 modules of `light` with R = 2, seed 1, stood at control step 700 before the ring
# fix (docs/explanation/continuous-substrate.md, "Rings"), all active: the last move had been at step 455, 11 of them
# had two neighbours on faces not side by side (a bridge the guard holds) and the other 6 only
# a gap face between unlinked neighbours, whose slot the module itself or the far side of
# its ring crowded.
FROZEN_17 = np.array([
    [62.4062, 46.9145], [59.3257, 45.2226], [60.6994, 43.1109], [62.3802, 45.9149],
    [62.3988, 44.3522], [62.5106, 43.3585], [59.1310, 44.2418], [60.5426, 44.0985],
    [61.4407, 45.5721], [60.0476, 45.9146], [60.9105, 46.4200], [61.4649, 47.2522],
    [61.4233, 44.5723], [63.3721, 45.7883], [61.6599, 42.8329], [59.7657, 43.4690],
    [63.2973, 44.7911]])


def test_a_group_of_17_that_froze_moves_on():
    """From where the group of 17 froze, as a group in the light world: before the fix no
    module had an allowed face and 50 control steps completed no move (seeds 0-2); now modules
    have allowed faces, and steps complete moves with the group staying one."""
    world = worlds.load("light", ["R=2"])
    for seed in (0, 1, 2):
        sub = PhysicsSubstrate(world, _controller(world), np.random.default_rng(0),
                               layout=(FROZEN_17, np.ones(len(FROZEN_17), bool)))
        assert allowed_targets(sub.view(np.arange(len(FROZEN_17)))).any()
        rng = np.random.default_rng(seed)
        for step in range(1, 21):
            sub.step(rng)
        assert sub.moves.completed >= 20
        assert len(metrics.group_sizes(sub.snapshot(20))) == 1


def test_movers_start_two_faces_apart():
    world = worlds.load("light")
    rng = np.random.default_rng(5)
    sub = PhysicsSubstrate(world, _controller(world), rng)
    seen = []
    begin = sub.begin_moves

    def recording(movers, faces):
        pos = sub.positions
        busy = np.flatnonzero(sub.moves.moving)
        seen.append((pos[movers], pos[busy]))
        begin(movers, faces)

    sub.begin_moves = recording
    for _ in range(30):
        sub.step(rng)
    starts = sum(len(m) for m, _ in seen)
    assert starts > 100  # enough moves to mean something
    for movers, busy in seen:
        others = np.vstack([movers, busy])
        d = np.linalg.norm(movers[:, None] - others[None], axis=2)
        d[np.arange(len(movers)), np.arange(len(movers))] = np.inf
        assert d.min() >= EXCLUSION * 1.0 - 1e-9


def test_revival_reads_the_view_after_the_dormant_walk():
    """A dormant module touching a lone active one walks first and is revived only if it still
    touches it after the walk (the lattice's order: walk, then revival). Checked before the
    walk, it would be revived in place every time and never walk away."""
    touch = worlds.load("aggregate").params["touch_distance"]
    walked_away = 0
    for seed in range(8):
        sub = _placed([[10, 10], [11, 10]], active=[True, False])
        sub.step(np.random.default_rng(seed))
        touching = np.linalg.norm(sub.positions[1] - sub.positions[0]) <= touch + 1e-6
        assert sub.active[1] == touching
        walked_away += int(not touching)
    assert walked_away >= 4  # most of its empty faces lead away from its only neighbour


def test_a_revived_module_is_seen_as_active_by_the_next_round():
    """Between two active modules a dormant one walks, touches at least one of them still and
    is revived; the second round's decisions read a view that shows it on their faces."""
    for seed in range(4):
        sub = _placed([[10, 10], [11, 10], [12, 10]], active=[True, False, True])
        rounds = []
        decide = sub.controller.moves  # asked once a round, for the modules still waiting

        def recording(*args):
            rounds.append((sub.active.copy(), sub.sensed.view._routing.neighbour.copy(),
                           sub.positions.copy()))
            return decide(*args)

        sub.controller.moves = recording
        sub.step(np.random.default_rng(seed))
        active, neighbour, pos = rounds[1]
        assert active.all()
        touched = [end for end in (0, 2) if np.linalg.norm(pos[end] - pos[1]) <= 1.05]
        assert touched
        for end in touched:
            assert 1 in neighbour[end]


def test_two_processes_give_identical_outputs(tmp_path):
    outputs = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        subprocess.run([sys.executable, "-m", "physswarm.cli.main", "run", "light", "--substrate",
                        "physics", "--steps", "30", "--seed", "3", "--out", str(out), "--quiet"],
                       check=True, capture_output=True, cwd=tmp_path)
        outputs.append(((out / "summary.json").read_bytes(), (out / "metrics.csv").read_bytes()))
    assert outputs[0] == outputs[1]
    assert b"physics" in outputs[0][0]


def _state_after(world, steps: int, seed: int, compiled: bool):
    sub = PhysicsSubstrate(world, _controller(world), rng := np.random.default_rng(seed))
    sub.compiled = compiled
    for _ in range(steps):
        sub.step(rng)
    return (sub.positions.tobytes(), sub.velocities.tobytes(), sub.bonds.keys.tobytes(),
            sub.moves.completed, sub.moves.abandoned, sub.bonds.broken)


@pytest.mark.parametrize("name,seed", [("light", 3), ("growth", 1)])
def test_compiled_substeps_give_the_bytes_of_substeps_in_python(name, seed):
    world = worlds.load(name, ["stop_at_light=false"])
    compiled = _state_after(world, 25, seed, compiled=True)
    assert compiled == _state_after(world, 25, seed, compiled=False)
    assert compiled[3] > 20  # moves did complete: arrivals went through both paths


def test_a_bond_breaking_between_decisions_is_broken_on_the_compiled_path():
    """Two bonded modules driven apart by a pull from outside: the compiled loop stops at the
    substep where the bond is overloaded, and the bond is gone as on the Python path."""
    broken = []
    for compiled in (True, False):
        sub = _placed([(20.0, 20.0), (21.0, 20.0)])
        sub.compiled = compiled
        assert len(sub.bonds.pairs) == 1
        sub.bonds.bodies[1].velocity = (40.0, 0.0)
        sub.substeps(10)
        broken.append((sub.bonds.broken, len(sub.bonds.pairs), sub.bodies.state()[0].tobytes()))
    assert broken[0] == broken[1] and broken[0][:2] == (1, 0)


def _passes(starts, others, eligible, draw, moves):
    """The contention protocol as robots run it: in each pass every eligible module whose draw
    is the lowest of the eligible ones around it decides; a mover blocks those around it."""
    eligible, decided = eligible.copy(), np.zeros(eligible.size, bool)
    while eligible.any():
        deciders = [m for m in np.flatnonzero(eligible)
                    if all(not eligible[o] or draw[o] > draw[m]
                           for o in others[starts[m]:starts[m + 1]])]
        for m in deciders:
            eligible[m], decided[m] = False, True
        for m in deciders:
            if moves[m]:
                eligible[others[starts[m]:starts[m + 1]]] = False
    return np.flatnonzero(decided)


@pytest.mark.parametrize("seed", SEEDS)
def test_one_scan_in_draw_order_gives_what_the_passes_give(seed):
    rng = np.random.default_rng(seed)
    points = rng.random((300, 2)) * 20
    starts, others = neighbour_lists(Grid.build(points, 2.5).pairs_within(2.5)[0], 300)
    eligible, draw, moves = rng.random(300) < 0.8, rng.random(300), rng.random(300) < 0.4
    scan = take_turns(np.argsort(draw, kind="stable"), starts, others, eligible, moves)
    assert np.array_equal(scan, _passes(starts, others, eligible, draw, moves))
    movers = scan[moves[scan]]
    assert movers.size > 5  # and no two movers are neighbours:
    assert not np.isin(np.concatenate([others[starts[m]:starts[m + 1]] for m in movers]),
                       movers).any()


@pytest.mark.parametrize("seed", SEEDS)
def test_grid_queries_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    points = rng.random((400, 2)) * [30, 12] + 5
    grid = Grid.build(points, 2.5)
    cells = ((points - points.min(axis=0)) // 2.5).astype(int)
    code = cells[:, 1] * grid.shape[0] + cells[:, 0]
    assert np.array_equal(grid.members, np.argsort(code, kind="stable"))  # by cell, stable
    assert np.array_equal(np.diff(grid.starts), np.bincount(code, minlength=grid.starts.size - 1))
    d2 = ((points[:, None] - points[None]) ** 2).sum(axis=2)
    pairs, squared = grid.pairs_within(2.5)
    expected = np.argwhere(np.triu(d2 <= 2.5 ** 2, k=1))
    assert sorted(map(tuple, pairs.tolist())) == sorted(map(tuple, expected.tolist()))
    assert np.allclose(squared, d2[pairs[:, 0], pairs[:, 1]])
    queries = rng.random((500, 2)) * [34, 16] + 3  # some outside the centres' span
    near = ((queries[:, None] - points[None]) ** 2).sum(axis=2) < 0.9 ** 2
    assert np.array_equal(grid.any_within(queries, 0.9), near.any(axis=1))
    besides = rng.integers(-1, 400, size=500)
    near[besides >= 0, besides[besides >= 0]] = False
    assert np.array_equal(grid.any_within(queries, 0.9, besides=besides), near.any(axis=1))
    ends = queries + rng.uniform(-1, 1, size=(500, 2))
    ignore = np.stack([besides, rng.integers(0, 400, size=500)], axis=1)
    fraction, who = grid.first_contact(queries, ends, 0.5, ignore)
    reach = _contact_fractions(queries, ends, points, 0.5, ignore)  # (queries, centres)
    np.testing.assert_allclose(fraction, np.minimum(reach.min(axis=1), 1.0), atol=1e-12)
    hit = who >= 0
    assert np.array_equal(hit, np.isfinite(reach).any(axis=1))
    np.testing.assert_allclose(reach[hit, who[hit]], fraction[hit], atol=1e-12)  # a first one
    assert ((fraction > 0) & (fraction < 1)).sum() > 50 and (~hit).sum() > 50
    some = np.array([0, 7, 99])
    found = pairs_near(some, points, np.ones(400, bool), 1.3)
    assert sorted(map(tuple, found.tolist())) == sorted(
        (m, j) for m in some for j in np.flatnonzero(d2[m] <= 1.3 ** 2) if j != m)


def _contact_fractions(a, b, points, radius, ignore):
    """(queries, centres): how far along each segment it first comes within `radius` of each
    centre, from the circle-segment intersection (inf: never, or an ignored centre)."""
    u = (b - a)[:, None, :]
    p = points[None, :, :] - a[:, None, :]
    along, length2 = (u * p).sum(axis=2), (u * u).sum(axis=2)
    outside = (p * p).sum(axis=2) - radius ** 2
    with np.errstate(invalid="ignore"):
        t = (along - np.sqrt(along ** 2 - length2 * outside)) / length2
    t = np.where(outside <= 0, 0.0, np.where((along > 0) & (t <= 1.0), t, np.inf))
    t[np.isnan(t)] = np.inf
    t[(np.arange(len(points))[None, None, :] == ignore[:, :, None]).any(axis=1)] = np.inf
    return t


def test_face_directions_are_worked_out_again_only_when_the_angles_change():
    faces = FaceDirections()
    angles = np.array([0.0, 0.5])
    first = faces(angles)
    expected = angles[:, None] + np.arange(FACES) * (np.pi / 3)
    assert np.array_equal(first, np.stack([np.cos(expected), np.sin(expected)], axis=-1))
    assert faces(angles.copy()) is first
    turned = faces(np.array([0.0, 0.6]))
    assert turned is not first and np.array_equal(turned[1, 0], [np.cos(0.6), np.sin(0.6)])
