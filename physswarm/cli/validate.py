"""``physswarm validate`` and ``physswarm report``: the paper's claims run on both substrates,
and the report rebuilt from a store."""

from __future__ import annotations

from pathlib import Path

from physswarm.core.specfile import MOST_SEEDS
from physswarm.cli.common import (CONTROLLER_HELP, UsageError, add_executor_options, executor,
                                  out_folder, whole)


def add_parser(subparsers) -> None:
    p_validate = subparsers.add_parser("validate", help="run the paper's claims on both "
                                                        "substrates and write a report")
    p_validate.add_argument("--quick", action="store_true",
                            help="only the cheaper claims (quick = true), with fewer seeds")
    p_validate.add_argument("--seeds", type=whole("--seeds", 1, MOST_SEEDS),
                            help="seeds per sample for every claim (default: each claim's own)")
    p_validate.add_argument("--substrate", default="lattice,physics", metavar="NAME[,NAME]",
                            help="substrate(s) (default lattice,physics)")
    p_validate.add_argument("--claims", type=Path, metavar="FILE",
                            help="claims file, or a bundled one: paper (the default, "
                                 "worlds/claims/paper.toml) or program (its behaviours one by "
                                 "one, lattice only)")
    p_validate.add_argument("--controller", metavar="NAME",
                            help=f"run every claim's runs with this controller instead (given "
                                 f"as world key 'controller' to each; the report names it). "
                                 f"{CONTROLLER_HELP[0].upper()}{CONTROLLER_HELP[1:]}")
    p_validate.add_argument("--no-videos", action="store_true",
                            help="no videos or panels in the report (the runs only)")
    p_validate.add_argument("--out", type=Path, required=True, help="report folder")
    add_executor_options(p_validate)
    p_validate.set_defaults(handler=cmd_validate)

    p_report = subparsers.add_parser("report", help="rebuild the validation report from a store")
    p_report.add_argument("store", type=Path, metavar="STORE")
    p_report.add_argument("--out", type=Path, required=True, help="report folder")
    p_report.set_defaults(handler=cmd_report)


def cmd_validate(args) -> int:
    from physswarm.batch import sweep as batch
    from physswarm.analysis import claims, validate

    if args.controller is not None:  # an unknown one is named before the claims are read
        from physswarm.core import registry
        from physswarm.core.contract import ControllerError

        try:
            registry.controller_class(args.controller)
        except ControllerError as exc:
            raise UsageError(f"--controller '{args.controller}': {exc}") from None
    text, path = claims.read(args.claims)
    substrates = tuple(batch.parse_substrates(args.substrate))
    battery = validate.Battery(text, path, substrates, args.quick, args.seeds, args.controller)
    battery.check()  # a malformed claims file is an error before anything runs
    store, runner = executor(args)
    out_folder(args.out)
    media = None
    if not args.no_videos:
        from physswarm.media.report import media_for

        media = media_for(battery)
    record = validate.run_battery(battery, store, runner, media=media)
    return _write_report(store, battery, record, args.out)


def cmd_report(args) -> int:
    from physswarm.analysis import validate
    from physswarm.batch.store import Store

    if not (args.store / "runs").is_dir():
        raise UsageError(f"'{args.store}' is not a run store (no runs/ folder)")
    out_folder(args.out)
    store = Store(args.store)
    return _write_report(store, *validate.recorded_battery(store), args.out)


def _write_report(store, battery, record: dict, out: Path) -> int:
    """Write the battery's report to `out` whole (in a folder beside it, moved in), or
    nothing."""
    from physswarm.core.files import staged
    from physswarm.media import report
    from physswarm.analysis import validate

    results = validate.evaluate(battery, store)
    with staged(out) as stage:
        validate.write_tables(results, stage)
        report.build(results, battery, record, store, stage)
    page = out / "index.html"
    if battery.controller is not None:
        print(f"controller: {battery.controller}, given to every run")
    width = max(len(r["id"]) for r in results)
    for r in results:
        verdicts = "  ".join(f"{s}: {e['verdict']['verdict']:12s}"
                             for s, e in r["substrates"].items())
        print(f"{r['id']:{width}s}  {verdicts}")
    print(f"wrote {page}, {out / 'claims.csv'} and {out / 'claims.json'}")
    return 0
