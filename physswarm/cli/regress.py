"""``physswarm regress record|check``: a controller's behaviour on a suite of scenarios,
recorded as a baseline or checked against one."""

from __future__ import annotations

from pathlib import Path

from physswarm.cli.common import (CONTROLLER_HELP, DONE, REGRESSED, UsageError,
                                  add_executor_options, executor, whole)
from physswarm.core import registry
from physswarm.core.specfile import MOST_SEEDS


#: The suite a baseline records unless told otherwise.
DEFAULT_SUITE = "quick"


def add_parser(subparsers) -> None:
    p_regress = subparsers.add_parser("regress", help="record a controller's behaviour on a "
                                                      "suite of scenarios, or check it against "
                                                      "a baseline")
    p_regress.set_defaults(handler=cmd_regress)
    actions = p_regress.add_subparsers(dest="action", required=True)
    p_record = actions.add_parser("record", help="run the suite and write a baseline")
    p_record.add_argument("--controller", metavar="NAME", default=registry.DEFAULT_CONTROLLER,
                          help=CONTROLLER_HELP)
    p_record.add_argument("--suite", default=DEFAULT_SUITE, metavar="quick|full|FILE",
                          help=f"a bundled suite (worlds/regress/*.toml) or a suite file "
                               f"(default {DEFAULT_SUITE})")
    p_record.add_argument("--seeds", type=whole("--seeds", 2, MOST_SEEDS),
                          help="seeds per scenario and substrate (default: the suite's)")
    p_record.add_argument("--substrate", metavar="NAME[,NAME]",
                          help="substrate(s) to record (default: each scenario's)")
    p_record.add_argument("--out", type=Path, required=True, help="baseline JSON file")
    add_executor_options(p_record)
    p_check = actions.add_parser("check", help="run the baseline's suite again and compare")
    p_check.add_argument("--baseline", type=Path, required=True, metavar="FILE")
    p_check.add_argument("--controller", metavar="NAME",
                         help="the controller to check (default: the baseline's); another "
                              "controller than the baseline's is compared with it, worse or "
                              "better (physswarm compare gives intervals)")
    p_check.add_argument("--same-seeds", action="store_true",
                         help="rerun the baseline's own seeds and demand identical runs")
    p_check.add_argument("--substrate", metavar="NAME[,NAME]",
                         help="substrate(s) to check (default: the baseline's)")
    add_executor_options(p_check)


def cmd_regress(args) -> int:
    from physswarm.batch import sweep as batch
    from physswarm.analysis import regress
    from physswarm.analysis import suite as suites

    substrates = None if args.substrate is None else batch.parse_substrates(args.substrate)
    store, runner = executor(args)
    if args.action == "record":
        if args.out.is_dir() or not args.out.parent.is_dir():
            raise UsageError(f"--out '{args.out}' must be a file in an existing folder")
        suite = suites.load(args.suite)  # a malformed suite fails before anything runs
        baseline = regress.record(args.suite, args.out, controller=args.controller,
                                  seeds=args.seeds, substrates=substrates, store=store,
                                  executor=runner)
        runs = sum(len(sc["runs"]) for sc in baseline["scenarios"]) * len(baseline["seeds"])
        print(f"wrote {args.out}: suite '{suite.name}', controller '{args.controller}', "
              f"{runs} runs (seeds {baseline['seeds'][0]}-{baseline['seeds'][-1]}; checks run "
              f"{baseline['check_seeds'][0]}-{baseline['check_seeds'][-1]})")
        return 0
    result = regress.check(regress.read_baseline(args.baseline), controller=args.controller,
                           same_seeds=args.same_seeds, substrates=substrates, store=store,
                           executor=runner)
    print(result.report())
    return DONE if result.passed else REGRESSED
