"""``physswarm program`` and ``physswarm twin``: the author's published program run headless,
and compared with the lattice running its behaviours."""

from __future__ import annotations

from pathlib import Path

from physswarm.cli.common import (UsageError, add_executor_options, csv_file, executor,
                                  out_folder, overrides)

#: The published program's file, as `program` and `twin` take it.
PROGRAM_ARGUMENT = dict(type=Path, metavar="PROGRAM.js",
                        help="a copy of cell_robot2024Project4Final.js (not shipped here)")


def add_parser(subparsers) -> None:
    p_program = subparsers.add_parser("program", help="run the author's published program "
                                                      "headless (Node.js) on a world's case, "
                                                      "over seeds")
    p_program.add_argument("program", **PROGRAM_ARGUMENT)
    p_program.add_argument("world")
    p_program.add_argument("--seeds", default="1-5", help="seed range or list (default 1-5)")
    p_program.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...",
                           help="sweep a world key the program has over values")
    p_program.add_argument("--set", dest="overrides", action="append", default=[],
                           metavar="KEY=VALUE", help="override a world key the program has")
    p_program.add_argument("--out", type=Path, required=True, help="CSV file, one row per run")
    add_executor_options(p_program)
    p_program.set_defaults(handler=cmd_program)

    p_twin = subparsers.add_parser("twin", help="compare the published program with the "
                                                "lattice running its behaviours (compat = "
                                                "\"program\")")
    p_twin.add_argument("program", nargs="?", **PROGRAM_ARGUMENT)
    p_twin.add_argument("--ablation", action="store_true",
                        help="run the ablation of the program's behaviours on the lattice")
    p_twin.add_argument("--rows", type=Path, metavar="FILE",
                        help="rows file (default: worlds/twin/rows.toml)")
    p_twin.add_argument("--seeds", help="seed range or list (default: 0 to the rows file's "
                                        "seeds - 1, as the claim battery's)")
    p_twin.add_argument("--out", type=Path, required=True,
                        help="folder for twin.csv and twin.md")
    add_executor_options(p_twin)
    p_twin.set_defaults(handler=cmd_twin)


def cmd_program(args) -> int:
    from physswarm.batch import sweep as batch

    grid = batch.parse_grid(args.grid) if args.grid else {}
    seeds = batch.parse_seeds(args.seeds)
    csv_file(args.out)
    store, runner = executor(args)
    rows = batch.sweep(args.world, grid, seeds, args.out, substrates=("program",),
                       overrides=overrides(args), store=store, executor=runner,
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
    out_folder(args.out)
    store, runner = executor(args)
    if args.program is not None:
        results = compare.compare(rows, args.program, seeds, args.out, store, runner)
        print(compare.table(results, rows))
        print(f"wrote {args.out / 'twin.csv'} and {args.out / 'twin.md'}")
    if args.ablation:
        print(compare.ablation_table(compare.ablate(rows, seeds, args.out, store, runner)))
        print(f"wrote {args.out / 'ablation.csv'} and {args.out / 'ablation.md'}")
    print(f"(runs in the store '{args.store}')")
    return 0
