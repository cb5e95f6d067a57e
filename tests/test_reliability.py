"""Nothing is lost and nothing is a traceback: stop signals, full and read-only disks, a video
that fails, two runs on the same outputs, a sweep that is stopped, and every file-system error
as one line naming its path, exit status 2."""

from __future__ import annotations

import csv
import errno
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import pytest
from conftest import read_video

from physswarm.cli import main as cli
from physswarm.media import video


def command(*args: str) -> list[str]:
    return [sys.executable, "-m", "physswarm.cli.main", *args]


def default_signals():  # a shell's background job ignores SIGINT, nohup SIGHUP
    for each in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(each, signal.SIG_DFL)


def one_line(err: str, *names: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and all(name in lines[0] for name in names), err


@pytest.fixture(scope="module")
def battery_store(tmp_path_factory):
    """A store that holds every run of a small battery (the quick claims, one seed each, on
    the lattice), and the arguments that ran it."""
    store = tmp_path_factory.mktemp("battery") / "store"
    args = ["validate", "--quick", "--seeds", "1", "--no-videos", "--substrate", "lattice",
            "--workers", "1"]  # in this process: no pool whose workers each compile numba
    assert cli.main([*args, "--store", str(store), "--out", str(store.parent / "report")]) == 0
    return store, args


@pytest.fixture
def small_disk(tmp_path):
    """mount(size=..., options=...) -> a folder on a small tmpfs of its own, or None where
    mounting is not allowed (the tests then make the write fail by hand)."""
    mounted = []

    def mount(size: str, options: str = ""):
        folder = tmp_path / f"disk{len(mounted)}"
        folder.mkdir()
        try:
            done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}{options}",
                                   "tmpfs", str(folder)], capture_output=True)
        except OSError:  # no mount command
            return None
        if done.returncode != 0:
            return None
        mounted.append(folder)
        return folder

    yield mount
    for folder in mounted:
        subprocess.run(["umount", str(folder)], check=True)


def full_disk_writes(monkeypatch, suffix: str):
    """Where no tmpfs can be mounted: writing a file whose name ends in `suffix` puts half
    of it on disk, then fails as a full disk does."""
    write_text = pathlib.Path.write_text

    def half_then_full(self, text, *args, **kwargs):
        if not self.name.endswith(suffix):
            return write_text(self, text, *args, **kwargs)
        write_text(self, text[: len(text) // 2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))

    monkeypatch.setattr(pathlib.Path, "write_text", half_then_full)


# --- a full disk, a read-only one, paths that are not what they should be ---------------------


def test_a_full_disk_is_one_line_and_leaves_no_temporary_file(tmp_path, small_disk, monkeypatch,
                                                              capsys):
    disk = small_disk("48k")
    if disk is None:
        disk = tmp_path / "disk"
        full_disk_writes(monkeypatch, ".tmp")
    out = disk / "run"
    # 1500 lattice steps: a metrics.csv of about 90 KB
    code = cli.main(["run", "light", "--substrate", "lattice", "--steps", "1500",
                     "--no-stop-at-light", "--quiet", "--out", str(out)])
    assert code == 2
    one_line(capsys.readouterr().err, str(out / "metrics.csv"), "No space left")
    assert not out.exists()  # no metrics.csv.tmp, no lock: the folder made for the run goes


def test_a_read_only_out_folder_is_one_line_before_the_run(tmp_path, small_disk, monkeypatch,
                                                           capsys):
    disk = small_disk("64k", ",ro")
    if disk is None:
        disk = tmp_path / "ro"
        mkdir = pathlib.Path.mkdir

        def read_only(self, *args, **kwargs):
            if str(self).startswith(str(disk)):
                raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(self))
            return mkdir(self, *args, **kwargs)

        monkeypatch.setattr(pathlib.Path, "mkdir", read_only)
    started = time.monotonic()
    assert cli.main(["run", "light", "--out", str(disk / "x"), "--quiet"]) == 2
    assert time.monotonic() - started < 10  # refused at once, not after a run of 10,000 steps
    one_line(capsys.readouterr().err, str(disk / "x"), "Read-only")


NODE = pytest.mark.skipif(shutil.which("node") is None and not os.environ.get("CI"),
                          reason="no Node.js here (apt-get install nodejs)")
UNDER_A_FILE = "'a_file' is a file, not a folder"


# Each case: (the command, its exit status, what its last line names, what it left that it
# should not have: temporary files, folders made for nothing, a report not written).

def _store_on_a_full_disk(disk, store, args, tmp_path):
    argv = ["sweep", "aggregate", "--grid", "p=8", "--seeds", "0-3", "--steps", "400",
            "--substrate", "lattice", "--workers", "1", "--store", str(disk / "st"),
            "--out", str(tmp_path / "x.csv")]
    return argv, 2, [f"cannot store run '{disk / 'st' / 'runs'}", "No space left",
                     "free some space"], lambda: [
        *(disk / "st" / "tmp").iterdir(),  # the run that did not fit, half written
        *(run for run in (disk / "st" / "runs").iterdir()
          if not (run / "timing.json").is_file())]


def _report_on_a_full_disk(disk, store, args, tmp_path):
    return ["report", str(store), "--out", str(disk / "report")], 2, [
        f"'{disk / 'report'}", "No space left", "free some space"], lambda: list(disk.iterdir())


def _validate_on_a_read_only_store_that_holds_every_run(disk, store, args, tmp_path):
    shutil.copytree(store, disk / "store")
    subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True)
    return [*args, "--store", str(disk / "store"), "--out", str(tmp_path / "report")], 0, [
        f"its record '{disk / 'store' / 'battery.json'}' is not updated", "Read-only"], \
        lambda: [] if (tmp_path / "report" / "index.html").is_file() else ["no report"]


@pytest.mark.parametrize("case, size", [(_store_on_a_full_disk, "40k"),
                                        (_report_on_a_full_disk, "12k"),
                                        (_validate_on_a_read_only_store_that_holds_every_run,
                                         "2m")])
def test_a_full_or_read_only_disk_is_one_line_naming_the_path_and_leaves_nothing_behind(
        tmp_path, small_disk, battery_store, capsys, case, size):
    """(Needs a tmpfs of its own: where mounting is not allowed, as for a user who is not
    root, it skips; CI runs as root.)"""
    disk = small_disk(size)
    if disk is None:
        pytest.skip("cannot mount a tmpfs here")
    argv, status, names, left = case(disk, *battery_store, tmp_path)
    capsys.readouterr()
    assert cli.main(argv) == status
    err = capsys.readouterr().err
    one_line(err.strip().splitlines()[-1], *names)  # after a progress line per run stored
    assert "Traceback" not in err and ".tmp" not in err
    assert left() == []


@pytest.mark.parametrize("argv, names", [
    (["run", "aggregate", "--out", "a_file/sub"], ["--out 'a_file/sub'", UNDER_A_FILE]),
    (["run", "aggregate", "--steps", "5", "--video", "a_folder/v.mp4"], ["a_folder/v.mp4", "folder"]),
    (["sweep", "aggregate", "--grid", "p=1", "--out", "a_folder"], ["'a_folder'", "folder"]),
    # refused before a run, not after all of them
    (["sweep", "aggregate", "--grid", "p=1", "--seeds", "0", "--substrate", "lattice",
      "--steps", "3", "--out", "a_file/x.csv"], ["--out 'a_file/x.csv'", UNDER_A_FILE]),
    (["validate", "--quick", "--seeds", "1", "--out", "a_file/report"],
     ["--out 'a_file/report'", UNDER_A_FILE]),
    (["sweep", "aggregate", "--grid", "p=1", "--store", "a_file/store", "--out", "x.csv"],
     ["store 'a_file/store'", UNDER_A_FILE]),
    pytest.param(["program", "a_folder", "light", "--out", "x.csv"],
                 ["program file 'a_folder' is a folder"], marks=NODE),
    (["run", "noise.toml"], ["noise.toml", "not a TOML text file"]),
    (["plot", "cut"], ["cut/metrics.csv", "line 4"]),
])
def test_paths_and_input_that_cannot_be_used_are_one_line_exit_2(tmp_path, monkeypatch, capsys,
                                                                 argv, names):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a_file").write_text("")
    (tmp_path / "a_folder" / "v.mp4").mkdir(parents=True)
    (tmp_path / "noise.toml").write_bytes(bytes(range(256)) * 8)
    (tmp_path / "cut").mkdir()
    (tmp_path / "cut" / "metrics.csv").write_text(
        "step,active,dormant,groups,small_groups,potential_region,shape_index,shape_raw,"
        "light_reached,moves\n0,89,0,1,0,89,1.0,3.3,0,0\n1,89,0,1,0,89,1.0,3.3,0,12\n2,89,0,1")
    before = sorted(p.name for p in tmp_path.iterdir())
    assert cli.main(argv) == 2
    one_line(capsys.readouterr().err, *names)
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_a_closed_pipe_on_standard_output_is_one_line():
    read, write = os.pipe()
    os.close(read)  # like `physswarm worlds --keys | head -1` once head has gone
    proc = subprocess.run(command("worlds", "--keys"), stdout=write, stderr=subprocess.PIPE,
                          text=True)
    os.close(write)
    assert proc.returncode == 2
    one_line(proc.stderr, "standard output")


# --- a video that cannot be written ---------------------------------------------------------


def test_a_video_that_fails_keeps_the_metrics_and_summary(tmp_path, small_disk, monkeypatch,
                                                          capsys):
    disk = small_disk("64k")
    if disk is None:
        disk = tmp_path / "disk"
        write = video.VideoWriter.write

        def fills_up(self, frame):
            if self.frames == 20:
                raise OSError(f"ffmpeg stopped while writing '{self.path}': No space left")
            write(self, frame)

        monkeypatch.setattr(video.VideoWriter, "write", fills_up)
    out = tmp_path / "run"
    # 3000 lattice steps, 301 frames of 960 x 704: far more than 64 KB
    code = cli.main(["run", "light", "--substrate", "lattice", "--steps", "3000",
                     "--no-stop-at-light", "--quiet", "--out", str(out), "--video",
                     str(disk / "v.mp4")])
    assert code == 2
    one_line(capsys.readouterr().err, f"video '{disk / 'v.mp4'}' not written")
    assert json.loads((out / "summary.json").read_text())["steps_run"] == 3000
    assert len((out / "metrics.csv").read_text().splitlines()) == 3002
    # no part file, no video that cannot be opened (and no folder made for it)
    assert not disk.exists() or list(disk.iterdir()) == []


# --- two runs on the same outputs -----------------------------------------------------------


def test_a_second_run_on_the_same_outputs_refuses_at_once(tmp_path, monkeypatch, capsys):
    """The second run is this process's (as another process's: the first holds the claims)."""
    monkeypatch.chdir(tmp_path)
    first = subprocess.Popen(
        command("run", "light", "--steps", "100000", "--no-stop-at-light", "--out", "run",
                "--video", "v/a.mp4", "--quiet"),
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=default_signals)
    part = tmp_path / "v" / "a.part.mp4"
    deadline = time.monotonic() + 30
    while not (part.exists() and part.stat().st_size > 0) and time.monotonic() < deadline:
        time.sleep(0.1)
    try:
        for args, names in ((["--out", "run", "--video", "v/b.mp4"], ["'run'", "in use"]),
                            (["--out", "other", "--video", "v/a.mp4"], ["v/a.mp4", "in use"])):
            capsys.readouterr()
            assert cli.main(["run", "light", "--steps", "5", "--quiet", *args]) == 2
            one_line(capsys.readouterr().err, *names)
        assert not (tmp_path / "other").exists() and not (tmp_path / "v" / "b.mp4").exists()
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=60)
    assert first.returncode == 128 + signal.SIGTERM
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["interrupted"] and summary["steps_run"] > 0
    frames, props = read_video(tmp_path / "v" / "a.mp4")
    assert len(frames) == props["count"] > 0


# --- stopping at start-up, and a sweep ------------------------------------------------------


@pytest.fixture
def ctrl_c_as_at_a_terminal():
    """SIGINT raises KeyboardInterrupt, as in a shell's foreground job. A suite started as a
    background job without job control (`pytest &` in a script) inherits SIGINT ignored, and
    so do xdist's workers; the command rightly keeps an ignored SIGINT ignored, so a Ctrl-C
    raised in the test would be lost and the run go through (exit 0 instead of 130)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_during_start_up_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys,
                                                               ctrl_c_as_at_a_terminal):
    from physswarm.scenario import world as worlds

    load = worlds.load

    def slow_load(*args, **kwargs):
        signal.raise_signal(signal.SIGINT)  # Ctrl-C while the world is read
        return load(*args, **kwargs)

    monkeypatch.setattr(worlds, "load", slow_load)
    monkeypatch.chdir(tmp_path)
    # a few steps: where the signal is lost, the run that goes through is short
    assert cli.main(["run", "light", "--steps", "5", "--video", "v.mp4"]) == 130
    one_line(capsys.readouterr().err, "stopped by SIGINT")
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_while_the_substrate_is_built_keeps_the_start(tmp_path, monkeypatch, capsys):
    import physswarm.runner.run as runner

    make = runner.make_substrate

    def interrupted_make(*args, **kwargs):
        sub = make(*args, **kwargs)
        signal.raise_signal(signal.SIGTERM)
        return sub

    monkeypatch.setattr(runner, "make_substrate", interrupted_make)
    out = tmp_path / "run"
    assert cli.main(["run", "light", "--quiet", "--out", str(out)]) == 128 + signal.SIGTERM
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and summary["steps_run"] == 0 and summary["signal"] == "SIGTERM"


@pytest.mark.parametrize("signum, workers", [(signal.SIGINT, "1"), (signal.SIGTERM, "2")])
def test_a_stopped_sweep_keeps_only_the_runs_it_completed(tmp_path, signum, workers):
    """A signal in the middle of a sweep (run here, or in a pool of worker processes): a
    one-line stop, exit status 128 + the signal, only complete runs in the store, and the
    same command run again finishes the rest."""
    out, store = tmp_path / "sweep.csv", tmp_path / "store"
    sweep = command("sweep", "light", "--grid", "p=8", "--seeds", "0-5", "--steps", "60",
                    "--substrate", "physics", "--store", str(store), "--workers", workers,
                    "--out", str(out))
    proc = subprocess.Popen(sweep, cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=default_signals)
    deadline = time.monotonic() + 120
    while not list(store.glob("runs/*/summary.json")) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)  # into the next run
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, stderr
    one_line(stderr.splitlines()[-1], "stopped after")
    assert "Traceback" not in stderr and not out.exists()
    kept = [json.loads(p.read_text()) for p in store.glob("runs/*/summary.json")]
    assert 1 <= len(kept) < 6
    assert all(not s["interrupted"] and (s["steps_run"] == 60 or s["steps_to_light"])
               for s in kept)
    again = subprocess.run(sweep, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    with open(out) as fh:
        assert [r["seed"] for r in csv.DictReader(fh)] == [str(s) for s in range(6)]


STUCK = """
from pathlib import Path

from physswarm.controllers.turing import TuringController


class Stuck(TuringController):
    \"\"\"Moves for two control steps, then loops for ever in Python.\"\"\"

    steps = 0

    def draw_move_noise(self, rng, n):
        Stuck.steps += 1  # once a control step
        return super().draw_move_noise(rng, n)

    def moves(self, view, channel, own_potential, noise):
        if Stuck.steps > 2:
            Path("stuck").touch()
            while True:
                pass
        return super().moves(view, channel, own_potential, noise)
"""


@pytest.mark.parametrize("argv, signals, status", [
    (["run", "aggregate", "--out", "run", "--quiet"], (signal.SIGINT, signal.SIGINT), 130),
    (["run", "aggregate", "--out", "run", "--quiet"], (signal.SIGINT, signal.SIGTERM),
     128 + signal.SIGTERM),
    (["run", "aggregate", "--out", "run", "--quiet"], (signal.SIGTERM, signal.SIGHUP),
     128 + signal.SIGHUP),
    (["sweep", "aggregate", "--grid", "p=8", "--seeds", "0", "--workers", "1", "--store",
      "store", "--out", "x.csv"], (signal.SIGINT, signal.SIGINT), 130),
])
def test_a_second_signal_ends_a_run_whose_controller_never_returns(tmp_path, argv, signals,
                                                                   status):
    """The first signal asks for a stop after the control step under way, which never ends;
    the second ends it at once, keeping what was done: a run's outputs are written within the
    issue's 2 s (the interpreter's own exit, numba's teardown, takes about a second more on
    a busy machine; the code before this never ended at all)."""
    (tmp_path / "stuck.py").write_text(STUCK)
    proc = subprocess.Popen(command(*argv, "--substrate", "lattice", "--controller",
                                    "stuck.py:Stuck"),
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=default_signals)
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "stuck").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signals[0])
        with pytest.raises(subprocess.TimeoutExpired):
            proc.wait(timeout=1)  # asked to stop after the step: the step never ends
        proc.send_signal(signals[1])
        cut = time.monotonic()
        while (argv[0] == "run" and not (tmp_path / "run" / "summary.json").exists()
               and time.monotonic() < cut + 2):
            time.sleep(0.01)
        assert argv[0] != "run" or (tmp_path / "run" / "summary.json").exists()
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == status, err
    assert "Traceback" not in err
    if argv[0] == "run":  # what was done is kept
        summary = json.loads((tmp_path / "run" / "summary.json").read_text())
        assert summary["interrupted"] and summary["signal"] == signal.Signals(signals[1]).name
        assert summary["steps_run"] == 2
        assert len((tmp_path / "run" / "metrics.csv").read_text().splitlines()) == 1 + 3
    else:
        one_line(err.splitlines()[-1], "stopped after 0 of 1 runs")
        assert not list((tmp_path / "store").glob("runs/*"))


# --- what a summary and a sweep row record --------------------------------------------------


def test_the_summary_records_the_run_length_and_stop_rule_used(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", "light", "--substrate", "lattice", "--steps", "7",
                     "--no-stop-at-light", "--quiet", "--out", str(out)]) == 0
    params = json.loads((out / "summary.json").read_text())["params"]
    assert params["steps"] == 7 and params["stop_at_light"] is False


def test_sweep_rows_are_labelled_with_the_values_run(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    assert cli.main(["sweep", "aggregate", "--grid", "steps=2,3", "--grid", "R=2", "--seeds", "0",
                     "--substrate", "lattice", "--workers", "1", "--out", str(out)]) == 0
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["steps"], r["steps_run"], r["R"]) for r in rows] == [("2", "2", "2.0"),
                                                                    ("3", "3", "2.0")]


# --- plug-ins that fail: one line naming the controller and what failed ---------------------

PLUGIN = """
import sys
import numpy as np
from physswarm.controllers.turing import TuringController
from physswarm.core.keys import Key

class C(TuringController):
{body}
"""
#: (what the class body does wrong, the world it runs on, what the error names): raising in
#: __init__ or a phase, draws of the wrong shape or not numbers, keys declared wrong.
BROKEN = [
    ("    def __init__(self, params):\n        raise RuntimeError('boom')", "aggregate",
     ["__init__ raised RuntimeError: boom", ", line 9"]),
    ("    def potentials(self, *args):\n        raise ValueError('bad phase')", "aggregate",
     ["potentials raised ValueError: bad phase"]),
    ("    def revives(self, view):\n        raise KeyError('x')", "growth",
     ["revives raised KeyError"]),
    ("    def goes_dormant(self, potential, rng):\n        return 1 / 0", "aggregate",
     ["goes_dormant raised ZeroDivisionError"]),
    ("    def draw_move_noise(self, rng, n):\n        return np.full((n, 2), np.nan)", "aggregate",
     ["draw_move_noise", "not a finite number"]),
    ("    def draw_move_noise(self, rng, n):\n        return rng.random(n)", "aggregate",
     ["draw_move_noise returned shape"]),
    ("    def draw_move_noise(self, rng, n):\n        return rng.random((n + 1, 2))", "aggregate",
     ["draw_move_noise returned shape"]),
    ("    calls = 0\n    def draw_move_noise(self, rng, n):\n        self.calls += 1\n"
     "        return rng.random((n, 2 + self.calls % 2))", "aggregate",
     ["draws per module", "before"]),
    ("    def draw_uniform(self, rng, n):\n        return rng.random(n + 1)", "growth",
     ["draw_uniform returned shape"]),
    ("    def draw_uniform(self, rng, n):\n        return np.full(n, np.nan)", "growth",
     ["draw_uniform returned a value outside [0, 1)"]),
    ("    def draw_uniform(self, rng, n):\n        return np.full(n, 2.0)", "growth",
     ["draw_uniform returned a value outside [0, 1)"]),
    ("    KEYS = {**TuringController.KEYS, 'zz': Key(int, 'x', '0..9', lambda v: True, '')}",
     "aggregate", ["world key 'zz' with a default 'x' that is not of its type"]),
    ("    KEYS = {**TuringController.KEYS, 'zz': Key(int, 1, '0..9', lambda v: 1 / 0, '')}",
     "aggregate", ["world key 'zz' whose check raised ZeroDivisionError"]),
    ("    pass\nsys.exit(0)", "aggregate", ["importing", "raised SystemExit: 0"]),
    ("    pass\nsys.exit(3)", "aggregate", ["importing", "raised SystemExit: 3"]),
]


@pytest.mark.parametrize("body, world, names", BROKEN)
def test_a_plug_in_that_fails_is_one_line_naming_it_and_writes_nothing(
        body, world, names, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    name = f"broken_{abs(hash(body)) % 10**8}"  # a module name of its own, not one imported
    (tmp_path / f"{name}.py").write_text(PLUGIN.format(body=body))
    status = cli.main(["run", world, "--set", "R=2", "--steps", "3", "--substrate", "lattice",
                       "--controller", f"{name}.py:C", "--quiet", "--out", "out"])
    assert status == 2
    one_line(capsys.readouterr().err, f"'{name}.py:C'", *names)
    assert not (tmp_path / "out").exists()
