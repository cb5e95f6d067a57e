"""``physswarm sweep``: a world over a grid of key values and seeds, one CSV row per run."""

from __future__ import annotations

from pathlib import Path

from physswarm.cli.common import (CONTROLLER_HELP, add_executor_options, csv_file, executor,
                                  overrides, whole)
from physswarm.runner.run import DEFAULT_SUBSTRATE


def add_parser(subparsers) -> None:
    p_sweep = subparsers.add_parser("sweep", help="run a world over a grid of key values and "
                                                  "seeds")
    p_sweep.add_argument("world")
    p_sweep.add_argument("--grid", action="append", required=True, metavar="KEY=V1,V2,...",
                         help="values of one world key to try (repeat for a product grid)")
    p_sweep.add_argument("--seeds", default="0-4", help="seed range 0-4 or list 1,5,9 (default 0-4)")
    p_sweep.add_argument("--substrate", default=DEFAULT_SUBSTRATE, metavar="NAME[,NAME]",
                         help="substrate(s) to run, e.g. lattice,physics to compare them")
    p_sweep.add_argument("--controller", metavar="NAME", help=CONTROLLER_HELP)
    p_sweep.add_argument("--steps", type=whole("--steps", 1))
    p_sweep.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p_sweep.add_argument("--out", type=Path, required=True, help="CSV file, one row per run")
    p_sweep.add_argument("--program", type=Path, metavar="PROGRAM.js",
                         help="with --substrate program: a copy of the published program")
    add_executor_options(p_sweep)
    p_sweep.set_defaults(handler=cmd_sweep)


def cmd_sweep(args) -> int:
    from physswarm.batch import sweep as batch

    grid = batch.parse_grid(args.grid)
    seeds = batch.parse_seeds(args.seeds)
    substrates = batch.parse_substrates(args.substrate, simulated=False)
    csv_file(args.out)
    store, runner = executor(args)
    rows = batch.sweep(args.world, grid, seeds, args.out, substrates=substrates, steps=args.steps,
                       overrides=overrides(args), store=store, executor=runner,
                       program=args.program)
    print(batch.table(rows, list(grid)))
    print(f"wrote {args.out} (runs in the store '{args.store}')")
    return 0
