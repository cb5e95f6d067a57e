"""``physswarm robustness``: one hardware imperfection swept over levels on both substrates."""

from __future__ import annotations

from pathlib import Path

from physswarm.cli.common import UsageError, add_executor_options, executor, out_folder, overrides


def add_parser(subparsers) -> None:
    p_robust = subparsers.add_parser("robustness", help="sweep one hardware imperfection over "
                                                        "levels on both substrates: CSV and PNG "
                                                        "per key")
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
    add_executor_options(p_robust)
    p_robust.set_defaults(handler=cmd_robustness)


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
    out_folder(args.out)
    sets = overrides(args)
    for key in imperfections:  # every plan is checked before anything runs
        robustness.plan(key, levels[key], world_names, substrates, seeds, caps, sets)
    store, runner = executor(args)
    for key in imperfections:
        rows = robustness.curves(key, levels[key], world_names, substrates, seeds, args.out,
                                 caps, sets, store, runner)
        print(robustness.table(rows))
        print(robustness.breaks_table(robustness.breaks(rows)))
        print(f"wrote {args.out}/robustness-{key}.csv, -breaks.csv and .png (runs in the "
              f"store '{args.store}')")
    return 0
