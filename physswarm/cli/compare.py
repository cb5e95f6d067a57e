"""``physswarm compare``: two or more controllers on one world, metric by metric."""

from __future__ import annotations

import sys
from pathlib import Path

from physswarm.cli.common import add_executor_options, executor, out_folder, overrides, whole
from physswarm.core import registry
from physswarm.runner.run import DEFAULT_SUBSTRATE


def add_parser(subparsers) -> None:
    p_compare = subparsers.add_parser(
        "compare", help="compare controllers on one world: medians, quartiles, differences "
                        "with intervals, Mann-Whitney p with Holm")
    p_compare.add_argument("world", help="bundled world name (see 'physswarm worlds') or a .toml "
                                         "path")
    p_compare.add_argument("--controller", action="append", required=True, metavar="NAME",
                           help=f"a controller to compare, named as for 'run' ("
                                f"{', '.join(registry.BUNDLED)}, module:Class, "
                                f"path/to/file.py:Class, an entry point); give two or more, the "
                                f"others are compared with the first")
    p_compare.add_argument("--substrate", default=DEFAULT_SUBSTRATE, metavar="NAME[,NAME]",
                           help=f"substrate(s) to run (default {DEFAULT_SUBSTRATE})")
    p_compare.add_argument("--seeds", default="0-9",
                           help="seed range 0-9 or list 1,5,9, the same for every controller "
                                "(default 0-9)")
    p_compare.add_argument("--steps", type=whole("--steps", 1),
                           help="control steps at most (world key 'steps')")
    p_compare.add_argument("--set", dest="overrides", action="append", default=[],
                           metavar="KEY=VALUE", help="override a world key for every controller")
    p_compare.add_argument("--out", type=Path, required=True,
                           help="folder for compare.csv and the page index.html")
    add_executor_options(p_compare)
    p_compare.set_defaults(handler=cmd_compare)


def cmd_compare(args) -> int:
    from physswarm.analysis import compare
    from physswarm.batch import sweep as batch
    from physswarm.core.files import write_atomic
    from physswarm.media.report import comparison_page

    seeds = batch.parse_seeds(args.seeds)
    substrates = batch.parse_substrates(args.substrate)
    out_folder(args.out)
    store, runner = executor(args)
    result = compare.compare(args.world, args.controller, substrates, seeds, steps=args.steps,
                             overrides=overrides(args), store=store, executor=runner)
    args.out.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out / "compare.csv", compare.csv_text(result))
    page = comparison_page(result, " ".join(["physswarm", *sys.argv[1:]]), args.out)
    print(compare.table(result))
    print(f"wrote {args.out / 'compare.csv'} and {page} (runs in the store '{args.store}')")
    return 0
