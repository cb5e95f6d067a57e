"""Nothing is lost and nothing is a traceback: stop signals at start-up and in a sweep, and
what a summary records."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from physswarm import cli


def command(*args: str) -> list[str]:
    return [sys.executable, "-m", "physswarm.cli", *args]


def default_signals():  # a shell's background job ignores SIGINT, nohup SIGHUP
    for each in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(each, signal.SIG_DFL)


def one_line(err: str, *names: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and all(name in lines[0] for name in names), err


# --- stopping at start-up, and a sweep ------------------------------------------------------


def test_ctrl_c_during_start_up_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys):
    from physswarm import world as worlds

    load = worlds.load

    def slow_load(*args, **kwargs):
        signal.raise_signal(signal.SIGINT)  # Ctrl-C while the world is read
        return load(*args, **kwargs)

    monkeypatch.setattr(worlds, "load", slow_load)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "light", "--video", "v.mp4"]) == 130
    one_line(capsys.readouterr().err, "stopped by SIGINT")
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_while_the_substrate_is_built_keeps_the_start(tmp_path, monkeypatch, capsys):
    import physswarm.run as runner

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
    sweep = command("sweep", "light", "--grid", "p=8", "--seeds", "0-9", "--steps", "60",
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
    assert 1 <= len(kept) < 10
    assert all(not s["interrupted"] and (s["steps_run"] == 60 or s["steps_to_light"])
               for s in kept)
    again = subprocess.run(sweep, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    with open(out) as fh:
        assert [r["seed"] for r in csv.DictReader(fh)] == [str(s) for s in range(10)]


# --- what a summary and a sweep row record --------------------------------------------------


def test_the_summary_records_the_run_length_and_stop_rule_used(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", "light", "--substrate", "lattice", "--steps", "7",
                     "--no-stop-at-light", "--quiet", "--out", str(out)]) == 0
    params = json.loads((out / "summary.json").read_text())["params"]
    assert params["steps"] == 7 and params["stop_at_light"] is False


