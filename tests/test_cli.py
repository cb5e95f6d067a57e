"""The physswarm command: outputs, listing, and one-line errors that write nothing."""

import csv
import json
import subprocess
import sys

import pytest

from physswarm.cli import main as cli
from physswarm.core import metrics

SUMMARY_KEYS = {"world", "substrate", "seed", "params", "steps_run", "modules_initial",
                "active_final", "dormant_final", "groups_final", "steps_to_light",
                "shape_index_mean", "shape_raw_mean", "steps_since_move_final", "longest_stall",
                "interrupted"}


def test_run_writes_summary_and_metrics(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", "light", "--substrate", "lattice", "--steps", "30", "--seed", "2",
                     "--set", "p=4", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= summary.keys()
    assert summary["params"]["p"] == 4.0 and summary["steps_run"] == 30
    assert summary["steps_to_light"] is None and summary["modules_initial"] == 89
    rows = metrics.read_metrics(out / "metrics.csv")
    assert tuple(rows[0]) == metrics.COLUMNS
    assert [r["step"] for r in rows] == list(range(31))
    assert "light not reached" in capsys.readouterr().out


def test_worlds_lists_every_bundled_world(capsys):
    assert cli.main(["worlds"]) == 0
    listed = {line.split()[0] for line in capsys.readouterr().out.splitlines()}
    assert {"aggregate", "light", "wall_gap5", "wall_gap3", "growth", "replication",
            "reticulate"} <= listed


@pytest.mark.parametrize("args, names", [
    (["run", "light", "--set", "w=1.5"], "'w' = 1.5"),
    (["run", "light", "--set", "bogus=1"], "'bogus'"),
    (["run", "no_such_world"], "'no_such_world'"),
    (["run", "light", "--set", "R"], "'R'"),
    (["run", "light", "--steps", "0"], "--steps '0' must be >= 1"),
    (["run", "light", "--seed", "x"], "--seed 'x' is not a whole number"),
    (["run", "light", "--substrate", "foo"], "invalid choice: 'foo'"),
])
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, args, names):
    out = tmp_path / "never"
    proc = subprocess.run([sys.executable, "-m", "physswarm.cli.main", *args, "--out", str(out)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and names in lines[0]
    assert not out.exists()


def test_sweep_writes_one_row_per_run(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    assert cli.main(["sweep", "aggregate", "--grid", "p=0,8", "--seeds", "0-1", "--steps", "5",
                     "--substrate", "lattice", "--workers", "1", "--out", str(out),
                     "--store", str(tmp_path / "store")]) == 0
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    # labelled with the values the runs used (p is a number: 0.0)
    assert [(r["p"], r["seed"]) for r in rows] == [("0.0", "0"), ("0.0", "1"), ("8.0", "0"),
                                                   ("8.0", "1")]
    assert all(r["steps_run"] == "5" and r["substrate"] == "lattice" for r in rows)


def test_sweep_sets_the_substrates_side_by_side(tmp_path, capsys):
    out = tmp_path / "both.csv"
    # the light 10 cells from the group: both substrates reach it within a few dozen steps
    assert cli.main(["sweep", "light", "--grid", "p=8", "--seeds", "1-2", "--steps", "300",
                     "--set", "light_source=[70,51]", "--substrate", "lattice,physics",
                     "--workers", "1", "--out", str(out), "--store", str(tmp_path / "store")]) == 0
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["substrate"], r["seed"]) for r in rows] == [
        ("lattice", "1"), ("lattice", "2"), ("physics", "1"), ("physics", "2")]
    assert all(r["steps_to_light"] for r in rows)
    table = capsys.readouterr().out
    assert "physics / lattice median steps to the light:" in table
    assert cli.main(["sweep", "light", "--grid", "p=8", "--substrate", "lattice,nope",
                     "--out", str(tmp_path / "never.csv"), "--store", str(tmp_path / "s2")]) == 2
    assert not (tmp_path / "never.csv").exists()


def test_same_seed_same_bytes_in_two_processes(tmp_path):
    """A run in a fresh interpreter and the same run in this one (which has run others before
    it): the same bytes; another seed, other bytes."""
    def in_this_process(name, seed):
        out = tmp_path / name
        assert cli.main(["run", "growth", "--substrate", "lattice", "--steps", "60", "--seed",
                         seed, "--quiet", "--out", str(out)]) == 0
        return (out / "summary.json").read_bytes(), (out / "metrics.csv").read_bytes()

    out = tmp_path / "a"
    subprocess.run([sys.executable, "-m", "physswarm.cli.main", "run", "growth", "--substrate",
                    "lattice", "--steps", "60", "--seed", "11", "--quiet", "--out", str(out)],
                   check=True, cwd=tmp_path)
    fresh = (out / "summary.json").read_bytes(), (out / "metrics.csv").read_bytes()
    assert in_this_process("b", "11") == fresh
    assert in_this_process("c", "12")[1] != fresh[1]


def test_the_help_loads_no_simulation_or_analysis():
    """Each subcommand module imports what its run needs inside its cmd function, so that
    `physswarm --help` (and a bad option) is quick."""
    probe = ("import sys; from physswarm.cli.main import build_parser; build_parser(); "
             "print(' '.join(sys.modules))")
    loaded = set(subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                                check=True).stdout.split())
    heavy = {"pymunk", "numba", "matplotlib", "physswarm.analysis", "physswarm.batch.sweep",
             "physswarm.batch.executor", "physswarm.substrates.physics.substrate",
             "physswarm.substrates.lattice.substrate"}
    assert not heavy & loaded


SWEEP = ["sweep", "aggregate", "--grid", "R=1", "--seeds", "0", "--steps", "2", "--substrate",
         "lattice", "--out", "s.csv"]
ROBUSTNESS = ["robustness", "--imperfection", "skip_rate", "--levels", "0.1", "--world",
              "aggregate", "--substrate", "lattice", "--seeds", "0", "--steps", "2", "--out",
              "rob"]
RUN = ["run", "aggregate", "--substrate", "lattice", "--steps", "2", "--quiet", "--out", "o"]


def _with(base: list[str], *more: str, dropping: str | None = None) -> list[str]:
    """`base` with `more` options, less the option `dropping` and its value."""
    if dropping is not None:
        at = base.index(dropping)
        base = base[:at] + base[at + 2:]
    return [*base, *more]


#: (command line, what the one-line error names): a single-value option given twice, a world
#: key given by two options, seeds and lists no one could mean, scheduler addresses that are
#: not addresses.
CONFLICTS = [
    (_with(RUN, "--seed", "1", "--seed", "2"), "--seed"),
    (_with(RUN, "--out", "o2"), "--out"),
    (_with(RUN, "--steps", "3"), "--steps"),
    (_with(SWEEP, "--substrate", "physics"), "--substrate"),
    (_with(ROBUSTNESS, "--levels", "0.2"), "--levels"),
    (["validate", "--claims", "paper", "--claims", "program", "--out", "rep"], "--claims"),
    (_with(RUN, "--set", "R=1", "--set", "R=2"), "--set R="),
    (_with(RUN, "--set", "steps=3"), "'steps'"),
    (_with(RUN, "--set", 'controller="baseline"', "--controller", "turing"), "'controller'"),
    (_with(SWEEP, "--set", "steps=3"), "'steps'"),
    (_with(SWEEP, "--set", "R=2"), "'R'"),
    (["program", "p.js", "light", "--set", "p=1", "--grid", "p=2,3", "--out", "s.csv"], "'p'"),
    (_with(ROBUSTNESS, "--set", "skip_rate=0.5"), "skip_rate"),
    *[(_with(SWEEP, "--seeds", seeds, dropping="--seeds"), "--seeds")
      for seeds in ("0-1000000000000", "1,1", "4294967296", "3-1", "0-10000")],
    (_with(RUN, "--seed", "4294967296"), "--seed"),
    (_with(SWEEP, "--grid", "p=1,1"), "--grid"),
    (_with(SWEEP, "--substrate", "lattice,lattice", dropping="--substrate"), "--substrate"),
    (_with(ROBUSTNESS, "--world", "aggregate,aggregate", dropping="--world"), "--world"),
    (_with(ROBUSTNESS, "--imperfection", "skip_rate,skip_rate", dropping="--imperfection"),
     "--imperfection"),
    *[(_with(SWEEP, "--scheduler", address), "--scheduler")
      for address in ("", "not an address", "tcp://localhost:99999", "foo://host:8786",
                      "tcp://:8786", "tcp://host:port")],
]


@pytest.mark.parametrize("argv, named", CONFLICTS)
def test_options_that_contradict_or_mean_nothing_are_one_line_before_anything_runs(
        argv, named, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    try:
        status = cli.main([*argv, "--store", "store"] if argv[0] != "run" else argv)
    except SystemExit as exc:  # argparse's own errors
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and named in err, err
    assert not any(tmp_path.iterdir())  # no store, no output


def test_a_scheduler_address_dask_takes_is_accepted():
    from physswarm.batch.executor import address_problem

    for address in ("tcp://127.0.0.1:8786", "host:8786", "tls://h.example:1", "tcp://[::1]:8786",
                    "inproc://10.0.0.1/1234/1", "tcp://scheduler"):
        assert address_problem(address) is None, address
