"""physswarm regress and physswarm.testing: the project's own controller regression test
against a committed baseline, the false-alarm rate, broken controllers caught, the exact mode.

The committed baseline (tests/baselines/turing-quick.json) is recorded by one command, from
the repository root; run it again whenever the model's behaviour changes on purpose:

    physswarm regress record --controller turing --suite quick --seeds 8 \
        --substrate lattice,physics --out tests/baselines/turing-quick.json
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from physswarm.analysis import regress
from physswarm.analysis import suite as suites
from physswarm.core.contract import ControllerError
from physswarm.core.geometry import NEXT_FACE
from physswarm.controllers import turing
from physswarm.controllers.turing import TuringController
from physswarm.cli.main import main
from physswarm.batch.executor import Executor
from physswarm.batch.store import Store
from physswarm.testing import assert_no_regression
from physswarm.core.view import LIGHT_NONE

BASELINE = Path(__file__).parent / "baselines" / "turing-quick.json"
RECORD_COMMAND = ("physswarm regress record --controller turing --suite quick --seeds 8 "
                  "--substrate lattice,physics --out tests/baselines/turing-quick.json")


# --- deliberately broken controllers ---------------------------------------------------------


class FlippedPotential(TuringController):
    """The potential term's sign flipped: modules are drawn to lower potential."""

    def __init__(self, params):
        super().__init__(params)
        self.params = replace(self.params, p=-self.params.p)


class NoGuard(TuringController):
    """The connectivity guard removed: any empty face beside a neighbour is a candidate."""

    def moves(self, view, channel, own, noise):
        occ = view.occupied
        candidates = view.empty & (occ[:, turing.PREVIOUS] | occ[:, NEXT_FACE])
        target = turing.choose_face(turing.face_bits(candidates), noise[:, 0])
        heard_potential, heard = channel.read(view)
        force = turing.move_force(view, own, heard_potential, heard, np.maximum(target, 0),
                                  noise[:, 1], self.params)
        return np.where((target >= 0) & (own > 0) & (force > 0), target, -1)


class NoLight(TuringController):
    """The light term dropped: the moves are decided as if no light reached any module."""

    def moves(self, view, channel, own_potential, noise):
        dark = replace(view, light=np.full(len(view), LIGHT_NONE, np.int8))
        return super().moves(dark, channel, own_potential, noise)


class DoubledRandom(TuringController):
    """The random force doubled."""

    def __init__(self, params):
        super().__init__(params)
        self.params = replace(self.params, r=2 * self.params.r)


class Unchanged(TuringController):
    """The Turing controller under another name (a plug-in, checked at every call)."""


class OneChangedMove(TuringController):
    """At step 120 the first module that would move stays: one decision of one module."""

    AT_STEP = 120

    def __init__(self, params):
        super().__init__(params)
        self.step, self.changed = 0, False

    def draw_move_noise(self, rng, n):
        self.step += 1  # drawn once per control step
        return super().draw_move_noise(rng, n)

    def moves(self, view, channel, own_potential, noise):
        faces = super().moves(view, channel, own_potential, noise)
        going = np.flatnonzero(faces >= 0)
        if self.step == self.AT_STEP and not self.changed and going.size:
            faces[going[0]] = -1
            self.changed = True
        return faces


class WrongShape(TuringController):
    def moves(self, view, channel, own_potential, noise):
        return np.full(len(view) + 1, -1)


class FaceOutOfRange(TuringController):
    def moves(self, view, channel, own_potential, noise):
        return np.full(len(view), 7)


class NotANumber(TuringController):
    def potentials(self, view, channel, rng):
        return np.full(len(view), np.nan)


# --- the committed baseline ------------------------------------------------------------------


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return tmp_path_factory.mktemp("regress-store")


@pytest.fixture(scope="module")
def unchanged_check(store):
    """The bundled Turing controller checked against the committed baseline."""
    return assert_no_regression(BASELINE, controller="turing", store=store)


def test_the_committed_baseline_is_small_and_says_how_to_record_it_again():
    baseline = regress.read_baseline(BASELINE)
    assert BASELINE.stat().st_size < 20_000
    assert baseline["record_command"] == RECORD_COMMAND
    assert baseline["seeds"] == list(range(8)) and baseline["check_seeds"] == list(range(1000, 1008))
    for scenario in baseline["scenarios"]:
        assert scenario["params"]["controller"] == "turing"
        assert scenario["params"]["steps"] == scenario["steps"]
        for run in scenario["runs"].values():
            assert len(run["code"]) == 16 and len(run["digests"]) == 8


def test_the_bundled_suites_load_and_each_parameter_has_a_scenario():
    quick, full = suites.load("quick"), suites.load("full")
    assert (quick.seeds, full.seeds) == (8, 10)
    assert {"light", "aggregate-p0", "growth"} <= {s.id for s in quick.scenarios}
    p0 = next(s for s in quick.scenarios if s.id == "aggregate-p0").params()
    assert (p0["p"], p0["r"], p0["light"], p0["steps"]) == (0.0, 1.0, False, 150)
    assert next(s for s in full.scenarios if s.id == "replication").params()["w"] == 0.4


def test_a_check_notes_world_keys_that_now_resolve_differently_from_the_baseline():
    baseline = regress.read_baseline(BASELINE)
    plan = [(suites.load("quick").scenarios[0], "lattice")]
    assert regress._changed_params(baseline, plan, "turing") == []
    # another controller: only the keys that one of the two reads differ, and are left out
    assert regress._changed_params(baseline, plan, "baseline") == []
    baseline["scenarios"][0]["params"]["damping"] = 3.0  # as if a default had changed since
    assert regress._changed_params(baseline, plan, "turing") == [
        "scenario 'light' resolves world keys differently from the baseline: damping 3.0 -> 4.0"]


def test_the_unchanged_controller_passes_on_the_check_seeds(unchanged_check):
    result = unchanged_check
    assert result.passed and result.seeds == list(range(1000, 1008))
    # every scenario, substrate and metric of the suite was compared
    suite = suites.load("quick")
    expected = sum(len(sc.substrates) * len(sc.metrics) for sc in suite.scenarios)
    assert len(result.rows) == expected
    assert all(len(r.now) == 8 and len(r.before) == 8 for r in result.rows)


def test_the_false_alarm_rate_stays_below_alpha_when_recorded_runs_are_split(unchanged_check):
    """All 16 runs of each scenario and substrate (8 baseline, 8 check seeds) are of the same
    controller and code: split at random into two halves 10,000 times, no split may look like a
    regression more often than alpha promises (docs/explanation/regression.md quotes the figures)."""
    by_group = {}
    for row in unchanged_check.rows:
        group = by_group.setdefault((row.scenario, row.substrate), ([], {}))
        group[0].append(row.metric)
        group[1][row.metric.name] = [*row.before, *row.now]
    groups = list(by_group.values())
    alpha = unchanged_check.alpha
    regressed, significant = regress.resampled_false_alarms(groups, alpha, splits=10000)
    print(f"false alarms: {regressed:.2%} of splits regressed, {significant:.2%} with an "
          f"adjusted p below {alpha}")
    assert significant <= alpha + 0.005  # Holm: at most alpha (Monte Carlo s.e. 0.002)
    assert regressed <= significant


@pytest.mark.parametrize("broken, scenario, metric", [
    (FlippedPotential, "light", "shape_index_mean"),
    (NoGuard, "light", "shape_index_mean"),
    (NoLight, "light", "steps_to_light"),
    (DoubledRandom, "aggregate-p0", "shape_index@150"),
])
def test_a_broken_controller_is_caught_and_the_failure_lists_what_regressed(
        broken, scenario, metric, store):
    with pytest.raises(AssertionError) as info:
        assert_no_regression(BASELINE, controller=broken, scenarios=[scenario],
                             substrates=["lattice"], store=store, workers=1)
    message = str(info.value)
    name = f"test_regress:{broken.__name__}"
    assert f"controller '{name}'" in message
    line = next(line for line in message.splitlines() if line.startswith(f"{scenario} "))
    # another controller than the baseline's: a comparison, in which it is worse
    assert metric in line and "worse" in line and "regressed" not in line
    assert "a comparison of two controllers, not a regression check" in message
    assert f"physswarm compare WORLD --controller turing --controller {name}" in message
    # never the advice to record turing's baseline again, which would overwrite it
    assert RECORD_COMMAND not in message
    assert (f"record a baseline of its own once:\n    physswarm regress record --controller "
            f"{name} --suite quick --seeds 8 --substrate lattice,physics --out "
            f"{BASELINE.parent / f'test_regress-{broken.__name__}-quick.json'}") in message


def test_a_regression_of_the_baselines_own_controller_says_how_to_record_it_again(store,
                                                                                  tmp_path):
    recorded = json.loads(BASELINE.read_text())
    light = next(sc for sc in recorded["scenarios"] if sc["id"] == "light")
    values = light["runs"]["lattice"]["values"]
    values["steps_to_light"] = [v / 2 for v in values["steps_to_light"]]  # it was twice as fast
    doctored = tmp_path / "turing-quick.json"
    doctored.write_text(json.dumps(recorded))
    with pytest.raises(AssertionError) as info:
        assert_no_regression(doctored, controller="turing", scenarios=["light"],
                             substrates=["lattice"], store=store, workers=1)
    message = str(info.value)
    line = next(line for line in message.splitlines() if "steps_to_light" in line)
    assert "regressed" in line and "comparison of two controllers" not in message
    assert message.endswith(f"record the baseline again:\n    {RECORD_COMMAND}")


def test_checking_another_controller_against_a_baseline_reads_as_a_comparison(store, capsys):
    # the baseline controller against turing's: faster to the light and less round
    # (docs/explanation/regression.md)
    result = regress.check(regress.read_baseline(BASELINE), controller="baseline",
                           substrates=["lattice"], scenarios=["light"], store=Store(store),
                           executor=Executor(workers=1), progress=False)
    assert result.between_controllers and not result.passed
    lines = result.report().splitlines()
    assert lines[0] == f"note: {result.comparison_note()}"
    assert "physswarm compare WORLD --controller turing --controller baseline" in lines[0]
    verdicts = {line.split()[2]: line for line in lines[2:-1]}
    assert verdicts["steps_to_light"].endswith("better")
    assert verdicts["shape_index_mean"].endswith("worse (higher is worse)")
    assert lines[-1].startswith("1 worse, 1 better of 3 comparisons")
    assert "regressed" not in result.report()


@pytest.mark.parametrize("broken, problem", [
    (WrongShape, "moves returned shape"),
    (FaceOutOfRange, "moves returned face 7"),
    (NotANumber, "potentials returned a value that is not finite"),
])
def test_a_controller_that_breaks_the_protocol_is_a_one_line_error_naming_it(broken, problem,
                                                                            store):
    with pytest.raises(ControllerError) as info:
        assert_no_regression(BASELINE, controller=broken, scenarios=["aggregate-p0"],
                             substrates=["lattice"], store=store, workers=1)
    message = str(info.value)
    assert f"controller 'test_regress:{broken.__name__}'" in message and problem in message
    assert "\n" not in message


def test_on_the_command_line_a_protocol_breaking_controller_is_one_line_and_exit_2(
        store, capsys):
    status = main(["regress", "check", "--baseline", str(BASELINE), "--controller",
                   "test_regress:NotANumber", "--substrate", "lattice", "--workers", "1",
                   "--store", str(store)])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1
    assert "controller 'test_regress:NotANumber': potentials returned" in err


# --- the statistics --------------------------------------------------------------------------


def test_holm_adjusts_step_down_and_keeps_the_order():
    adjusted = regress.verdicts.holm([0.01, 0.04, 0.03, 0.5])
    assert np.allclose(adjusted, [0.04, 0.09, 0.09, 0.5])


def test_a_verdict_needs_significance_the_worse_direction_and_a_change_beyond_tolerance():
    rng = np.random.default_rng(7)
    base = rng.normal(100, 5, 12)
    slower = suites.Metric("steps_to_light", "higher", 0.1)
    rows = regress.compare([
        ("a", "lattice", slower, base, base * 1.3),   # 30% slower: a regression
        ("b", "lattice", slower, base, base * 0.7),   # 30% faster: a change
        ("c", "lattice", slower, base, base * 1.05),  # 5% slower: within the tolerance
        ("d", "lattice", slower, base, rng.normal(100, 5, 12)),  # the same distribution
    ], alpha=0.05)
    assert [r.verdict for r in rows] == ["regressed", "changed", "ok", "ok"]
    assert rows[0].change == pytest.approx(0.3) and rows[0].effect == 1.0
    reached = suites.Metric("reached_light", "lower", 0.25)
    fewer = regress.compare([("e", "physics", reached, [1.0] * 12, [1.0] * 4 + [0.0] * 8)], 0.05)
    assert fewer[0].verdict == "regressed" and fewer[0].change == pytest.approx(-8 / 12)


def test_digests_cover_blocks_of_steps_and_name_where_rows_differ():
    rows = [{c: 0 for c in regress.COLUMNS} | {"step": s} for s in range(0, 251)]
    digests = regress.run_digests(rows)
    assert len(digests) == 3
    changed = [dict(r) for r in rows]
    changed[150]["moves"] = 1
    other = regress.run_digests(changed)
    assert other[0] == digests[0] and other[1] != digests[1] and other[2] == digests[2]
    assert regress.block_steps(0) == (0, 100) and regress.block_steps(1) == (101, 200)


def test_the_largest_group_share_leaves_the_recorded_digests_as_they_were():
    """The share is computed from the other columns' state: a digest hashes the columns the
    baselines were recorded with, so a baseline recorded before the column still checks."""
    assert regress.DIGESTED == tuple(c for c in regress.COLUMNS if c != "largest_group_share")
    rows = [{c: 0 for c in regress.COLUMNS} | {"step": s} for s in range(0, 101)]
    shared = [r | {"largest_group_share": 0.5} for r in rows]
    assert regress.run_digests(shared) == regress.run_digests(rows)


# --- the exact mode, on a small suite recorded here ------------------------------------------

SMALL_SUITE = """
[defaults]
seeds = 2
alpha = 0.05
tolerance = 0.1
substrates = ["lattice", "physics"]

[[scenario]]
id = "small-aggregate"
world = "aggregate"
set = { R = 3, width = 30, height = 30, start = [15, 15] }
steps = 150
metrics = [{ metric = "shape_index@150", worse = "higher" }, { metric = "moves_per_step", worse = "lower" }]
"""


@pytest.fixture(scope="module")
def small_baseline(tmp_path_factory):
    folder = tmp_path_factory.mktemp("regress-small")
    (folder / "small.toml").write_text(SMALL_SUITE)
    out = folder / "small.json"
    regress.record(str(folder / "small.toml"), out, store=Store(folder / "store"),
                   executor=Executor(workers=1), progress=False)
    return out


def test_the_exact_mode_passes_the_same_controller_rerun_elsewhere(small_baseline, tmp_path):
    # another name for the same program, a fresh store: every run is run again
    result = assert_no_regression(small_baseline, controller=Unchanged, same_seeds=True,
                                  store=tmp_path / "store", workers=1)
    assert result.runs == 4 and not result.differences


def test_the_exact_mode_names_the_first_run_metric_and_steps_of_one_changed_move(
        small_baseline, tmp_path):
    with pytest.raises(AssertionError) as info:
        assert_no_regression(small_baseline, controller=OneChangedMove, same_seeds=True,
                             store=tmp_path / "store", workers=1)
    message = str(info.value)
    # a module kept from a move may make it a round later in the same step (the lattice
    # decides again when a neighbour moved): then that run is unchanged, but not every run
    assert re.search(r"[1-4] of 4 runs differ .* the first: scenario 'small-aggregate' on "
                     r"(lattice|physics), seed [01]: .*, first in steps 101-200", message)


# --- the command line ------------------------------------------------------------------------


@pytest.mark.parametrize("args, problem", [
    (["record", "--suite", "nope", "--out", "x.json"], "suite file 'nope' cannot be read"),
    (["record", "--seeds", "1", "--out", "x.json"], "--seeds '1' must be >= 2"),
    (["record", "--substrate", "moon", "--out", "x.json"], "--substrate 'moon'"),
    (["record", "--out", "no/such/folder/x.json"], "must be a file in an existing folder"),
    (["record", "--controller", "nowhere", "--out", "x.json"], "unknown controller"),
    (["check", "--baseline", "missing.json"], "baseline file 'missing.json' cannot be read"),
    (["check", "--baseline", "bad.json"], "baseline file 'bad.json' is not JSON"),
    (["check", "--baseline", "other.json"], "is not a physswarm regress baseline"),
    (["check", "--baseline", "partial.json"],
     "baseline file 'partial.json', key 'controller': missing"),
])
def test_bad_input_is_one_line_and_exit_status_2(args, problem, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.json").write_text("{")
    (tmp_path / "other.json").write_text('{"format": 99}')
    (tmp_path / "partial.json").write_text('{"format": 1}')
    status = main(["regress", *args, "--store", "store"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and problem in err, err
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("entry, problem", [
    ('bogus = 1', "scenario 'small-aggregate', key 'bogus': unknown key"),
    ('set = { R = 999 }', "scenario 'small-aggregate', key 'set': world key 'R' = 999"),
    ('metrics = [{ metric = "speed", worse = "higher" }]', "key 'metric': 'speed' is not"),
    ('metrics = [{ metric = "active@end", worse = "up" }]', "key 'worse' = 'up': must be one of"),
    ('metrics = [{ metric = "active@end", worse = "lower", tolerance = -1 }]', "key 'tolerance'"),
    ('substrates = ["moon"]', "key 'substrates'"),
])
def test_a_malformed_suite_is_one_line_naming_the_scenario_and_the_key(entry, problem):
    lines = [line for line in SMALL_SUITE.splitlines()
             if not line.startswith(entry.split(" =")[0] + " =")]
    with pytest.raises(suites.SuiteError) as info:
        suites.loads("bad", "bad.toml", "\n".join([*lines, entry]))
    assert problem in str(info.value) and "\n" not in str(info.value)


def test_the_command_line_exact_check_exits_0_when_identical_and_1_at_a_difference(
        small_baseline, tmp_path, capsys):
    """Identical: in a process of its own, as CI runs it; a difference: the same command in
    this process (its exit status is main's return)."""
    args = ["regress", "check", "--baseline", str(small_baseline), "--substrate", "lattice",
            "--workers", "1", "--store", str(tmp_path / "store"), "--same-seeds"]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parent)}  # this file's controllers
    same = subprocess.run([sys.executable, "-m", "physswarm", *args], capture_output=True,
                          text=True, env=env)
    assert same.returncode == 0 and "all 2 runs identical" in same.stdout, same.stderr
    capsys.readouterr()
    assert main([*args, "--controller", "test_regress:OneChangedMove"]) == 1
    printed = capsys.readouterr().out
    assert "1 of 2 runs differ" in printed or "2 of 2 runs differ" in printed


def test_the_report_is_a_table_with_a_line_per_metric_and_a_verdict_line(unchanged_check):
    lines = unchanged_check.report().splitlines()
    assert lines[0].split() == ["scenario", "metric", "baseline", "now", "change", "effect",
                                "adj.", "p", "verdict"]
    assert len(lines) == len(unchanged_check.rows) + 2
    assert lines[1].startswith("light (lattice)") and "steps_to_light" in lines[1]
    assert lines[-1].startswith("0 regressed") and "check seeds 1000-1007" in lines[-1]


# --- a stored run's metrics, read only whole and within its steps ------------------------------


def test_a_run_cut_short_in_the_store_is_run_again_not_blamed_on_the_controller(
        small_baseline, tmp_path, capsys):
    import shutil

    store = tmp_path / "store"
    shutil.copytree(small_baseline.parent / "store", store)
    folder = sorted((store / "runs").iterdir())[0]
    lines = (folder / "metrics.csv").read_text().splitlines(keepends=True)
    (folder / "metrics.csv").write_text("".join(lines[:41]))  # cut after step 39, at a row
    result = assert_no_regression(small_baseline, controller="turing", same_seeds=True,
                                  store=store, workers=1)
    assert result.runs == 4 and not result.differences
    moved = [line for line in capsys.readouterr().err.splitlines() if "not whole" in line]
    assert len(moved) == 1 and str(folder) in moved[0]


CLAIM = """
[[claim]]
id = "late"
source = "a test"
text = "a shape read after the runs' last step"
world = "aggregate"
seeds = 5
quick_seeds = 5
min_seeds = 5
metric = "shape_index@200"
relation = "below"
than = 2
samples = [{}]
"""


@pytest.mark.parametrize("kind, text, names", [
    ("claims", CLAIM.replace("seeds = 5\n", "steps = 100\nseeds = 5\n", 1),
     ["claim 'late'", "key 'metric'", "step 200 is beyond the runs' 100 steps"]),
    ("claims", CLAIM.replace("samples = [{}]", "samples = [{ steps = 150 }]"),
     ["claim 'late'", "key 'metric'", "step 200 is beyond the runs' 150 steps"]),
    ("suite", SMALL_SUITE.replace("shape_index@150", "shape_index@151"),
     ["scenario 'small-aggregate'", "metrics 'shape_index@151'", "key 'metric'", "step 151 is beyond the runs' 150 steps"]),
])
def test_a_metric_at_a_step_beyond_the_runs_steps_is_refused_naming_file_entry_and_key(
        tmp_path, kind, text, names):
    from physswarm.analysis import claims

    path = tmp_path / f"{kind}.toml"
    path.write_text(text)
    error = claims.ClaimError if kind == "claims" else suites.SuiteError
    with pytest.raises(error) as info:
        claims.load(path) if kind == "claims" else suites.load(str(path))
    message = str(info.value)
    assert "\n" not in message and all(name in message for name in [str(path), *names]), message


def test_a_metric_past_a_runs_end_is_its_last_row_only_where_it_stopped_at_the_light(tmp_path):
    from physswarm.analysis.claims import ClaimError, metric_value
    from physswarm.batch.executor import execute
    from physswarm.batch.store import RunKey
    from physswarm.scenario import world as worlds

    near = worlds.load("light", ["R=2", "width=20", "height=20", "start=[12,10]",
                                 "light_source=[8,10]"])
    stopped = RunKey.of(near, "lattice", 0, steps=500)
    capped = RunKey.of(near, "lattice", 0, steps=5, stop_at_light=False)
    store = Store(tmp_path / "store")
    execute([stopped, capped], store, Executor(workers=1), progress=False)
    run = store.get(stopped)
    assert run.summary["steps_to_light"] == run.summary["steps_run"] < 400
    assert len(run.rows) == run.summary["steps_run"] + 1  # whole, shorter than its cap
    # the documented meaning: the group as it reached the light
    assert metric_value(run, "active@400") == run.rows[-1]["active"]
    with pytest.raises(ClaimError, match=r"step 400 is beyond the 5 steps of run \w+ \(light, "
                                         r"lattice, seed 0\)"):
        metric_value(store.get(capped), "active@400")
