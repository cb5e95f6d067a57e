"""``physswarm plot`` and ``physswarm panel``: figures of finished runs."""

from __future__ import annotations

from pathlib import Path

from physswarm.cli.common import UsageError, option_int, option_size


def add_parser(subparsers) -> None:
    from physswarm.media.plots import DEFAULT_PLOT_SIZE

    p_plot = subparsers.add_parser("plot", help="plot shape index, module counts and groups of "
                                                "runs to PNG")
    p_plot.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR")
    p_plot.add_argument("--out", type=Path, help="PNG file (default RUN_DIR/metrics.png for one "
                                                 "run, plots/metrics.png for several)")
    p_plot.add_argument("--size", metavar="WxH",
                        help=f"in pixels (default {DEFAULT_PLOT_SIZE[0]}x{DEFAULT_PLOT_SIZE[1]})")
    p_plot.add_argument("--label", action="append", help="legend label of each run, in order "
                                                         "(default: the world keys that differ)")
    p_plot.set_defaults(handler=cmd_plot)

    p_panel = subparsers.add_parser("panel", help="compose snapshot PNGs of several runs into "
                                                  "one grid")
    p_panel.add_argument("inputs", nargs="+", type=Path, metavar="PNG_OR_RUN_DIR")
    p_panel.add_argument("--step", metavar="N", help="snapshot step to take from run folders")
    p_panel.add_argument("--cols", metavar="C", help="columns (default: up to 4)")
    p_panel.add_argument("--label", action="append", help="label of each image, in order "
                                                          "(default: the world keys that differ)")
    p_panel.add_argument("--title", default="", help="title over the grid")
    p_panel.add_argument("--out", type=Path, default=Path("plots/panel.png"),
                         help="PNG file (default plots/panel.png)")
    p_panel.set_defaults(handler=cmd_panel)


def _option_png(path: Path, option: str) -> Path:
    if path.suffix.lower() != ".png":
        raise UsageError(f"{option} '{path}' must be a .png file")
    return path


def cmd_plot(args) -> int:
    from physswarm.media.plots import DEFAULT_PLOT_SIZE, plot_runs

    for run_dir in args.runs:
        if not (run_dir / "metrics.csv").is_file():
            raise UsageError(f"no metrics.csv in '{run_dir}'")
    if args.label is not None and len(args.label) != len(args.runs):
        raise UsageError(f"{len(args.label)} --label for {len(args.runs)} run(s)")
    size = DEFAULT_PLOT_SIZE if args.size is None else option_size(args.size, "--size", even=False)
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

    step = None if args.step is None else option_int(args.step, "--step", 0)
    cols = None if args.cols is None else option_int(args.cols, "--cols", 1)
    out = _option_png(args.out, "--out")
    try:
        images = resolve_images(args.inputs, step)
        compose(images, out, labels=args.label, cols=cols, title=args.title)
    except PanelError as exc:
        raise UsageError(str(exc)) from None
    print(f"wrote {out}")
    return 0
