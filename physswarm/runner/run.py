"""The runner: world -> substrate -> controller loop, with metrics, progress and clean outputs.

`run` steps a substrate, records one metrics row per control step, hands every snapshot to the
observers (video, snapshots), and writes ``summary.json`` and ``metrics.csv``. Outputs are
written whole or not at all (temporary file, then rename); an interrupted run (SIGINT,
SIGTERM, SIGHUP; a second one cuts the control step under way short) still writes what it did,
with ``"interrupted": true`` in the summary, and so does a run stopped by a violated invariant
(``--check``).
"""

from __future__ import annotations

import csv
import io
import json
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from physswarm.core import invariants, metrics, registry
from physswarm.core.contract import CheckedController, ControllerError, Observer, Substrate
from physswarm.core.files import write_atomic
from physswarm.core.interrupt import Interrupted, signal_of, stop_signals_noted
from physswarm.scenario.world import World, WorldError, refused_keys

#: The substrates a single run can be made on, by name (for the command's choices).
SUBSTRATES = tuple(sorted(registry.simulated_substrates()))
DEFAULT_SUBSTRATE = registry.DEFAULT_SUBSTRATE


def make_substrate(name: str, world: World, rng: np.random.Generator) -> Substrate:
    """Build the named substrate for `world`, driving the world's controller (checked
    against the contract at every call unless it is a bundled one)."""
    backend = registry.substrate(name)
    if backend.build is None:
        raise registry.SubstrateError(f"substrate '{name}' runs only in a batch (physswarm sweep "
                                      f"--substrate {name}), not as a single run")
    if refused := refused_keys(world, name):
        raise WorldError(f"world key '{refused[0]}' = {world.params[refused[0]]!r} has no "
                         f"meaning on the {name} substrate (only another substrate reads it)")
    chosen = registry.controller_class(world.controller)
    controller = (chosen(world.params) if world.controller in registry.BUNDLED
                  else CheckedController.build(chosen, world.params, world.controller))
    return backend.build(world, controller, rng)


@dataclass
class RunResult:
    summary: dict
    rows: list[dict] = field(repr=False)
    wall_time: float = 0.0


def run(world: World, substrate: str = DEFAULT_SUBSTRATE, seed: int = 0, steps: int | None = None,
        stop_at_light: bool | None = None, out: Path | None = None,
        observers: list[Observer] = (), progress: bool | None = None,
        check: bool = False) -> RunResult:
    """Run `world` on `substrate` from `seed`; write outputs to `out` if given.

    With `check`, the invariants (`physswarm.core.invariants`) are checked after every control
    step; a violation ends the run there, recorded in the summary's ``violation``. A stop
    signal (`physswarm.core.interrupt`) ends it after the step under way (a second one, at
    once), with ``"interrupted": true``. Either way what was done is written; only a stop
    before the start was recorded propagates.
    """
    steps = world.steps if steps is None else steps
    stop_at_light = world.stop_at_light if stop_at_light is None else stop_at_light
    rng = np.random.default_rng(seed)
    if progress is None:
        progress = sys.stderr.isatty()
    started = time.perf_counter()
    rows: list[dict] = []
    ended = None  # what stopped the run early: a stop signal or an invariant violation
    bar = None
    unfinished = True
    # A stop signal is acted on between control steps: raised inside a step, from within
    # numba's or Pymunk's compiled code, it would come out as a SystemError. A second one
    # cuts the step under way short (a controller that never returns): it is not recorded.
    with stop_signals_noted() as stop:
        try:  # from here on, whatever happens, the observers are closed (videos finished)
            try:
                with stop.cut_short():
                    sub = make_substrate(substrate, world, rng)
                checker = registry.substrate(substrate).checker(sub) if check else None
                snap = _record(sub, 0, rows, observers, checker)
                bar = _progress_bar(steps, world, substrate, progress)
                for step in range(1, steps + 1):
                    if stop.signum is not None:
                        break
                    with stop.cut_short():
                        _step(sub, step, rng)
                    snap = _record(sub, step, rows, observers, checker)
                    _show(bar, step, rows[-1])
                    if stop_at_light and rows[-1]["light_reached"]:
                        break
            except (KeyboardInterrupt, invariants.Violation) as exc:
                if not rows:
                    raise  # stopped before the start was recorded: nothing to write
                ended = exc
            if ended is None and stop.signum is not None:
                ended = Interrupted(stop.signum)
            unfinished = False
        finally:
            if bar is not None:
                bar.close()
            for obs in observers:
                obs.close()
            if not unfinished:
                summary = _summary(world, substrate, seed, steps, stop_at_light, rows, snap, ended)
                result = RunResult(summary, rows, time.perf_counter() - started)
                if out is not None:
                    write_outputs(Path(out), summary, rows)
    return result


def _record(sub: Substrate, step: int, rows: list[dict], observers, checker):
    """After control step `step` (0: the start): check the invariants, append its metrics row,
    show its snapshot to the observers; the snapshot."""
    if checker is not None:
        checker.check(step)
    snap = sub.snapshot(step)
    rows.append(metrics.row(snap, sub.scene, rows[-1] if rows else None))
    for obs in observers:
        obs.on_step(snap, sub.scene)
    return snap


def _summary(world: World, substrate: str, seed: int, steps: int, stop_at_light: bool,
             rows: list[dict], snap, ended: BaseException | None) -> dict:
    """summary.json of a run that recorded `rows` and ended with `snap`; `ended` is what
    stopped it early (a stop signal, a violated invariant), None if nothing did."""
    interrupted = isinstance(ended, KeyboardInterrupt)
    return {
        "world": world.name,
        "substrate": substrate,
        "seed": seed,
        "params": {**registry.run_params(world.params, substrate), "steps": steps,
                   "stop_at_light": stop_at_light},
        "modules_initial": rows[0]["active"],
        **metrics.summary(rows),
        **metrics.final(snap),
        "interrupted": interrupted,
        "signal": signal.Signals(signal_of(ended)).name if interrupted else None,
        "violation": str(ended) if isinstance(ended, invariants.Violation) else None,
    }


def _show(bar, step: int, row: dict) -> None:
    """Advance the progress bar (if any) past `step`, with the counts every 50 steps."""
    if bar is not None:
        bar.update(1)
        if step % 50 == 0:
            bar.set_postfix(active=row["active"], groups=row["groups"])


def _step(sub: Substrate, step: int, rng: np.random.Generator) -> None:
    """Control step `step`; a controller that breaks the contract is named with the step."""
    try:
        sub.step(rng)
    except ControllerError as exc:
        raise ControllerError(f"{exc} (in control step {step})") from None


def _progress_bar(total: int, world: World, substrate: str, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, file=sys.stderr, dynamic_ncols=True, unit="step",
                desc=f"{world.name} ({substrate}, {registry.controller_label(world.controller)})")


def metrics_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(metrics.COLUMNS)
    for r in rows:
        writer.writerow([int(v) if isinstance(v, bool) else repr(v) if isinstance(v, float) else v
                         for v in (r[c] for c in metrics.COLUMNS)])
    return buf.getvalue()


#: What each field of summary.json holds, in the order a run writes them.
SUMMARY_HELP = {
    "world": "the world's name",
    "substrate": "the substrate it ran on",
    "seed": "the run's seed",
    "params": "every world key, resolved (with the steps and stop rule the run used, "
              "--steps and --no-stop-at-light included)",
    "modules_initial": "modules at the start, active and dormant",
    "steps_run": "control steps run",
    "active_final": "active modules at the end",
    "dormant_final": "dormant modules at the end",
    "failed_final": "modules failed for good by the end (imperfect hardware)",
    "groups_final": "groups of active modules at the end",
    "small_groups_final": f"groups of at most {metrics.SMALL_GROUP} active modules at the end",
    "large_groups_final": f"groups of more than {metrics.SMALL_GROUP} at the end",
    "steps_to_light": "the first step at which a module is on the light (null if not reached)",
    "shape_index_mean": "the shape index averaged over steps 1..T, T the step the light was "
                        "reached or the last",
    "shape_raw_mean": "the raw shape (mean distance from the centroid) averaged the same way",
    "moves_per_step": "moves completed per step",
    "moves_started_per_step": "moves begun per step",
    "steps_since_move_final": "control steps since a move was last completed, at the end: as long "
                              "as the time since it froze for a group that can no longer move",
    "longest_stall": "the longest run of control steps in which no move was completed anywhere",
    "potential_rho_final": "Spearman's rank correlation of the last step's potentials against the "
                           "distance from the group's centroid: negative when the potential rises "
                           "towards the centre (Fig. 5)",
    "neighbours_final": "active neighbours per active module at the end: a net (Fig. 10B) has "
                        "fewer than round spots",
    "largest_group_final": "the active modules of the largest group at the end",
    "largest_group_share_final": "the largest group at the end over the modules that have not "
                                 "failed, dormant ones counted as lost (0 when none is left); a "
                                 f"run holds when it is at least {metrics.HOLDS_SHARE:g}",
    "interrupted": "true when a stop signal ended the run early",
    "signal": "the stop signal's name, or null",
    "violation": "the invariant broken under --check, or null",
}


def summary_json(summary: dict) -> str:
    return json.dumps(summary, indent=2) + "\n"


def write_outputs(out: Path, summary: dict, rows: list[dict]) -> None:
    """Write DIR/summary.json and DIR/metrics.csv (each whole, or not at all)."""
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "metrics.csv", metrics_csv(rows))
    write_atomic(out / "summary.json", summary_json(summary))
