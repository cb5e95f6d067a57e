"""``physswarm docs``: the documentation's generated parts.

    physswarm docs reference [--out DOCS]                 the reference pages, from the code
    physswarm docs picture [--out docs/light.webp] ...    the README's moving picture
    physswarm docs gallery --site SITE [--worlds W,...]   every bundled world on disks, a clip each
    physswarm docs battery REPORT --out PAGE.md           results pages, from what runs wrote
    physswarm docs twin DIR --command TEXT --out PAGE.md
    physswarm docs robustness DIR --command TEXT --out PAGE.md
    physswarm docs performance DIR --out PAGE.md          (DIR: tests/benchmarks/run_all.py --out)
"""

from __future__ import annotations

from pathlib import Path

from physswarm.cli.common import DONE, UsageError, option_int, option_size

#: The README's picture: the standard light case on disks, a frame every 16 steps, small
#: enough for an animated WebP well under a megabyte.
PICTURE = {"world": "light", "seed": 0, "every": 16, "fps": 12.0, "size": "400x300"}
#: The gallery's clips: at most this many control steps of each world (a world that reaches its
#: light stops there), a frame every `every` steps.
GALLERY = {"steps": 1200, "every": 10, "size": "480x352"}


def add_parser(subparsers) -> None:
    p_docs = subparsers.add_parser("docs", help="write the documentation's generated pages, "
                                                "its picture and its gallery")
    docs = p_docs.add_subparsers(dest="docs_command", required=True)
    p_ref = docs.add_parser("reference", help="write the reference pages from the code")
    p_ref.add_argument("--out", type=Path, default=Path("docs"),
                       help="the documentation folder (default docs)")
    p_ref.set_defaults(handler=cmd_reference)
    p_pic = docs.add_parser("picture", help="the README's animated picture: the light case on "
                                            "disks, the view following the group, bonds drawn")
    p_pic.add_argument("--out", type=Path, default=Path("docs") / "light.webp",
                       help="a .webp or .gif file (default docs/light.webp)")
    p_pic.add_argument("--steps", metavar="N",
                       help="control steps at most (default: until the light is reached)")
    p_pic.add_argument("--every", metavar="K",
                       help=f"a frame every K steps (default {PICTURE['every']})")
    p_pic.add_argument("--size", metavar="WxH",
                       help=f"frame size (default {PICTURE['size']})")
    p_pic.set_defaults(handler=cmd_picture)
    p_gal = docs.add_parser("gallery", help="a clip of each bundled world on disks, into a "
                                            "built site's gallery/")
    p_gal.add_argument("--site", type=Path, required=True,
                       help="the site mkdocs built (its gallery/ page gets the clips)")
    p_gal.add_argument("--worlds", metavar="W1,W2,...",
                       help="only these bundled worlds (default: every one)")
    p_gal.add_argument("--steps", metavar="N",
                       help=f"control steps at most per world (default {GALLERY['steps']})")
    p_gal.set_defaults(handler=cmd_gallery)
    _add_results(docs)


def _add_results(docs) -> None:
    p_bat = docs.add_parser("battery", help="the validation battery's results page, from the "
                                            "report folder physswarm validate wrote")
    p_bat.add_argument("report", type=Path, help="the report folder (claims.json)")
    p_bat.add_argument("--before", type=Path, metavar="REPORT",
                       help="an earlier report of the same claims (before a change of the "
                            "model): each claim's verdict and first sample then and now")
    p_bat.add_argument("--before-is", metavar="TEXT",
                       help="what the earlier report is, in words, for the line under the "
                            "comparison's heading (e.g. 'the code before the solver change')")
    p_bat.set_defaults(handler=cmd_battery)
    p_twin = docs.add_parser("twin", help="the twin's results page, from the folder physswarm "
                                          "twin wrote (twin.md, ablation.md)")
    p_twin.add_argument("folder", type=Path)
    p_rob = docs.add_parser("robustness", help="the robustness results page, from the folder "
                                               "physswarm robustness wrote")
    p_rob.add_argument("folder", type=Path)
    p_perf = docs.add_parser("performance", help="the performance page, from the folder "
                                                 "tests/benchmarks/run_all.py wrote")
    p_perf.add_argument("folder", type=Path)
    for parser in (p_twin, p_rob):
        parser.add_argument("--command", required=True,
                            help="the command that wrote the folder (the page's provenance)")
    for parser in (p_bat, p_twin, p_rob, p_perf):
        parser.add_argument("--out", type=Path, required=True,
                            help="the page to write (.md)")
    p_twin.set_defaults(handler=cmd_twin)
    p_rob.set_defaults(handler=cmd_robustness)
    p_perf.set_defaults(handler=cmd_performance)


def cmd_reference(args) -> int:
    from physswarm.cli.docs_reference import write_reference

    for path in write_reference(args.out):
        print(f"wrote {path}")
    return DONE


def _folder(path: Path, what: str) -> Path:
    if not path.is_dir():
        raise UsageError(f"{what} '{path}' is not a folder")
    return path


def cmd_battery(args) -> int:
    from physswarm.cli import docs_results

    if args.before_is is not None and args.before is None:
        raise UsageError("--before-is says what the --before report is: give --before too")
    before = None if args.before is None else _folder(args.before, "--before report")
    docs_results.write_page(args.out, docs_results.battery_page(_folder(args.report, "report"),
                                                                before, args.before_is))
    print(f"wrote {args.out}")
    return DONE


def cmd_twin(args) -> int:
    from physswarm.cli import docs_results

    page = docs_results.twin_page(_folder(args.folder, "twin folder"), args.command)
    docs_results.write_page(args.out, page)
    print(f"wrote {args.out}")
    return DONE


def cmd_robustness(args) -> int:
    from physswarm.cli import docs_results

    page = docs_results.robustness_page(_folder(args.folder, "robustness folder"), args.command,
                                        args.out)
    docs_results.write_page(args.out, page)
    print(f"wrote {args.out}")
    return DONE


def cmd_picture(args) -> int:
    from physswarm.cli import docs_media

    every = option_int(args.every, "--every", 1) if args.every else PICTURE["every"]
    size = option_size(args.size or PICTURE["size"], "--size", even=False)
    steps = option_int(args.steps, "--steps", 1) if args.steps else None
    docs_media.picture(args.out, PICTURE["world"], PICTURE["seed"], steps, every, size,
                       PICTURE["fps"])
    return DONE


def cmd_gallery(args) -> int:
    from physswarm.cli import docs_media

    steps = option_int(args.steps, "--steps", 1) if args.steps else GALLERY["steps"]
    size = option_size(GALLERY["size"], "--size", even=True)
    names = args.worlds.split(",") if args.worlds else None
    docs_media.gallery(args.site, names, steps, GALLERY["every"], size)
    return DONE


def cmd_performance(args) -> int:
    from physswarm.cli import docs_results

    page = docs_results.performance_page(_folder(args.folder, "benchmark folder"))
    docs_results.write_page(args.out, page)
    print(f"wrote {args.out}")
    return DONE
