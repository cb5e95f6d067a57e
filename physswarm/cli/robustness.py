"""``physswarm robustness``: one hardware imperfection swept over levels on both substrates;
``physswarm robustness-compare``: two controllers' curves, point by point."""

from __future__ import annotations

from pathlib import Path

from physswarm.cli.common import (CONTROLLER_HELP, UsageError, add_executor_options, csv_file,
                                  executor, out_folder, overrides)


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
    p_robust.add_argument("--controller", metavar="NAME", help=CONTROLLER_HELP)
    p_robust.add_argument("--fixed-length", action="store_true",
                          help="every run goes its full steps (world key stop_at_light = false), "
                               "so that whether a seed holds is read at the same step for all")
    p_robust.add_argument("--set", dest="overrides", action="append", default=[],
                          metavar="KEY=VALUE")
    p_robust.add_argument("--out", type=Path, required=True,
                          help="folder for the CSVs (robustness-KEY-CONTROLLER.csv, "
                               "-breaks.csv) and the PNG (robustness-KEY.png, every controller "
                               "whose CSV is in the folder)")
    add_executor_options(p_robust)
    p_robust.set_defaults(handler=cmd_robustness)

    p_versus = subparsers.add_parser(
        "robustness-compare", help="two controllers' robustness curves: per point, a one-sided "
                                   "Fisher exact test that the first holds in more seeds, Holm")
    p_versus.add_argument("folder", type=Path, metavar="DIR",
                          help="the folder 'physswarm robustness --out DIR' wrote both "
                               "controllers' CSVs to")
    p_versus.add_argument("--controller", action="append", required=True, metavar="NAME",
                          help="a controller as its CSVs name it (their controller column); "
                               "give two: A, tested to hold more often, then B")
    p_versus.add_argument("--out", type=Path, metavar="FILE.csv",
                          help="the comparison's CSV (default DIR/robustness-compare-A-B.csv)")
    p_versus.set_defaults(handler=cmd_robustness_compare)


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
    sets = overrides(args)  # with --controller as the world key
    for key in imperfections:  # every plan is checked before anything runs
        robustness.plan(key, levels[key], world_names, substrates, seeds, caps, sets,
                        fixed_length=args.fixed_length)
    store, runner = executor(args)
    for key in imperfections:
        rows = robustness.curves(key, levels[key], world_names, substrates, seeds, args.out,
                                 caps, sets, store, runner, fixed_length=args.fixed_length)
        print(robustness.table(rows))
        print(robustness.breaks_table(robustness.breaks(rows)))
        name = robustness.stem(key, rows[0]["controller"])
        print(f"wrote {args.out}/{name}.csv, {name}-breaks.csv and robustness-{key}.png (runs "
              f"in the store '{args.store}')")
    return 0


def cmd_robustness_compare(args) -> int:
    from physswarm.analysis import robustness
    from physswarm.core.files import write_atomic

    if len(args.controller) != 2:
        raise UsageError(f"--controller is given {len(args.controller)} times: give two, A "
                         f"then B")
    if not args.folder.is_dir():
        raise UsageError(f"'{args.folder}' is not a folder (give the --out of 'physswarm "
                         f"robustness')")
    a, b = args.controller
    out = args.out or args.folder / robustness.compare_name(a, b)
    csv_file(out)
    found = robustness.compare(robustness.read_curves(args.folder), a, b)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(out, robustness.compare_csv(found))
    print(robustness.compare_table(found))
    print(f"wrote {out}")
    return 0
