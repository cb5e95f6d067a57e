"""Run the author's published program (``cell_robot2024Project4Final.js``) headless on Node.js.

The program's text is not part of physswarm: the user gives the path of a copy. `driver.js`
loads it with a seeded ``Math.random`` and a stubbed canvas, sets a world's case on the lines
the program marks for editing, and reports per step. Here those reports become the figures
`physswarm.core.metrics.summary` gives for our own runs: steps to the light and the mean shape index.

The program tests the light before the step's moves (at step g it sees the state after step
g - 1), so its goal step g is reported as ``steps_to_light = g - 1``, the step after which
a module is there, as our runs count it (`program_goal_step` keeps g).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from physswarm.scenario import world as worlds
from physswarm.core import registry
from physswarm.core.metrics import compact_mean_distance
from physswarm.scenario.world import World

DRIVER = Path(__file__).with_name("driver.js")
#: The world keys the program has a line for; `physswarm program` refuses any other.
CASE_KEYS = ("R", "start", "q", "p", "l", "r", "light", "light_source", "wall", "wall_x",
             "wall_gap", "wall_gap_centre", "steps", "stop_at_light")
#: World keys the program has fixed at our defaults (its 100 x 100 lattice, its token rule).
FIXED_BY_PROGRAM = ("width", "height", "w", "X", "rounds")


class ProgramError(RuntimeError):
    """The program could not be run (no Node.js, a missing file, a failing driver)."""


class ProgramStopped(ProgramError):
    """The driver was stopped by a signal (the batch is being interrupted)."""

    def __init__(self, signum: int):
        super().__init__(f"the driver was stopped by {signal.Signals(signum).name}")
        self.signum = signum


def refusal(world: World, overrides=()) -> str | None:
    """Why the program cannot run `world` with `overrides` (None if it can): a key it has no
    line for, or one it has fixed at our default set to something else."""
    foreign = [k for k, _ in map(worlds.parse_override, overrides) if k not in CASE_KEYS]
    if foreign:
        return f"--set {foreign[0]}: the program has no such setting (it has {', '.join(CASE_KEYS)})"
    defaults = worlds.schema(world.controller)
    fixed = [k for k in FIXED_BY_PROGRAM if world.params[k] != defaults[k].default]
    if fixed:
        return (f"world key '{fixed[0]}' = {world.params[fixed[0]]!r}: the program has it "
                f"fixed at its default")
    return None


def check_runnable(program: Path, plans) -> None:
    """Refuse, before anything runs, a batch of (world, overrides) the program cannot run: no
    Node.js, no program file, or a world it has no lines for (a `WorldError` naming why)."""
    if shutil.which("node") is None:
        raise worlds.WorldError("the program substrate needs Node.js ('node') on the PATH "
                                "(apt-get install nodejs)")
    if (why := _not_a_program(program)) is not None:
        raise worlds.WorldError(why)
    for world, overrides in plans:
        if (why := refusal(world, overrides)) is not None:
            raise worlds.WorldError(why)


def _not_a_program(program: Path) -> str | None:
    """Why `program` is not a file to run (None: it is)."""
    if Path(program).is_dir():
        return f"program file '{program}' is a folder: give the program's .js file"
    if not Path(program).is_file():
        return f"program file '{program}' does not exist"
    return None


def case_config(world: World, seed: int) -> dict:
    """The driver's configuration for one run of `world` with `seed`."""
    config = {key: world.params[key] for key in CASE_KEYS}
    config.update(seed=int(seed), opening_rows=list(world.opening_rows))
    return config


def run_program(program: Path, world: World, seed: int, node: str | None = None) -> dict:
    """One run of the program: its summary, in the same terms as `physswarm.core.metrics.summary`,
    plus the per-step active counts (``active``), the active modules' mean x from step 0
    (``centroid_x``) and the program's own goal step."""
    node = node or shutil.which("node")
    if node is None:
        raise ProgramError("Node.js ('node') is not on the PATH")
    if (why := _not_a_program(program)) is not None:
        raise ProgramError(why)
    with tempfile.TemporaryDirectory(prefix="physswarm-program-") as folder:
        config_path, report_path = Path(folder) / "config.json", Path(folder) / "report.json"
        # the driver stops when this process ends (a killed batch's worker)
        config_path.write_text(json.dumps({**case_config(world, seed), "parent": os.getpid()}))
        # the report comes in a file: the program may write to standard output itself
        done = subprocess.run([node, str(DRIVER), str(program), str(config_path),
                               str(report_path)], capture_output=True, text=True)
        if done.returncode < 0:
            raise ProgramStopped(-done.returncode)
        if done.returncode != 0:
            # the driver's one line (a program's error too), else Node's own last line
            lines = done.stderr.strip().splitlines()
            ours = [line for line in lines if line.startswith("program driver:")]
            raise ProgramError((ours or [f"driver exited with status {done.returncode}"
                                         + (f": {lines[-1]}" if lines else "")])[0])
        try:
            report = json.loads(report_path.read_text())
        except (OSError, ValueError):  # the program ended the driver early (process.exit)
            raise ProgramError(f"program '{program}' ended before the driver wrote its report "
                               f"(does it call process.exit?)") from None
    return summarise(report)


def execute(key) -> tuple[str, str, bool, float, None]:
    """One run of the program for a run key of the "program" substrate, as the executor's
    runs are returned: (summary.json text, metrics.csv text, interrupted, seconds, no media).
    Its metrics.csv has the program's own figures, per step from 1: active, dormant,
    shape_index, shape_raw, light_reached and centroid_x."""
    world = key.to_world()
    started = time.perf_counter()
    try:
        report = run_program(Path(key.program), world, key.seed)
    except ProgramStopped as exc:
        stopped = {"world": key.world, "substrate": key.substrate, "seed": key.seed,
                   "interrupted": True, "signal": signal.Signals(exc.signum).name}
        return json.dumps(stopped, indent=2) + "\n", "", True, time.perf_counter() - started, None
    seconds = time.perf_counter() - started
    rows = []
    for step, (active, dormant, raw, x) in enumerate(
            zip(report["active"], report["dormant"], report["shape_raw"],
                report["centroid_x"][1:]), start=1):
        rows.append({"step": step, "active": active, "dormant": dormant,
                     "shape_index": _index(active, raw), "shape_raw": raw,
                     "light_reached": int(report["steps_to_light"] is not None
                                          and step >= report["steps_to_light"]),
                     "centroid_x": x})
    summary = {"world": key.world, "substrate": key.substrate, "seed": key.seed,
               "params": registry.run_params(world.params, key.substrate),
               "modules_initial": report["active_initial"],
               **{k: report[k] for k in ("steps_run", "active_final", "dormant_final",
                                          "steps_to_light", "program_goal_step",
                                          "shape_index_mean")},
               "interrupted": False, "signal": None}
    return (json.dumps(summary, indent=2) + "\n", _csv(rows), False, seconds, None)


def _csv(rows: list[dict]) -> str:
    columns = ("step", "active", "dormant", "shape_index", "shape_raw", "light_reached",
               "centroid_x")
    lines = [",".join(columns)]
    for row in rows:
        lines.append(",".join(repr(float("nan") if row[c] is None else row[c]) for c in columns))
    return "\n".join(lines) + "\n"


def _index(active: int, raw: float | None) -> float:
    """The shape index of one step, from the program's raw figure, normalised as ours."""
    return raw / compact_mean_distance(int(active)) if active >= 2 and raw is not None else 1.0


def summarise(report: dict) -> dict:
    """Steps to the light (goal step - 1) and the mean shape index over steps 1..that, the
    program's raw figure (mean distance from the centroid) normalised as ours is."""
    goal = report["goal_step"]
    steps_to_light = None if goal is None else goal - 1
    active, raw = np.asarray(report["active"]), report["shape_raw"]
    upto = len(active) if steps_to_light is None else max(steps_to_light, 1)
    index = [_index(n, r) for n, r in zip(active[:upto], raw[:upto])]
    return {"steps_to_light": steps_to_light, "program_goal_step": goal,
            "shape_index_mean": float(np.mean(index)) if index else None,
            "steps_run": int(active.size), "active_initial": int(report["active_initial"]),
            "active_final": int(active[-1]), "dormant_final": int(report["dormant"][-1]),
            "active": active.tolist(), "dormant": list(report["dormant"]),
            "shape_raw": list(raw), "centroid_x": report["centroid_x"]}
