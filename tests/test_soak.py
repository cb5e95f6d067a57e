"""Soak (opt-in, PHYSSWARM_SLOW=1; about 40 minutes on one core): 10,000 control steps of the
growth world (about 1100 modules) and of both wall worlds on disks, with the invariant check
on after every step: no violation, no traceback, every step run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest


@pytest.mark.skipif(not os.environ.get("PHYSSWARM_SLOW"),
                    reason="10,000 steps each, about 40 minutes: set PHYSSWARM_SLOW=1 to run")
@pytest.mark.parametrize("world", ["growth", "wall_gap3", "wall_gap5"])
def test_ten_thousand_steps_hold_every_invariant(tmp_path, world):
    out = tmp_path / world
    started = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "physswarm.cli.main", "run", world, "--steps", "10000",
                           "--no-stop-at-light", "--check", "--quiet", "--seed", "1", "--out",
                           str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps_run"] == 10000 and summary["violation"] is None
    print(f"{world}: {summary['steps_run']} steps, {summary['modules_initial']} -> "
          f"{summary['active_final']} active, {summary['dormant_final']} dormant, "
          f"{time.perf_counter() - started:.0f} s")
