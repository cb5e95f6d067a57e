"""The ``physswarm`` command: run worlds, list them.

    physswarm run WORLD [--substrate lattice|physics] [--seed N] [--steps N]
                        [--set KEY=VALUE ...] [--out DIR] [--no-stop-at-light]
    physswarm worlds [--keys]

Bad input exits with status 2 and one line naming the offending key or value, before anything
is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from physswarm import world as worlds
from physswarm.run import SUBSTRATES, run

DEFAULT_SUBSTRATE = "lattice"


class UsageError(Exception):
    """Bad command-line input: reported in one line, exit status 2."""


def _nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"'{text}' must be >= 0")
    return value


def _positive_int(text: str) -> int:
    value = _nonnegative_int(text)
    if value == 0:
        raise argparse.ArgumentTypeError("'0' must be >= 1")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="physswarm", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p_run = sub.add_parser("run", help="run a world and write summary.json and metrics.csv")
    p_run.add_argument("world", help="bundled world name (see 'physswarm worlds') or a .toml path")
    p_run.add_argument("--substrate", choices=SUBSTRATES, default=DEFAULT_SUBSTRATE)
    p_run.add_argument("--seed", type=_nonnegative_int, default=0)
    p_run.add_argument("--steps", type=_positive_int, help="control steps at most (world key 'steps')")
    p_run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override a world key, e.g. --set p=0 --set R=7")
    p_run.add_argument("--out", type=Path, help="output folder (default runs/WORLD-SUBSTRATE-sSEED)")
    p_run.add_argument("--no-stop-at-light", action="store_true",
                       help="run on after the light is reached")
    p_run.add_argument("--quiet", action="store_true", help="no progress bar, no summary")

    p_worlds = sub.add_parser("worlds", help="list the bundled worlds")
    p_worlds.add_argument("--keys", action="store_true", help="list every world key instead")
    return parser


def cmd_run(args) -> int:
    world = worlds.load(args.world, args.overrides)
    out = args.out or Path("runs") / f"{world.name}-{args.substrate}-s{args.seed}"
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out '{out}' exists and is not a folder")
    stop = False if args.no_stop_at_light else None
    result = run(world, substrate=args.substrate, seed=args.seed, steps=args.steps,
                 stop_at_light=stop, out=out, progress=None if not args.quiet else False)
    if not args.quiet:
        print(format_summary(result.summary, result.wall_time, out))
    return 130 if result.summary["interrupted"] else 0


def format_summary(s: dict, wall_time: float, out: Path) -> str:
    light = "not reached" if s["steps_to_light"] is None else f"reached at step {s['steps_to_light']}"
    lines = [
        f"{s['world']} on {s['substrate']}, seed {s['seed']}: {s['steps_run']} steps "
        f"in {wall_time:.1f} s{' (interrupted)' if s['interrupted'] else ''}",
        f"  light {light}; modules {s['modules_initial']} -> {s['active_final']} active, "
        f"{s['dormant_final']} dormant; {s['groups_final']} group(s)",
        f"  mean shape index {s['shape_index_mean']:.3f} (raw {s['shape_raw_mean']:.3f}); "
        f"{s['moves_per_step']:.1f} moves per step" if s["shape_index_mean"] is not None else "",
        f"  wrote {out}/summary.json and {out}/metrics.csv",
    ]
    return "\n".join(line for line in lines if line)


def cmd_worlds(args) -> int:
    if args.keys:
        for key, spec in worlds.SCHEMA.items():
            print(f"{key:20s} default {spec.default!r:12s} {spec.allowed}: {spec.help}")
        return 0
    for name, path in sorted(worlds.bundled_worlds().items()):
        print(f"{name:12s} {worlds.describe(path)}")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return {"run": cmd_run, "worlds": cmd_worlds}[args.command](args)
    except (worlds.WorldError, UsageError) as exc:
        print(f"physswarm: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
