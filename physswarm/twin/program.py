"""Run the author's published program (``cell_robot2024Project4Final.js``) headless on Node.js.

The program's text is not part of physswarm: the user gives the path of a copy. `driver.js`
loads it with a seeded ``Math.random`` and a stubbed canvas, sets a world's case on the lines
the program marks for editing, and reports per step. Here those reports become the figures
`physswarm.metrics.summary` gives for our own runs: steps to the light and the mean shape index.

The program tests the light before the step's moves (at step g it sees the state after step
g - 1), so its goal step g is reported as ``steps_to_light = g - 1``, the step after which
a module is there, as our runs count it (`program_goal_step` keeps g).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from physswarm.metrics import compact_mean_distance
from physswarm.world import World

DRIVER = Path(__file__).with_name("driver.js")
#: The world keys the program has a line for; `physswarm program` refuses any other.
CASE_KEYS = ("R", "start", "q", "p", "l", "r", "light", "light_source", "wall", "wall_x",
             "wall_gap", "wall_gap_centre", "steps", "stop_at_light")
#: World keys the program has fixed at our defaults (its 100 x 100 lattice, its token rule).
FIXED_BY_PROGRAM = ("width", "height", "w", "X", "rounds")


class ProgramError(RuntimeError):
    """The program could not be run (no Node.js, a missing file, a failing driver)."""


def case_config(world: World, seed: int) -> dict:
    """The driver's configuration for one run of `world` with `seed`."""
    config = {key: world.params[key] for key in CASE_KEYS}
    config.update(seed=int(seed), opening_rows=list(world.opening_rows))
    return config


def run_program(program: Path, world: World, seed: int, node: str | None = None) -> dict:
    """One run of the program: its summary, in the same terms as `physswarm.metrics.summary`,
    plus the per-step active counts (``active``), the active modules' mean x from step 0
    (``centroid_x``) and the program's own goal step."""
    node = node or shutil.which("node")
    if node is None:
        raise ProgramError("Node.js ('node') is not on the PATH")
    if not Path(program).is_file():
        raise ProgramError(f"program file '{program}' does not exist")
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as fh:
        json.dump(case_config(world, seed), fh)
        config_path = fh.name
    try:
        done = subprocess.run([node, str(DRIVER), str(program), config_path],
                              capture_output=True, text=True)
    finally:
        Path(config_path).unlink(missing_ok=True)
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines()
        # the driver's own one-line message, else the JavaScript error, else the status
        ours = [line for line in lines if line.startswith("program driver:")]
        errors = [line for line in lines if "Error" in line]
        raise ProgramError((ours or errors or [f"driver exited with status {done.returncode}"])[0])
    return summarise(json.loads(done.stdout))


def summarise(report: dict) -> dict:
    """Steps to the light (goal step - 1) and the mean shape index over steps 1..that, the
    program's raw figure (mean distance from the centroid) normalised as ours is."""
    goal = report["goal_step"]
    steps_to_light = None if goal is None else goal - 1
    active, raw = np.asarray(report["active"]), report["shape_raw"]
    upto = len(active) if steps_to_light is None else max(steps_to_light, 1)
    index = [r / compact_mean_distance(int(n)) if n >= 2 and r is not None else 1.0
             for n, r in zip(active[:upto], raw[:upto])]
    return {"steps_to_light": steps_to_light, "program_goal_step": goal,
            "shape_index_mean": float(np.mean(index)) if index else None,
            "steps_run": int(active.size), "active_final": int(active[-1]),
            "dormant_final": int(report["dormant"][-1]), "active": active.tolist(),
            "centroid_x": report["centroid_x"]}
