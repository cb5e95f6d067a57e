"""Imperfect hardware: each imperfection does what its key says, and nothing else changes.

Rates are checked against their settings over many draws, within five standard errors (a
broken implementation, e.g. one that applies a rate twice or to the wrong faces, is off by far
more). Runs are short: the statistics come from the draws, not from long simulations.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import face_view
from physswarm.cli import main as cli
from physswarm.hardware import imperfect as hardware
from physswarm.scenario import world as worlds
from physswarm.core.contract import control_step
from physswarm.core.geometry import hex_centre
from physswarm.hardware.imperfect import Hardware, HardwareParams, LossyChannel
from physswarm.core import registry
from physswarm.runner.run import make_substrate
from physswarm.core.view import LIGHT_LIT, LIGHT_NONE, LIGHT_SHADOWED

#: A 30 x 30 light world: 37 active modules and about 80 dormant ones, cheap on disks.
SMALL = ["width=30", "height=30", "start=[20,15]", "light_source=[5,15]", "R=3", "q=0.1"]
ALL_ON = ["msg_success_rate=0.8", "face_miss_rate=0.05", "face_phantom_rate=0.05",
          "light_noise=20", "light_flip_rate=0.1", "skip_rate=0.1", "failure_rate=0.002",
          "thrust_factor_sd=0.3", "thrust_bias=10", "thrust_noise=20"]


def within(observed: float, p: float, n: int, sigmas: float = 5.0) -> bool:
    return abs(observed - p) <= sigmas * np.sqrt(p * (1 - p) / n) + 1e-12


def full_view(n: int):
    """n modules with a neighbour on every face (modules 0..5), each broadcasting 1 + its row."""
    return face_view(np.tile(np.arange(6), (n, 1)), broadcast=np.arange(n) + 1.0)


def exchange_arrivals(channel, view, faces) -> np.ndarray:
    """(n, rounds) which of the exchange's reads of `faces` arrived."""
    exchange = channel.exchange(view, faces)
    held = np.ones((len(view), 1))
    return np.stack([exchange.round(t, held)[1] for t in range(faces.shape[1])], axis=1)


@pytest.mark.parametrize("rate", [0.9, 0.5])
def test_messages_arrive_at_their_success_rate_on_occupied_faces_only(rate):
    channel = LossyChannel(rate, np.random.default_rng(1))
    view = full_view(2000)
    faces = np.random.default_rng(2).integers(0, 6, size=(2000, 10))
    arrived = exchange_arrivals(channel, view, faces)
    assert within(arrived.mean(), rate, arrived.size)
    values, heard = channel.read(view)
    assert within(heard.mean(), rate, heard.size)
    assert (values[heard] > 0).all() and (values[~heard] == 0).all()
    empty = face_view(np.full((50, 6), -1), broadcast=np.ones(50))
    assert not channel.read(empty)[1].any()
    assert not exchange_arrivals(channel, empty, faces[:50]).any()


def test_face_sensing_errors_match_their_rates():
    hw = Hardware(HardwareParams(face_miss_rate=0.2, face_phantom_rate=0.1), 1,
                  np.random.default_rng(3))
    # half the faces hold a neighbour, half are empty, one is a wall
    neighbour = np.tile([0, 1, 2, -1, -1, -1], (4000, 1))
    blocked = np.zeros((4000, 6), bool)
    blocked[:, 5] = True
    view = face_view(neighbour, blocked=blocked)
    seen = hw.sense(view)
    missed = ~seen.occupied[:, :3]
    assert within(missed.mean(), 0.2, missed.size)
    routed = seen._routing.neighbour  # a missed neighbour's messages do not arrive either
    assert (routed[:, :3][missed] == -1).all()
    assert (routed[:, :3][~missed] == neighbour[:, :3][~missed]).all()
    assert not seen.blocked[:, :3][missed].any()  # a missed neighbour reads empty
    phantom = seen.blocked[:, 3:5]
    assert within(phantom.mean(), 0.1, phantom.size)
    assert seen.blocked[:, 5].all() and not seen.occupied[:, 3:].any()
    assert not (seen.linked & ~(seen.occupied & np.roll(seen.occupied, -1, axis=1))).any()


def test_light_noise_and_flips_match_their_settings():
    hw = Hardware(HardwareParams(light_noise=20, light_flip_rate=0.25), 1,
                  np.random.default_rng(4))
    n = 8000
    codes = np.tile(np.array([LIGHT_LIT, LIGHT_SHADOWED, LIGHT_NONE, LIGHT_LIT], np.int8), n // 4)
    view = face_view(np.full((n, 6), -1), light_dir=np.tile([1.0, 0.0], (n, 1)), light=codes)
    seen = hw.sense(view)
    angle = np.degrees(np.arctan2(seen.light_dir[:, 1], seen.light_dir[:, 0]))
    assert abs(angle.std() - 20) < 5 * 20 / np.sqrt(2 * n) and abs(angle.mean()) < 5 * 20 / np.sqrt(n)
    assert np.allclose(np.linalg.norm(seen.light_dir, axis=1), 1.0)
    sensed = codes != LIGHT_NONE
    flipped = seen.light[sensed] != codes[sensed]
    assert within(flipped.mean(), 0.25, flipped.size)
    assert set(np.unique(seen.light[sensed])) <= {LIGHT_LIT, LIGHT_SHADOWED}
    assert (seen.light[~sensed] == LIGHT_NONE).all()  # no light, or a wall's shadow, stays so


class _Swarm:
    """The part of a substrate `Hardware.begin_step` touches."""

    def __init__(self, n):
        self.active, self.potential, self.failures = np.ones(n, bool), np.ones(n), []

    def fail(self, modules, release_bonds):
        self.failures.append(modules)


@pytest.mark.parametrize("cap", [-1, 25])
def test_failures_and_skipped_steps_match_their_rates(cap):
    n, steps, rate = 500, 200, 0.003
    hw = Hardware(HardwareParams(failure_rate=rate, failure_cap=cap, skip_rate=0.3), n,
                  np.random.default_rng(5 + cap))
    swarm, awake = _Swarm(n), []
    for _ in range(steps):
        hw.begin_step(swarm)
        awake.append(hw.awake[~hw.failed])
    failed = int(hw.failed.sum())
    expected = n * (1 - (1 - rate) ** steps)
    if cap < 0:
        assert abs(failed - expected) <= 5 * np.sqrt(expected * (1 - expected / n))
    else:
        assert failed == cap < expected
    assert not swarm.active[hw.failed].any() and swarm.active[~hw.failed].all()
    assert (swarm.potential[hw.failed] == 0).all()
    assert sorted(np.concatenate(swarm.failures).tolist()) == np.flatnonzero(hw.failed).tolist()
    assert not hw.awake[hw.failed].any()
    awake = np.concatenate(awake)
    assert within(1 - awake.mean(), 0.3, awake.size)


def test_thrust_factor_and_bias_are_drawn_once_and_noise_each_step():
    n = 4000
    hw = Hardware(HardwareParams(thrust_factor_sd=0.2, thrust_bias=10, thrust_noise=5), n,
                  np.random.default_rng(6))
    assert abs(hw.factor.std() - 0.2) < 0.02 and abs(hw.factor.mean() - 1) < 0.02
    assert abs(np.degrees(hw.bias).std() - 10) < 1
    swarm, force = _Swarm(n), np.tile([2.0, 0.0], (n, 1))
    turns = []
    for _ in range(3):
        hw.begin_step(swarm)
        out = hw.actuate(force)
        assert np.allclose(np.linalg.norm(out, axis=1), 2 * hw.factor)
        turns.append(np.arctan2(out[:, 1], out[:, 0]) - hw.bias)
    assert all(abs(np.degrees(t).std() - 5) < 0.5 for t in turns)
    assert not np.allclose(turns[0], turns[1])


def _run(substrate, world, steps, seed, imperfect=None):
    """Snapshots (as bytes) of `steps` control steps."""
    rng = np.random.default_rng(seed)
    sub = make_substrate(substrate, world, rng)
    if imperfect is not None:
        hardware.fit(sub, world.params, rng, imperfect=imperfect)
    out = []
    for step in range(1, steps + 1):
        control_step(sub, rng)
        snap = sub.snapshot(step)
        out.append(b"".join(np.ascontiguousarray(a).tobytes() for a in (
            snap.positions, snap.active, snap.potential, snap.light, snap.failed)))
    return out


@pytest.mark.parametrize("substrate, steps", [("lattice", 120), ("physics", 25)])
def test_zero_imperfection_installed_gives_the_perfect_run_byte_for_byte(substrate, steps):
    """The hardware installed with every key at zero draws from its own generator only: the
    run is the one without it, byte for byte."""
    world = worlds.load("light", SMALL)
    assert _run(substrate, world, steps, 7, imperfect=True) == _run(substrate, world, steps, 7)


@pytest.mark.parametrize("substrate, steps", [("lattice", 120), ("physics", 25)])
def test_same_seed_same_bytes_with_noise_on(substrate, steps):
    world = worlds.load("light", [*SMALL, *ALL_ON])
    first = _run(substrate, world, steps, 8)
    assert first == _run(substrate, world, steps, 8)
    assert first != _run(substrate, worlds.load("light", SMALL), steps, 8)


@pytest.mark.parametrize("substrate, steps, bonds", [("lattice", 150, "release"),
                                                     ("physics", 40, "release"),
                                                     ("physics", 40, "keep")])
def test_a_failed_module_never_moves_again(substrate, steps, bonds):
    world = worlds.load("light", [*SMALL, "failure_rate=0.01", f"failed_bonds={bonds}"])
    rng = np.random.default_rng(9)
    sub = make_substrate(substrate, world, rng)
    check = registry.substrate(sub.name).checker(sub)  # also holds failed modules failed (and in their cell)
    hw, since, where = sub.hardware, {}, {}
    for step in range(1, steps + 1):
        control_step(sub, rng)
        check.check(step)
        for m in np.flatnonzero(hw.failed):
            since.setdefault(m, step)
            where.setdefault(m, sub.cell[m] if substrate == "lattice" else None)
        assert not sub.active[hw.failed].any()
        if substrate == "lattice":
            assert all(sub.cell[m] == c for m, c in where.items())
        else:
            assert not sub.moves.moving[hw.failed].any()
            assert np.isnan(sub.walk_target[hw.failed]).all()  # nor walks
            if bonds == "release":  # no bond holds a module that failed before this step
                held = np.isin(sub.bonds.pairs, [m for m, s in since.items() if s < step])
                assert not held.any()
    assert len(since) >= 3
    summary = sub.snapshot(steps)
    assert summary.failed_mask.sum() == len(since)


def test_noise_keeps_disks_physical_and_out_of_the_wall():
    """Thrust far off in size and direction, against a wall: invariants hold, no NaN, no
    module gets through the wall."""
    world = worlds.load("wall_gap5", [*ALL_ON, "thrust_factor_sd=1", "thrust_noise=180",
                                      "failure_rate=0"])
    x0, x1 = world.wall_rects()[0, [0, 2]]
    centre = np.array([x1 + 0.5, 20.0])
    cells = [hex_centre(i, j) for j in range(-2, 3) for i in range(0, 4)]
    positions = centre + np.array(cells)
    rng = np.random.default_rng(10)
    from physswarm.substrates.physics.substrate import PhysicsSubstrate
    from physswarm.core.registry import controller_class

    sub = PhysicsSubstrate(world, controller_class("turing")(world.params), rng,
                           layout=(positions, np.ones(len(positions), bool)))
    check = registry.substrate(sub.name).checker(sub)
    for step in range(1, 31):
        control_step(sub, rng)
        check.check(step)
        assert np.isfinite(sub.positions).all() and np.isfinite(sub.potential).all()
        assert (sub.positions[:, 0] > x1).all()


@pytest.mark.parametrize("override, named", [
    ("msg_success_rate=1.5", "msg_success_rate"), ("face_miss_rate=-0.1", "face_miss_rate"),
    ("light_noise=200", "light_noise"), ("failure_cap=-2", "failure_cap"),
    ("failed_bonds=glue", "failed_bonds"), ("skip_rate=true", "skip_rate"),
])
def test_bad_hardware_values_are_one_line_errors(override, named, capsys, tmp_path):
    with pytest.raises(worlds.WorldError, match=f"'{named}'"):
        worlds.load("light", [override])
    assert cli.main(["run", "light", "--set", override, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and named in err and not (tmp_path / "r").exists()


def test_robustness_command_rejects_bad_input_in_one_line(capsys, tmp_path):
    for argv in (["--imperfection", "nope"],
                 ["--imperfection", "msg_success_rate", "--levels", "1,2"],
                 ["--imperfection", "msg_success_rate,failure_rate", "--levels", "1"],
                 ["--imperfection", "msg_success_rate", "--steps", "4000,growth=0"],
                 ["--imperfection", "msg_success_rate", "--steps", "growth=many"],
                 ["--imperfection", "msg_success_rate", "--steps", "grwoth=400"]):
        assert cli.main(["robustness", *argv, "--out", str(tmp_path / "o")]) == 2
        assert capsys.readouterr().err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_robustness_curves_come_from_the_store(tmp_path):
    from physswarm.analysis import robustness
    from physswarm.batch.executor import Executor
    from physswarm.batch.store import Store

    store = Store(tmp_path / "store")
    rows = robustness.curves("failure_rate", [0.0, 0.05], ["light"], ["lattice"], [1, 2],
                             tmp_path / "out", caps={"": 30}, store=store, executor=Executor(workers=1),
                             progress=False)
    assert [(r["level"], r["seeds"]) for r in rows] == [(0.0, 2), (0.05, 2)]
    assert rows[0]["failed_final_mean"] == 0 and rows[1]["failed_final_mean"] > 0
    assert (tmp_path / "out" / "robustness-failure_rate.png").stat().st_size > 1000
    text = (tmp_path / "out" / "robustness-failure_rate-turing.csv").read_text().splitlines()
    assert text[0] == ",".join(robustness.COLUMNS) and len(text) == 3
    assert all(line.split(",")[4] == "turing" for line in text[1:])
    breaks = (tmp_path / "out" / "robustness-failure_rate-turing-breaks.csv").read_text()
    breaks = breaks.splitlines()
    assert breaks[0] == ",".join(robustness.BREAK_COLUMNS)
    assert len(breaks) == 5  # 3 light claims and "holds"
    assert len(list((tmp_path / "store" / "runs").iterdir())) == 4
    assert robustness.curves("failure_rate", [0.0, 0.05], ["light"], ["lattice"], [1, 2],
                             tmp_path / "out", caps={"": 30}, store=store, progress=False) == rows


def test_robustness_caps_each_world_as_asked():
    import json

    from physswarm.analysis import robustness

    def steps(caps):
        planned = robustness.plan("failure_rate", [0.0], ["light", "growth"], ["lattice"], [1],
                                  caps)
        return {world: json.loads(keys[0].params_json)["steps"]
                for (world, _), keys in planned.items()}

    swept = ["light", "growth"]
    assert steps(robustness.parse_caps(None, swept)) == {"light": 4000, "growth": 400}
    assert steps(robustness.parse_caps("3000", swept)) == {"light": 3000, "growth": 400}
    assert steps(robustness.parse_caps("growth=800", swept)) == {"light": 4000, "growth": 800}
    assert steps(robustness.parse_caps("5000,growth=9000", swept)) == {"light": 5000,
                                                                       "growth": 1200}


def test_robustness_finds_where_each_claim_breaks():
    from physswarm.analysis import robustness

    def row(level, world, light, **values):
        return {"imperfection": "msg_success_rate", "level": level, "world": world,
                "substrate": "lattice", "controller": "turing", "light": int(light),
                "modules_initial": 89, **values}

    rows = [row(1.0, "light", True, fraction_reached=1.0, one_group_fraction=0.6,
                shape_index_mean=1.06, holds_fraction=1.0),
            row(0.9, "light", True, fraction_reached=0.8, one_group_fraction=0.6,
                shape_index_mean=1.16, holds_fraction=0.6),
            row(0.5, "light", True, fraction_reached=0.6, one_group_fraction=1.0,
                shape_index_mean=1.17, holds_fraction=1.0),
            row(1.0, "growth", False, one_group_fraction=1.0, active_final_mean=170,
                holds_fraction=0.8),
            row(0.9, "growth", False, one_group_fraction=0.8, active_final_mean=129.5,
                holds_fraction=0.8),
            row(0.5, "growth", False, one_group_fraction=0.8, active_final_mean=129,
                holds_fraction=0.8)]
    found = {(b["world"], b["claim"]): (b["holds_to"], b["breaks_at"])
             for b in robustness.breaks(rows)}
    assert found == {("light", "reaches the light"): (0.9, 0.5),
                     ("light", "one group"): ("", 1.0),  # fails with perfect hardware
                     ("light", "round"): (0.9, 0.5),  # 1.16 is within 0.1 of 1.06, 1.17 not
                     ("light", "holds"): (1.0, 0.9),  # 3 of 5 seeds hold at 0.9
                     ("growth", "one group"): (0.5, ""),  # holds at every level
                     ("growth", "grows"): (0.9, 0.5),  # gains 40.5 of 81, then 40
                     ("growth", "holds"): (0.5, "")}
    assert {b["controller"] for b in robustness.breaks(rows)} == {"turing"}
    assert robustness.breaks(rows[1:3]) == []  # no perfect level, no reference
    assert "never" in robustness.breaks_table(robustness.breaks(rows))


def test_failed_modules_have_their_own_colour(tmp_path):
    from physswarm.media import render
    from physswarm.media.render import Renderer

    from test_render import SIZE, close_to, pixel, small_case

    scene, snap = small_case()
    failed = np.zeros(5, bool)
    failed[4] = True
    snap = type(snap)(**{**snap.__dict__, "failed": failed})
    r = Renderer(SIZE)
    assert close_to(pixel(r.render(snap, scene), r, scene, snap.positions[4]), render.FAILED)


def test_the_checker_catches_a_failed_module_that_works_or_moves():
    from physswarm.core.invariants import Violation

    world = worlds.load("light", [*SMALL, "failure_rate=0.5", "failure_cap=1"])
    rng = np.random.default_rng(11)
    sub = make_substrate("lattice", world, rng)
    check = registry.substrate(sub.name).checker(sub)
    control_step(sub, rng)
    check.check(1)
    dead = int(np.flatnonzero(sub.hardware.failed)[0])
    sub.active[dead] = True
    with pytest.raises(Violation, match="failed and active"):
        check.check(2)
    sub.active[dead] = False
    free = int(np.flatnonzero((sub.occupant < 0) & ~sub.wall)[0])
    sub.occupant[sub.cell[dead]], sub.occupant[free], sub.cell[dead] = -1, dead, free
    with pytest.raises(Violation, match="failed for good"):
        check.check(3)


SMALL_LIGHT = ["R=2", "width=30", "height=30", "start=[20,15]", "light_source=[5,15]"]


def test_robustness_of_two_controllers_keeps_both_and_draws_them_side_by_side(tmp_path, capsys):
    """Each controller's sweep has files of its own; the PNG draws every controller whose CSV
    is in the folder; robustness-compare tests, per point, that the first holds more often."""
    from physswarm.analysis import robustness

    common = ["robustness", "--imperfection", "failure_rate", "--levels", "0,0.01", "--world",
              "light", "--substrate", "lattice", "--seeds", "1-2", "--steps", "30",
              "--workers", "1", "--store", str(tmp_path / "store"), "--out", str(tmp_path / "o"),
              *(item for key in SMALL_LIGHT for item in ("--set", key))]
    assert cli.main(common) == 0
    assert cli.main([*common, "--controller", "baseline", "--fixed-length"]) == 0
    out = capsys.readouterr().out
    assert "robustness-failure_rate-baseline.csv" in out and "holds" in out
    names = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert names == ["robustness-failure_rate-baseline-breaks.csv",
                     "robustness-failure_rate-baseline.csv",
                     "robustness-failure_rate-turing-breaks.csv",
                     "robustness-failure_rate-turing.csv", "robustness-failure_rate.png"]
    rows = robustness.read_curves(tmp_path / "o", "failure_rate")
    assert [(r["controller"], r["level"], r["stop_at_light"]) for r in rows] == [
        ("baseline", 0, 0), ("baseline", 0.01, 0), ("turing", 0, 1), ("turing", 0.01, 1)]
    assert all(0 <= r["holds"] <= r["seeds"] == 2 and r["holds_fraction"] == r["holds"] / 2
               and 0 <= r["largest_group_share_mean"] <= 1 for r in rows)
    with pytest.raises(worlds.WorldError, match="stop at the light and the other's do not"):
        robustness.compare(rows, "turing", "baseline")
    assert cli.main([*common, "--controller", "baseline"]) == 0  # both stop at the light now
    capsys.readouterr()
    assert cli.main(["robustness-compare", str(tmp_path / "o"), "--controller", "turing",
                     "--controller", "baseline"]) == 0
    printed = capsys.readouterr().out
    assert "one-sided Fisher exact p that turing holds in more seeds than baseline" in printed
    table = (tmp_path / "o" / "robustness-compare-turing-baseline.csv").read_text().splitlines()
    assert table[0] == ",".join(robustness.COMPARE_COLUMNS) and len(table) == 3
    assert robustness.read_curves(tmp_path / "o", "failure_rate")  # the comparison is not read


def test_the_robustness_comparison_is_fisher_one_sided_with_holm():
    from scipy.stats import fisher_exact

    from physswarm.analysis import robustness, verdicts

    def row(controller, level, held, seeds=5, world="light"):
        return {"imperfection": "skip_rate", "level": level, "world": world,
                "substrate": "lattice", "controller": controller, "stop_at_light": 0,
                "holds": held, "seeds": seeds}

    rows = [row("a", 0.0, 5), row("a", 0.2, 5), row("a", 0.4, 1), row("a", 0.6, 5),
            row("b", 0.0, 5), row("b", 0.2, 0), row("b", 0.4, 4, seeds=4)]  # b lacks 0.6
    found = robustness.compare(rows, "a", "b")
    assert [r["level"] for r in found] == [0.0, 0.2, 0.4]
    expected = [fisher_exact(t, alternative="greater").pvalue
                for t in ([[5, 0], [5, 0]], [[5, 0], [0, 5]], [[1, 4], [4, 0]])]
    assert [r["p"] for r in found] == pytest.approx(expected)
    assert [r["adjusted_p"] for r in found] == pytest.approx(list(verdicts.holm(expected)))
    assert found[1]["p"] < 0.01 and found[2]["p"] > 0.9  # one-sided: a holding less is no sign
    assert "3 points" in robustness.compare_table(found)
    with pytest.raises(worlds.WorldError, match="no point .+ both 'a' and 'c'"):
        robustness.compare(rows, "a", "c")


def test_robustness_runs_the_controller_asked_and_refuses_it_twice(tmp_path, capsys):
    from physswarm.analysis import robustness

    planned = robustness.plan("skip_rate", [0.0], ["light"], ["lattice"], [0],
                              controller="baseline", fixed_length=True)
    key = planned["light", 0.0][0]
    assert key.params["controller"] == "baseline" and key.params["stop_at_light"] is False
    default = robustness.plan("skip_rate", [0.0], ["light"], ["lattice"], [0])["light", 0.0][0]
    assert default.params["controller"] == "turing" and default.params["stop_at_light"] is True
    for extra in (["--set", "controller=baseline", "--controller", "baseline"],
                  ["--set", "stop_at_light=false", "--fixed-length"]):
        assert cli.main(["robustness", "--imperfection", "skip_rate", *extra, "--out",
                         str(tmp_path / "o")]) == 2
        assert capsys.readouterr().err.count("\n") == 1
    assert not (tmp_path / "o").exists()
