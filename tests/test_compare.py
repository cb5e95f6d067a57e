"""physswarm compare: controllers side by side on one world, with intervals and Holm."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from physswarm.analysis import compare
from physswarm.batch.executor import Executor
from physswarm.batch.store import Store
from physswarm.cli.main import main

#: The quick suite's light scenario: 37 modules, the light 14 cells away (about 110 steps).
SMALL_LIGHT = ["R=3", "width=30", "height=20", "start=[24,10]", "light_source=[10,10]"]
SEEDS = list(range(6))
#: The bundled Turing controller, and the same class named by its module path (a plug-in to
#: the registry: another world key, other run keys, the same program).
SAME_AS_TURING = "physswarm.controllers.turing:TuringController"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return Store(tmp_path_factory.mktemp("compare-store"))


def _compare(controllers, store, world="light", overrides=SMALL_LIGHT, seeds=SEEDS):
    return compare.compare(world, controllers, ["lattice"], seeds, steps=400,
                           overrides=overrides, store=store, executor=Executor(workers=1),
                           progress=False)


@pytest.fixture(scope="module")
def turing_and_baseline(store):
    return _compare(["turing", "baseline"], store)


def test_a_controller_compared_with_itself_differs_in_nothing(store):
    result = _compare(["turing", SAME_AS_TURING], store)
    against = [r for r in result.rows if r.controller == SAME_AS_TURING]
    assert [r.metric for r in against] == list(compare.METRICS)
    first = {r.metric: r for r in result.rows if r.controller == "turing"}
    for row in against:
        assert row.values == first[row.metric].values  # the same runs, seed for seed
        estimate, low, high = row.difference
        assert estimate == 0 and low <= 0 <= high
        assert row.p_value == 1 and row.adjusted_p == 1
    # the two labels would both be "turing": the names tell them apart
    assert result.labels == ("turing", SAME_AS_TURING)


def test_turing_takes_longer_to_the_light_than_the_baseline_and_is_rounder(turing_and_baseline):
    # the baseline (light and guard, no potential) is known to reach the light about twice as
    # fast and less round (docs/explanation/regression.md, "What the quick suite catches")
    rows = {r.metric: r for r in turing_and_baseline.rows if r.controller == "baseline"}
    steps, shape = rows["steps_to_light"], rows["shape_index_mean"]
    assert steps.reference == "turing" and steps.reached == len(SEEDS)
    assert steps.difference[2] < 0 and steps.adjusted_p < 0.05  # the whole interval below 0
    assert shape.difference[1] > 0 and shape.adjusted_p < 0.05


def test_holm_adjusted_p_values_are_at_least_the_raw_ones_and_keep_their_order(store):
    result = _compare(["turing", "baseline", SAME_AS_TURING], store)
    tested = [r for r in result.rows if r.p_value is not None]
    assert len(tested) == result.families == 2 * len(compare.METRICS)
    raw = np.array([r.p_value for r in tested])
    adjusted = np.array([r.adjusted_p for r in tested])
    assert (adjusted >= raw).all() and (adjusted <= 1).all()
    order = np.argsort(raw, kind="stable")
    assert (np.diff(adjusted[order]) >= 0).all()
    # Holm's step-down, written out: the k-th smallest p times (m - k), running maximum
    m = raw.size
    expected = np.minimum(np.maximum.accumulate(raw[order] * (m - np.arange(m))), 1)
    assert np.allclose(adjusted[order], expected)
    assert raw.min() < 0.05 and (adjusted > raw).any()  # the adjustment does something here


def test_the_table_and_the_csv_say_the_same(turing_and_baseline):
    text = compare.table(turing_and_baseline)
    lines = text.splitlines()
    assert lines[0] == "light: turing, baseline on lattice, seeds 0-5 (6 runs each)"
    assert lines[1].split()[:4] == ["substrate", "metric", "controller", "median"]
    assert "minus turing [95%]" in lines[1] and "Holm" in lines[-1]
    rows = list(csv.DictReader(io.StringIO(compare.csv_text(turing_and_baseline))))
    assert tuple(rows[0]) == compare.CSV_FIELDS
    assert len(rows) == len(lines) - 3 == 2 * len(compare.METRICS)
    steps = next(r for r in rows if r["controller"] == "baseline"
                 and r["metric"] == "steps_to_light")
    line = next(line for line in lines if "baseline" in line and "steps to the light" in line)
    assert f"{float(steps['median']):.4g} [" in line
    assert f"{float(steps['difference']):+.4g} [{float(steps['low']):+.4g}" in line


def test_the_command_writes_the_csv_and_the_page_and_prints_the_table(store, tmp_path, capsys):
    out = tmp_path / "cmp"
    status = main(["compare", "aggregate", "--controller", "turing", "--controller",
                   "baseline", "--substrate", "lattice", "--seeds", "0-2", "--steps", "60",
                   "--set", "R=3", "--set", "width=30", "--set", "height=30",
                   "--set", "start=[15,15]", "--store", str(store.root), "--workers", "1",
                   "--out", str(out)])
    printed = capsys.readouterr().out
    assert status == 0
    assert printed.startswith("aggregate: turing, baseline on lattice, seeds 0-2")
    assert "steps to the light" not in printed  # a world without a light
    page = (out / "index.html").read_text()
    assert "<h1>turing, baseline on aggregate</h1>" in page
    assert "minus turing [95%]" in page and (out / "figures" / "compare-lattice.png").is_file()
    rows = list(csv.DictReader(open(out / "compare.csv")))
    assert {r["metric"] for r in rows} == set(compare.METRICS) - {"steps_to_light"}
    for row in rows:  # every figure of the table is on the page
        if row["controller"] == "baseline":
            assert f"{float(row['median']):.4g} [" in page


@pytest.mark.parametrize("controllers, problem", [
    (["turing"], "compare needs two controllers or more"),
    (["turing", "turing"], "--controller 'turing' is given twice"),
    (["turing", "nowhere"], "unknown controller"),
])
def test_bad_controllers_are_one_line_and_exit_status_2(controllers, problem, tmp_path, capsys):
    args = [a for c in controllers for a in ("--controller", c)]
    status = main(["compare", "light", *args, "--substrate", "lattice", "--store",
                   str(tmp_path / "store"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and problem in err, err
    assert not (tmp_path / "out").exists() and not (tmp_path / "store").exists()
