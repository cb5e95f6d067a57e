"""The controller is named wherever a run is: the progress bar and lines, the run's summary,
the sweep table and CSV, the captions of videos and snapshots, the validation report's."""

from __future__ import annotations

import csv
import json

import pytest

from physswarm.batch import sweep as batch
from physswarm.batch.executor import Executor, execute
from physswarm.batch.store import RunKey, Store
from physswarm.cli import recording as recordings
from physswarm.cli.main import build_parser, main
from physswarm.cli.run import format_summary
from physswarm.controllers.turing import TuringController
from physswarm.core import registry
from physswarm.media.report import ReportMedia
from physswarm.runner.run import run
from physswarm.scenario import world as worlds

SMALL = ["R=2", "width=20", "height=20", "start=[10,10]", "light_source=[4,10]"]


class Named(TuringController):
    """A subclass with a name of its own."""

    name = "named"


class Unnamed(TuringController):
    """A subclass that keeps its parent's name, 'turing'."""


def _world(controller: str) -> worlds.World:
    return worlds.load("light", [*SMALL, f"controller={worlds.toml_value(controller)}"])


def test_a_run_is_labelled_by_its_controllers_own_name_or_else_by_how_it_was_named():
    assert registry.controller_label("turing") == "turing"
    assert registry.controller_label("baseline") == "baseline"
    assert registry.controller_label("physswarm.controllers.turing:TuringController") == "turing"
    assert registry.controller_label("test_controller_named:Named") == "named"
    # keeping the parent's name would label its runs as the bundled controller's
    assert registry.controller_label("test_controller_named:Unnamed") == \
        "test_controller_named:Unnamed"


@pytest.mark.parametrize("controller", ["turing", "baseline"])
def test_the_progress_bar_names_the_controller(controller, capsys):
    run(_world(controller), substrate="lattice", steps=3, progress=True)
    assert f"light (lattice, {controller})" in capsys.readouterr().err


def test_the_progress_lines_of_a_batch_name_the_controller(tmp_path, capsys):
    keys = [RunKey.of(_world(c), "lattice", 0, steps=3) for c in ("turing", "baseline")]
    execute(keys, Store(tmp_path), Executor(workers=1), progress=None)  # not a terminal: lines
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("[1/2] light lattice turing seed 0 (")
    assert lines[1].startswith("[2/2] light lattice baseline seed 0 (")


def test_the_run_summary_names_the_controller(tmp_path, capsys):
    for controller in ("turing", "baseline"):
        assert main(["run", "light", "--substrate", "lattice", "--controller", controller,
                     "--steps", "3", *(a for s in SMALL for a in ("--set", s)),
                     "--out", str(tmp_path / controller)]) == 0
        first = capsys.readouterr().out.splitlines()[0]
        assert first.startswith(f"light on lattice, controller {controller}, seed 0: 3 steps")
    summary = json.loads((tmp_path / "baseline" / "summary.json").read_text())
    assert format_summary(summary, 0.0, tmp_path).startswith(
        "light on lattice, controller baseline, seed 0")


def test_the_sweep_table_and_csv_name_the_controller(tmp_path, capsys):
    out = tmp_path / "one.csv"
    assert main(["sweep", "light", "--grid", "p=0,8", "--controller", "turing", "--seeds", "0",
                 "--steps", "3", "--substrate", "lattice", *(a for s in SMALL for a in ("--set", s)),
                 "--workers", "1", "--out", str(out), "--store", str(tmp_path / "store")]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].split()[:3] == ["point", "substrate", "controller"]
    assert all(line.split()[2] == "turing" for line in table[1:3])
    assert [r["controller"] for r in csv.DictReader(open(out))] == ["turing", "turing"]
    rows = batch.sweep("light", {"controller": ["turing", "baseline"]}, [0], tmp_path / "two.csv",
                       substrates=("lattice",), steps=3, overrides=SMALL,
                       store=Store(tmp_path / "store"), executor=Executor(workers=1),
                       progress=False)
    lines = batch.table(rows, ["controller"]).splitlines()
    assert [line.split()[2] for line in lines[1:]] == ["turing", "baseline"]
    with open(tmp_path / "two.csv") as fh:  # the grid's column, not a second one
        assert next(csv.reader(fh))[:3] == ["controller", "substrate", "seed"]


def test_the_sweep_columns_say_median_or_mean():
    header = batch.table([], ["p"]).splitlines()[0]
    assert "median steps" in header
    for column in ("shape", "moves/step", "started", "groups>3"):
        assert f"mean {column}" in header


@pytest.mark.parametrize("controller", ["turing", "baseline"])
def test_video_and_snapshot_captions_name_the_controller(controller, tmp_path):
    args = build_parser().parse_args(["run", "light", "--substrate", "lattice", "--controller",
                                      controller, "--snapshots", "0"])
    world = _world(controller)
    recording = recordings.opener(args, world, tmp_path)()
    assert recording.renderer.caption == f"light · lattice · {controller} · seed 0"
    key = RunKey.of(world, "lattice", 3, steps=3)
    (report_recording,) = ReportMedia({}).observers(key, tmp_path)
    report_recording.video.close()
    assert report_recording.renderer.caption == f"light · lattice · {controller} · seed 3"
