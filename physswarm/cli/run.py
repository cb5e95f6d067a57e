"""``physswarm run``: one world on one substrate, with its video and snapshots if asked."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from physswarm.cli import recording as recordings
from physswarm.cli.common import (BAD_INPUT, CONTROLLER_HELP, DONE, SIGNALLED, VIOLATION, overrides,
                                  out_folder, whole)
from physswarm.core import registry
from physswarm.core.specfile import LARGEST_SEED
from physswarm.core.interrupt import exit_status, signal_number, signal_of, signals_deferred
from physswarm.runner.run import DEFAULT_SUBSTRATE, SUBSTRATES, run
from physswarm.scenario import world as worlds

#: Exit status of a run stopped by a violated invariant.
VIOLATION_STATUS = VIOLATION


def _substrate(name: str) -> str:
    """A substrate a single run can be made on: a bundled one's name, or a plug-in's
    (``module:NAME``, an entry point)."""
    if name in SUBSTRATES:
        return name
    try:
        if ":" in name and registry.substrate(name).build is not None:
            return name
    except registry.SubstrateError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    raise argparse.ArgumentTypeError(f"invalid choice: {name!r} (choose from "
                                     f"{', '.join(map(repr, SUBSTRATES))}, or module:NAME)")


def add_parser(subparsers) -> None:
    p_run = subparsers.add_parser("run", help="run a world and write summary.json and metrics.csv")
    p_run.add_argument("world", help="bundled world name (see 'physswarm worlds') or a .toml path")
    p_run.add_argument("--substrate", type=_substrate, default=DEFAULT_SUBSTRATE,
                       metavar="{" + ",".join(SUBSTRATES) + "}")
    p_run.add_argument("--controller", metavar="NAME", help=CONTROLLER_HELP)
    p_run.add_argument("--seed", type=whole("--seed", 0, LARGEST_SEED), default=0)
    p_run.add_argument("--steps", type=whole("--steps", 1),
                       help="control steps at most (world key 'steps')")
    p_run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override a world key, e.g. --set p=0 --set R=7")
    p_run.add_argument("--out", type=Path, help="output folder (default runs/WORLD-SUBSTRATE-sSEED)")
    p_run.add_argument("--no-stop-at-light", action="store_true",
                       help="run on after the light is reached")
    p_run.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    p_run.add_argument("--check", action="store_true",
                       help="check the invariants after every control step; stop at a violation")
    recordings.add_options(p_run)
    p_run.set_defaults(handler=cmd_run)


def cmd_run(args) -> int:
    from physswarm.core.files import claimed_folder

    world = worlds.load(args.world, overrides(args, with_steps=True))
    controller = "" if world.controller == registry.DEFAULT_CONTROLLER else f"{world.controller}-"
    out = args.out or Path("runs") / f"{world.name}-{controller}{args.substrate}-s{args.seed}"
    out_folder(out)
    stop = False if args.no_stop_at_light else None
    open_recording = recordings.opener(args, world, out)
    try:
        with claimed_folder(out):  # a second run given this folder refuses here, at once
            recording = None
            try:
                with signals_deferred():  # the video file is made and handed on as one step
                    recording = open_recording() if open_recording else None
                result = run(world, substrate=args.substrate, seed=args.seed,
                             stop_at_light=stop, out=out,
                             progress=None if not args.quiet else False,
                             observers=[recording] if recording else [], check=args.check)
            finally:
                if recording is not None:
                    recording.close()  # done by the run already, unless it never began
    except KeyboardInterrupt as exc:  # the run stops itself once its start is recorded
        print(f"physswarm: stopped by {signal.Signals(signal_of(exc)).name} before the run "
              f"began; nothing written", file=sys.stderr)
        return exit_status(exc)
    return _report(args, result, recording, out)


def _report(args, result, recording, out: Path) -> int:
    """Prints what the run did and returns its exit status."""
    summary = result.summary
    if not args.quiet:
        print(format_summary(summary, result.wall_time, out))
        if recording:
            print(recordings.report(recording))
    failures = recording.errors if recording else []
    for line in failures:
        print(f"physswarm: error: {line}", file=sys.stderr)
    if summary["violation"]:
        print(f"physswarm: error: {summary['violation']} (wrote {out}/summary.json and "
              f"{out}/metrics.csv up to step {summary['steps_run']})", file=sys.stderr)
        return VIOLATION_STATUS
    if summary["interrupted"]:
        return SIGNALLED + signal_number(summary["signal"])
    return BAD_INPUT if failures else DONE


def format_summary(s: dict, wall_time: float, out: Path) -> str:
    light = "not reached" if s["steps_to_light"] is None else f"reached at step {s['steps_to_light']}"
    controller = registry.controller_label(s["params"]["controller"])
    lines = [
        f"{s['world']} on {s['substrate']}, controller {controller}, seed {s['seed']}: "
        f"{s['steps_run']} steps "
        f"in {wall_time:.1f} s{' (interrupted)' if s['interrupted'] else ''}",
        f"  light {light}; modules {s['modules_initial']} -> {s['active_final']} active, "
        f"{s['dormant_final']} dormant"
        + (f", {s['failed_final']} failed" if s.get("failed_final") else "")
        + f"; {s['groups_final']} group(s)",
        f"  mean shape index {s['shape_index_mean']:.3f} (raw {s['shape_raw_mean']:.3f}); "
        f"{s['moves_per_step']:.1f} moves per step" if s["shape_index_mean"] is not None else "",
        f"  no move completed for the last {s['steps_since_move_final']} steps; "
        f"longest such stall {s['longest_stall']} steps",
        f"  wrote {out}/summary.json and {out}/metrics.csv",
    ]
    return "\n".join(line for line in lines if line)
