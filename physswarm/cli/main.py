"""The ``physswarm`` command: run worlds, list them.

    physswarm run WORLD [--substrate lattice|physics] [--controller NAME] [--seed N]
                        [--steps N] [--set KEY=VALUE ...] [--out DIR] [--no-stop-at-light]
                        [--check]
                        [--video [PATH]] [--video-every K] [--fps F] [--size WxH]
                        [--codec auto|h264|mp4v] [--snapshots S1,S2,...] [--bonds]
                        [--view X0,Y0,X1,Y1|follow]
    physswarm plot RUN_DIR [RUN_DIR ...] [--out PNG] [--size WxH] [--label TEXT ...]
    physswarm panel PNG_OR_RUN_DIR [...] [--step N] [--cols C] [--label TEXT ...] [--title T]
                        [--out PNG]
    physswarm sweep WORLD --grid KEY=V1,V2,... [--seeds 0-4] [--substrate lattice,physics]
                        [--controller NAME] [--steps N] [--set KEY=VALUE ...] --out FILE.csv
                        [--program PROGRAM.js (with --substrate program)]
    physswarm regress record [--controller NAME] [--suite quick|full|FILE] [--seeds N]
                        [--substrate lattice,physics] --out BASELINE.json
    physswarm regress check --baseline BASELINE.json [--controller NAME] [--same-seeds]
                        [--substrate lattice,physics]
    physswarm robustness --imperfection KEY[,KEY] [--levels V1,V2,...] [--world W1,W2,...]
                        [--substrate lattice,physics] [--seeds 0-4] [--steps N[,WORLD=N]]
                        [--set KEY=VALUE ...] --out DIR
    physswarm worlds [--keys [--controller NAME]]
    physswarm program PROGRAM.js WORLD [--seeds 1-5] [--grid KEY=V1,...] [--set KEY=VALUE ...]
                        --out FILE.csv
    physswarm twin [PROGRAM.js] [--ablation] [--rows FILE] [--seeds 0-9] --out DIR

Bad input exits with status 2 and one line naming the offending key or value, before anything
is written; so does a file that cannot be read or written, naming its path. A run stopped by a
violated invariant (--check) exits with status 3, a regress check that finds a regression
(or, with --same-seeds, a difference) with status 1, one stopped by SIGINT, SIGTERM or SIGHUP
with 128 + the signal's number; both write what they did.
"""

from __future__ import annotations

import argparse
import errno
import os
import signal
import sys
from pathlib import Path

from physswarm.core import registry
from physswarm.core.bundled import bundled
from physswarm.scenario import world as worlds
from physswarm.core.interrupt import (exit_status, signal_number, signal_of, signals_deferred,
                                 stop_on_signals)
from physswarm.runner.run import DEFAULT_SUBSTRATE, SUBSTRATES, run

#: The published program's file, as `program` and `twin` take it.
PROGRAM_ARGUMENT = dict(type=Path, metavar="PROGRAM.js",
                        help="a copy of cell_robot2024Project4Final.js (not shipped here)")
#: Exit status of a run stopped by a violated invariant.
VIOLATION_STATUS = 3

CONTROLLER_HELP = (f"the module program: {', '.join(registry.BUNDLED)}, module:Class, or a name "
                   f"registered under the entry-point group '{registry.ENTRY_POINT_GROUP}' "
                   f"(world key 'controller', default {registry.DEFAULT_CONTROLLER})")


class UsageError(Exception):
    """Bad command-line input: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors in one line, like every other bad input here."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _whole(option: str, minimum: int):
    """An argparse type: a whole number >= minimum, else a one-line UsageError naming it."""
    return lambda text: _option_int(text, option, minimum)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="physswarm", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p_run = sub.add_parser("run", help="run a world and write summary.json and metrics.csv")
    p_run.add_argument("world", help="bundled world name (see 'physswarm worlds') or a .toml path")
    p_run.add_argument("--substrate", choices=SUBSTRATES, default=DEFAULT_SUBSTRATE)
    p_run.add_argument("--controller", metavar="NAME", help=CONTROLLER_HELP)
    p_run.add_argument("--seed", type=_whole("--seed", 0), default=0)
    p_run.add_argument("--steps", type=_whole("--steps", 1),
                       help="control steps at most (world key 'steps')")
    p_run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override a world key, e.g. --set p=0 --set R=7")
    p_run.add_argument("--out", type=Path, help="output folder (default runs/WORLD-SUBSTRATE-sSEED)")
    p_run.add_argument("--no-stop-at-light", action="store_true",
                       help="run on after the light is reached")
    p_run.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    p_run.add_argument("--check", action="store_true",
                       help="check the invariants after every control step; stop at a violation")
    _add_recording_options(p_run)
    _add_media_commands(sub)

    p_sweep = sub.add_parser("sweep", help="run a world over a grid of key values and seeds")
    p_sweep.add_argument("world")
    p_sweep.add_argument("--grid", action="append", required=True, metavar="KEY=V1,V2,...",
                         help="values of one world key to try (repeat for a product grid)")
    p_sweep.add_argument("--seeds", default="0-4", help="seed range 0-4 or list 1,5,9 (default 0-4)")
    p_sweep.add_argument("--substrate", default=DEFAULT_SUBSTRATE, metavar="NAME[,NAME]",
                         help="substrate(s) to run, e.g. lattice,physics to compare them")
    p_sweep.add_argument("--controller", metavar="NAME", help=CONTROLLER_HELP)
    p_sweep.add_argument("--steps", type=_whole("--steps", 1))
    p_sweep.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p_sweep.add_argument("--out", type=Path, required=True, help="CSV file, one row per run")
    p_sweep.add_argument("--program", type=Path, metavar="PROGRAM.js",
                         help="with --substrate program: a copy of the published program")
    _add_executor_options(p_sweep)

    p_robust = sub.add_parser("robustness", help="sweep one hardware imperfection over levels "
                                                 "on both substrates: CSV and PNG per key")
    p_robust.add_argument("--imperfection", required=True, metavar="KEY[,KEY]",
                          help="hardware key(s) to sweep, one at a time (see 'worlds --keys')")
    p_robust.add_argument("--levels", metavar="V1,V2,...",
                          help="levels to try (default: a five-level ladder per key; only with "
                               "one --imperfection)")
    p_robust.add_argument("--world", default="light,wall_gap5,growth", metavar="W1,W2,...",
                          help="worlds (default light,wall_gap5,growth)")
    p_robust.add_argument("--substrate", default="lattice,physics", metavar="NAME[,NAME]")
    p_robust.add_argument("--seeds", default="0-4", help="seed range or list (default 0-4)")
    p_robust.add_argument("--steps", metavar="N[,WORLD=N]",
                          help="caps on the runs' steps, N for every world not named (default "
                               "4000, growth=400; a world's own steps if fewer)")
    p_robust.add_argument("--set", dest="overrides", action="append", default=[],
                          metavar="KEY=VALUE")
    p_robust.add_argument("--out", type=Path, required=True, help="folder for the CSV and PNG")
    _add_executor_options(p_robust)

    p_validate = sub.add_parser("validate", help="run the paper's claims on both substrates and "
                                                 "write a report")
    p_validate.add_argument("--quick", action="store_true",
                            help="only the cheaper claims (quick = true), with fewer seeds")
    p_validate.add_argument("--seeds", type=_whole("--seeds", 1),
                            help="seeds per sample for every claim (default: each claim's own)")
    p_validate.add_argument("--substrate", default="lattice,physics", metavar="NAME[,NAME]",
                            help="substrate(s) (default lattice,physics)")
    p_validate.add_argument("--claims", type=Path, metavar="FILE",
                            help="claims file, or a bundled one: paper (the default, "
                                 "worlds/claims/paper.toml) or program (its behaviours one by "
                                 "one, lattice only)")
    p_validate.add_argument("--no-videos", action="store_true",
                            help="no videos or panels in the report (the runs only)")
    p_validate.add_argument("--out", type=Path, required=True, help="report folder")
    _add_executor_options(p_validate)

    p_report = sub.add_parser("report", help="rebuild the validation report from a store")
    p_report.add_argument("store", type=Path, metavar="STORE")
    p_report.add_argument("--out", type=Path, required=True, help="report folder")

    p_regress = sub.add_parser("regress", help="record a controller's behaviour on a suite of "
                                               "scenarios, or check it against a baseline")
    actions = p_regress.add_subparsers(dest="action", required=True)
    p_record = actions.add_parser("record", help="run the suite and write a baseline")
    p_record.add_argument("--controller", metavar="NAME", default=registry.DEFAULT_CONTROLLER,
                          help=CONTROLLER_HELP)
    p_record.add_argument("--suite", default="quick", metavar="quick|full|FILE",
                          help="a bundled suite (worlds/regress/*.toml) or a suite file "
                               "(default quick)")
    p_record.add_argument("--seeds", type=_whole("--seeds", 2),
                          help="seeds per scenario and substrate (default: the suite's)")
    p_record.add_argument("--substrate", metavar="NAME[,NAME]",
                          help="substrate(s) to record (default: each scenario's)")
    p_record.add_argument("--out", type=Path, required=True, help="baseline JSON file")
    _add_executor_options(p_record)
    p_check = actions.add_parser("check", help="run the baseline's suite again and compare")
    p_check.add_argument("--baseline", type=Path, required=True, metavar="FILE")
    p_check.add_argument("--controller", metavar="NAME",
                         help="the controller to check (default: the baseline's)")
    p_check.add_argument("--same-seeds", action="store_true",
                         help="rerun the baseline's own seeds and demand identical runs")
    p_check.add_argument("--substrate", metavar="NAME[,NAME]",
                         help="substrate(s) to check (default: the baseline's)")
    _add_executor_options(p_check)

    p_program = sub.add_parser("program", help="run the author's published program headless "
                                               "(Node.js) on a world's case, over seeds")
    p_program.add_argument("program", **PROGRAM_ARGUMENT)
    p_program.add_argument("world")
    p_program.add_argument("--seeds", default="1-5", help="seed range or list (default 1-5)")
    p_program.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...",
                           help="sweep a world key the program has over values")
    p_program.add_argument("--set", dest="overrides", action="append", default=[],
                           metavar="KEY=VALUE", help="override a world key the program has")
    p_program.add_argument("--out", type=Path, required=True, help="CSV file, one row per run")
    _add_executor_options(p_program)

    p_twin = sub.add_parser("twin", help="compare the published program with the lattice "
                                         "running its behaviours (compat = \"program\")")
    p_twin.add_argument("program", nargs="?", **PROGRAM_ARGUMENT)
    p_twin.add_argument("--ablation", action="store_true",
                        help="run the ablation of the program's behaviours on the lattice")
    p_twin.add_argument("--rows", type=Path, metavar="FILE",
                        help="rows file (default: worlds/twin/rows.toml)")
    p_twin.add_argument("--seeds", help="seed range or list (default: 0 to the rows file's "
                                        "seeds - 1, as the claim battery's)")
    p_twin.add_argument("--out", type=Path, required=True,
                        help="folder for twin.csv and twin.md")
    _add_executor_options(p_twin)

    p_worlds = sub.add_parser("worlds", help="list the bundled worlds")
    p_worlds.add_argument("--keys", action="store_true", help="list every world key instead")
    p_worlds.add_argument("--controller", metavar="NAME", default=registry.DEFAULT_CONTROLLER,
                          help="with --keys: the controller whose keys to list")
    return parser


def _overrides(args, with_steps: bool = False) -> list[str]:
    """--set overrides, with --controller as the world key it stands for (and --steps, if
    asked, so that it is checked and recorded like every key)."""
    chosen = [] if args.controller is None else [f"controller={worlds.toml_value(args.controller)}"]
    steps = [f"steps={args.steps}"] if with_steps and args.steps is not None else []
    return [*args.overrides, *chosen, *steps]


def cmd_run(args) -> int:
    from physswarm.core.files import claimed_folder

    world = worlds.load(args.world, _overrides(args, with_steps=True))
    controller = "" if world.controller == registry.DEFAULT_CONTROLLER else f"{world.controller}-"
    out = args.out or Path("runs") / f"{world.name}-{controller}{args.substrate}-s{args.seed}"
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out '{out}' exists and is not a folder")
    stop = False if args.no_stop_at_light else None
    open_recording = _recording(args, world, out)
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
    summary = result.summary
    if not args.quiet:
        print(format_summary(summary, result.wall_time, out))
        if recording:
            print(_recording_report(recording))
    failures = recording.errors if recording else []
    for line in failures:
        print(f"physswarm: error: {line}", file=sys.stderr)
    if summary["violation"]:
        print(f"physswarm: error: {summary['violation']} (wrote {out}/summary.json and "
              f"{out}/metrics.csv up to step {summary['steps_run']})", file=sys.stderr)
        return VIOLATION_STATUS
    if summary["interrupted"]:
        return 128 + signal_number(summary["signal"])
    return 2 if failures else 0


def format_summary(s: dict, wall_time: float, out: Path) -> str:
    light = "not reached" if s["steps_to_light"] is None else f"reached at step {s['steps_to_light']}"
    lines = [
        f"{s['world']} on {s['substrate']}, seed {s['seed']}: {s['steps_run']} steps "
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


def cmd_validate(args) -> int:
    from physswarm.batch import sweep as batch
    from physswarm.analysis import claims, validate

    text, path = claims.read(args.claims)
    substrates = tuple(batch.parse_substrates(args.substrate))
    battery = validate.Battery(text, path, substrates, args.quick, args.seeds)
    battery.check()  # a malformed claims file is an error before anything runs
    store, executor = _executor(args)
    _report_folder(args.out)
    media = None
    if not args.no_videos:
        from physswarm.media.report import media_for

        media = media_for(battery)
    validate.run_battery(battery, store, executor, media=media)
    return _write_report(store, args.out)


def cmd_report(args) -> int:
    from physswarm.batch.store import Store

    if not (args.store / "runs").is_dir():
        raise UsageError(f"'{args.store}' is not a run store (no runs/ folder)")
    _report_folder(args.out)
    return _write_report(Store(args.store), args.out)


def _report_folder(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out '{out}' exists and is not a folder")


def _write_report(store, out: Path) -> int:
    from physswarm.media import report
    from physswarm.analysis import validate

    battery, record = validate.recorded_battery(store)
    results = validate.evaluate(battery, store)
    validate.write_tables(results, out)
    page = report.build(results, battery, record, store, out)
    width = max(len(r["id"]) for r in results)
    for r in results:
        verdicts = "  ".join(f"{s}: {e['verdict']['verdict']:12s}"
                             for s, e in r["substrates"].items())
        print(f"{r['id']:{width}s}  {verdicts}")
    print(f"wrote {page}, {out / 'claims.csv'} and {out / 'claims.json'}")
    return 0


def _add_executor_options(parser: argparse.ArgumentParser) -> None:
    from physswarm.batch.store import DEFAULT_STORE

    parser.add_argument("--store", type=Path, default=DEFAULT_STORE,
                        help=f"run store: finished runs are kept and never run again "
                             f"(default {DEFAULT_STORE})")
    parser.add_argument("--workers", type=_whole("--workers", 1),
                        help="local worker processes (default: one per core; 1: this process)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on a Dask distributed scheduler, e.g. tcp://host:8786 "
                             "(pip install \"physswarm[cluster]\")")


def _executor(args):
    from physswarm.batch.executor import Executor
    from physswarm.batch.store import Store

    if args.scheduler and args.workers:
        raise UsageError("--workers and --scheduler: choose one (the cluster has its own workers)")
    return Store(args.store), Executor(workers=args.workers, scheduler=args.scheduler)


def cmd_sweep(args) -> int:
    from physswarm.batch import sweep as batch

    grid = batch.parse_grid(args.grid)
    seeds = batch.parse_seeds(args.seeds)
    substrates = batch.parse_substrates(args.substrate, batch.SWEEP_SUBSTRATES)
    if args.out.is_dir():
        raise UsageError(f"--out '{args.out}' is a folder: give a CSV file")
    store, executor = _executor(args)
    rows = batch.sweep(args.world, grid, seeds, args.out, substrates=substrates, steps=args.steps,
                       overrides=_overrides(args), store=store, executor=executor,
                       program=args.program)
    print(batch.table(rows, list(grid)))
    print(f"wrote {args.out} (runs in the store '{args.store}')")
    return 0


def cmd_regress(args) -> int:
    from physswarm.batch import sweep as batch
    from physswarm.analysis import regress
    from physswarm.analysis import suite as suites

    substrates = None if args.substrate is None else batch.parse_substrates(args.substrate)
    store, executor = _executor(args)
    if args.action == "record":
        if args.out.is_dir() or not args.out.parent.is_dir():
            raise UsageError(f"--out '{args.out}' must be a file in an existing folder")
        suite = suites.load(args.suite)  # a malformed suite fails before anything runs
        baseline = regress.record(args.suite, args.out, controller=args.controller,
                                  seeds=args.seeds, substrates=substrates, store=store,
                                  executor=executor)
        runs = sum(len(sc["runs"]) for sc in baseline["scenarios"]) * len(baseline["seeds"])
        print(f"wrote {args.out}: suite '{suite.name}', controller '{args.controller}', "
              f"{runs} runs (seeds {baseline['seeds'][0]}-{baseline['seeds'][-1]}; checks run "
              f"{baseline['check_seeds'][0]}-{baseline['check_seeds'][-1]})")
        return 0
    result = regress.check(regress.read_baseline(args.baseline), controller=args.controller,
                           same_seeds=args.same_seeds, substrates=substrates, store=store,
                           executor=executor)
    print(result.report())
    return 0 if result.passed else 1


def cmd_robustness(args) -> int:
    from physswarm.batch import sweep as batch
    from physswarm.analysis import robustness

    imperfections = robustness.parse_imperfections(args.imperfection)
    if args.levels is not None and len(imperfections) > 1:
        raise UsageError("--levels needs a single --imperfection")
    levels = {key: robustness.parse_levels(key, args.levels) for key in imperfections}
    world_names = [name.strip() for name in args.world.split(",")]
    substrates = batch.parse_substrates(args.substrate)
    seeds = batch.parse_seeds(args.seeds)
    caps = robustness.parse_caps(args.steps, world_names)
    _report_folder(args.out)
    for key in imperfections:  # every plan is checked before anything runs
        robustness.plan(key, levels[key], world_names, substrates, seeds, caps, args.overrides)
    store, executor = _executor(args)
    for key in imperfections:
        rows = robustness.curves(key, levels[key], world_names, substrates, seeds, args.out,
                                 caps, args.overrides, store, executor)
        print(robustness.table(rows))
        print(robustness.breaks_table(robustness.breaks(rows)))
        print(f"wrote {args.out}/robustness-{key}.csv, -breaks.csv and .png (runs in the "
              f"store '{args.store}')")

def cmd_program(args) -> int:
    from physswarm.batch import sweep as batch

    grid = batch.parse_grid(args.grid) if args.grid else {}
    seeds = batch.parse_seeds(args.seeds)
    if args.out.is_dir():
        raise UsageError(f"--out '{args.out}' is a folder: give a CSV file")
    store, executor = _executor(args)
    rows = batch.sweep(args.world, grid, seeds, args.out, substrates=("program",),
                       overrides=args.overrides, store=store, executor=executor,
                       program=args.program)
    print(batch.table(rows, list(grid)))
    print(f"wrote {args.out} (runs in the store '{args.store}')")
    return 0


def cmd_twin(args) -> int:
    from physswarm.batch import sweep as batch
    from physswarm.analysis import twin as compare

    if args.program is None and not args.ablation:
        raise UsageError("give the program file to compare with, --ablation, or both")
    rows = compare.load(args.rows)
    seeds = batch.parse_seeds(args.seeds) if args.seeds else list(range(rows.seeds))
    _report_folder(args.out)
    store, executor = _executor(args)
    if args.program is not None:
        results = compare.compare(rows, args.program, seeds, args.out, store, executor)
        print(compare.table(results, rows))
        print(f"wrote {args.out / 'twin.csv'} and {args.out / 'twin.md'}")
    if args.ablation:
        print(compare.ablation_table(compare.ablate(rows, seeds, args.out, store, executor)))
        print(f"wrote {args.out / 'ablation.csv'} and {args.out / 'ablation.md'}")
    print(f"(runs in the store '{args.store}')")
    return 0


def cmd_worlds(args) -> int:
    if args.keys:
        for key, spec in worlds.schema(args.controller).items():
            print(f"{key:20s} default {spec.default!r:12s} {spec.allowed}: {spec.help}")
        return 0
    for name, path in sorted(bundled("worlds").items()):
        print(f"{name:12s} {worlds.describe(path)}")
    return 0


# --- video, snapshots, plots, panels ---------------------------------------------------------
# Option values are parsed here rather than by argparse types, so that a bad one is reported
# in one line (UsageError) like every other bad input.


def _add_recording_options(p_run: argparse.ArgumentParser) -> None:
    from physswarm.media.recording import DEFAULT_EVERY, DEFAULT_FPS
    from physswarm.media.render import DEFAULT_SIZE, FOLLOW, FOLLOW_MIN_PX_PER_DIAMETER

    p_run.add_argument("--video", nargs="?", const="", metavar="PATH",
                       help="write an MP4 video; a bare file name goes into videos/, a path with a "
                            "folder is taken as is (default videos/<output folder name>.mp4)")
    p_run.add_argument("--video-every", metavar="K",
                       help=f"a video frame every K steps (default {DEFAULT_EVERY})")
    p_run.add_argument("--fps", metavar="F", help=f"video frames per second (default {DEFAULT_FPS:g})")
    p_run.add_argument("--size", metavar="WxH",
                       help=f"frame size in pixels, even (default {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})")
    p_run.add_argument("--codec", metavar="auto|h264|mp4v",
                       help="h264 (needs imageio-ffmpeg), mp4v (OpenCV), or auto (default)")
    p_run.add_argument("--snapshots", metavar="S1,S2,...",
                       help="write PNG frames of these steps into the output folder")
    p_run.add_argument("--bonds", action="store_true", help="draw the bonds between modules")
    p_run.add_argument("--view", metavar=f"X0,Y0,X1,Y1|{FOLLOW}",
                       help="show only this part of the world, in module diameters from the "
                            f"centre of cell (1, 1), y up, or '{FOLLOW}': a window that follows "
                            "the group (and the light when both fit), at least "
                            f"{FOLLOW_MIN_PX_PER_DIAMETER} pixels per module (default: all of it)")


def _add_media_commands(sub) -> None:
    from physswarm.media.plots import DEFAULT_PLOT_SIZE

    p_plot = sub.add_parser("plot", help="plot shape index, module counts and groups of runs to PNG")
    p_plot.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR")
    p_plot.add_argument("--out", type=Path, help="PNG file (default RUN_DIR/metrics.png for one "
                                                 "run, plots/metrics.png for several)")
    p_plot.add_argument("--size", metavar="WxH",
                        help=f"in pixels (default {DEFAULT_PLOT_SIZE[0]}x{DEFAULT_PLOT_SIZE[1]})")
    p_plot.add_argument("--label", action="append", help="legend label of each run, in order "
                                                         "(default: the world keys that differ)")

    p_panel = sub.add_parser("panel", help="compose snapshot PNGs of several runs into one grid")
    p_panel.add_argument("inputs", nargs="+", type=Path, metavar="PNG_OR_RUN_DIR")
    p_panel.add_argument("--step", metavar="N", help="snapshot step to take from run folders")
    p_panel.add_argument("--cols", metavar="C", help="columns (default: up to 4)")
    p_panel.add_argument("--label", action="append", help="label of each image, in order "
                                                          "(default: the world keys that differ)")
    p_panel.add_argument("--title", default="", help="title over the grid")
    p_panel.add_argument("--out", type=Path, default=Path("plots/panel.png"),
                         help="PNG file (default plots/panel.png)")


def _option_int(text: str, option: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise UsageError(f"{option} '{text}' is not a whole number") from None
    if value < minimum:
        raise UsageError(f"{option} '{text}' must be >= {minimum}")
    return value


def _option_size(text: str, option: str, even: bool) -> tuple[int, int]:
    width, sep, height = text.lower().partition("x")
    if not (sep and width.isdigit() and height.isdigit()):
        raise UsageError(f"{option} '{text}' is not WIDTHxHEIGHT, e.g. 960x704")
    size = int(width), int(height)
    if not all(32 <= v <= 8192 for v in size) or (even and any(v % 2 for v in size)):
        raise UsageError(f"{option} '{text}' must be {'even ' if even else ''}numbers 32..8192")
    return size


def _option_png(path: Path, option: str) -> Path:
    if path.suffix.lower() != ".png":
        raise UsageError(f"{option} '{path}' must be a .png file")
    return path


def _option_view(text: str) -> tuple[float, float, float, float] | str:
    from physswarm.media.render import FOLLOW

    if text == FOLLOW:
        return FOLLOW
    try:
        view = tuple(float(v) for v in text.split(","))
    except ValueError:
        view = ()
    if len(view) != 4 or not (view[0] < view[2] and view[1] < view[3]):
        raise UsageError(f"--view '{text}' is not X0,Y0,X1,Y1 with X0 < X1 and Y0 < Y1, "
                         f"nor '{FOLLOW}'")
    return view


def _video_path(text: str, out: Path) -> Path:
    """--video's file: bare names go into videos/, ".mp4" is added when there is no suffix."""
    if text == "":
        return Path("videos") / f"{out.name}.mp4"
    path = Path(text)
    if path.suffix == "":
        path = path.with_suffix(".mp4")
    if path.suffix.lower() != ".mp4":
        raise UsageError(f"--video '{text}' must be an .mp4 file")
    return path if "/" in text or path.is_absolute() else Path("videos") / path


def _recording(args, world, out: Path):
    """A function that opens the Recording asked for by --video / --snapshots (None if
    neither); every option is checked, and the codec found, here, before anything is made."""
    from physswarm.media.recording import DEFAULT_EVERY, DEFAULT_FPS, Recording
    from physswarm.media.render import DEFAULT_SIZE, Renderer
    from physswarm.media.video import CodecError, VideoWriter, resolve_codec

    steps = []
    for item in (args.snapshots.split(",") if args.snapshots is not None else []):
        steps.append(_option_int(item.strip(), "--snapshots step", 0))
    if args.video is None:
        for option, value in (("--video-every", args.video_every), ("--fps", args.fps),
                              ("--codec", args.codec)):
            if value is not None:
                raise UsageError(f"{option} '{value}' needs --video")
        if not steps:
            if args.size is not None or args.bonds or args.view is not None:
                raise UsageError("--size, --bonds and --view need --video or --snapshots")
            return None
    size = DEFAULT_SIZE if args.size is None else _option_size(args.size, "--size", even=True)
    every = (DEFAULT_EVERY if args.video_every is None
             else _option_int(args.video_every, "--video-every", 1))
    fps = DEFAULT_FPS
    if args.fps is not None:
        try:
            fps = float(args.fps)
        except ValueError:
            raise UsageError(f"--fps '{args.fps}' is not a number") from None
        if not 1 <= fps <= 240:
            raise UsageError(f"--fps '{args.fps}' must be 1..240")
    view = None if args.view is None else _option_view(args.view)
    limit = world.steps
    if any(s > limit for s in steps):
        raise UsageError(f"--snapshots step {max(steps)} is beyond the run's {limit} steps")
    path = codec = None
    if args.video is not None:
        path = _video_path(args.video, out)
        if path.is_dir():
            raise UsageError(f"--video '{path}' is a folder")
        try:
            codec = resolve_codec(args.codec or "auto")
        except CodecError as exc:
            raise UsageError(f"--codec '{args.codec or 'auto'}': {exc}") from None
    overrides = f" ({', '.join(args.overrides)})" if args.overrides else ""
    caption = f"{world.name}{overrides} · {args.substrate} · seed {args.seed}"

    def open_recording():
        video = None
        if path is not None:
            try:
                video = VideoWriter(path, size, fps, codec)
            except OSError as exc:
                raise UsageError(f"--video '{path}': {os_error_text(exc)}") from None
        return Recording(Renderer(size, bonds=args.bonds, caption=caption, view=view), video,
                         every, steps, out)

    return open_recording


def _recording_report(recording) -> str:
    lines = []
    if recording.video is not None and recording.video.written:
        v = recording.video
        lines.append(f"  wrote {v.path} ({v.frames} frames, {v.codec}, {v.fps:g} fps)")
    if recording.written:
        lines.append(f"  wrote {len(recording.written)} snapshot(s): "
                     + ", ".join(str(p) for p in recording.written))
    return "\n".join(lines)


def cmd_plot(args) -> int:
    from physswarm.media.plots import DEFAULT_PLOT_SIZE, plot_runs

    for run_dir in args.runs:
        if not (run_dir / "metrics.csv").is_file():
            raise UsageError(f"no metrics.csv in '{run_dir}'")
    if args.label is not None and len(args.label) != len(args.runs):
        raise UsageError(f"{len(args.label)} --label for {len(args.runs)} run(s)")
    size = DEFAULT_PLOT_SIZE if args.size is None else _option_size(args.size, "--size", even=False)
    default = args.runs[0] / "metrics.png" if len(args.runs) == 1 else Path("plots/metrics.png")
    out = _option_png(args.out or default, "--out")
    try:
        plot_runs(args.runs, out, size, args.label)
    except (ValueError, KeyError) as exc:
        raise UsageError(f"cannot plot: {exc}") from None
    print(f"wrote {out}")
    return 0


def cmd_panel(args) -> int:
    from physswarm.media.panel import PanelError, compose, resolve_images

    step = None if args.step is None else _option_int(args.step, "--step", 0)
    cols = None if args.cols is None else _option_int(args.cols, "--cols", 1)
    out = _option_png(args.out, "--out")
    try:
        images = resolve_images(args.inputs, step)
        compose(images, out, labels=args.label, cols=cols, title=args.title)
    except PanelError as exc:
        raise UsageError(str(exc)) from None
    print(f"wrote {out}")
    return 0


def os_error_text(exc: OSError) -> str:
    """An OSError in one line, naming its path(s)."""
    if exc.errno == errno.EPIPE and exc.filename is None:
        return "standard output: the reader closed the pipe"
    if exc.filename is None:
        return str(exc)
    paths = f"'{exc.filename}'" + (f" -> '{exc.filename2}'" if exc.filename2 else "")
    return f"{paths}: {exc.strerror or exc}"


def main(argv: list[str] | None = None) -> int:
    from physswarm.analysis.claims import ClaimError
    from physswarm.core.contract import ControllerError
    from physswarm.batch.executor import BatchInterrupted
    from physswarm.analysis.regress import BaselineError
    from physswarm.batch.store import StoreError
    from physswarm.analysis.suite import SuiteError
    from physswarm.substrates.program.harness import ProgramError

    with stop_on_signals():
        try:
            args = build_parser().parse_args(argv)
            status = {"run": cmd_run, "sweep": cmd_sweep, "worlds": cmd_worlds, "plot": cmd_plot,
                      "panel": cmd_panel, "validate": cmd_validate, "robustness": cmd_robustness,
                      "report": cmd_report, "regress": cmd_regress,
                      "program": cmd_program, "twin": cmd_twin}[args.command](args)
            sys.stdout.flush()  # here, not at exit, so that a closed pipe is reported
            return status
        except (worlds.WorldError, UsageError, StoreError, ClaimError, SuiteError,
                BaselineError, ControllerError, ProgramError) as exc:
            print(f"physswarm: error: {exc}", file=sys.stderr)
            return 2
        except BatchInterrupted as exc:
            print(f"physswarm: {exc}; run the same command again to finish", file=sys.stderr)
            return 128 + exc.signum
        except OSError as exc:
            if exc.errno == errno.EPIPE:  # nothing more can go there, not even at exit
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            print(f"physswarm: error: {os_error_text(exc)}", file=sys.stderr)
            return 2
        except KeyboardInterrupt as exc:
            print(f"physswarm: stopped by {signal.Signals(signal_of(exc)).name}",
                  file=sys.stderr)
            return exit_status(exc)


if __name__ == "__main__":
    sys.exit(main())
