"""What the subcommands share: the one-line usage error, option checks, the run store and
executor options, the world overrides, OS errors in one line."""

from __future__ import annotations

import argparse
import errno
from pathlib import Path

from physswarm.core import registry
from physswarm.core.files import advice, in_the_way
from physswarm.scenario import world as worlds

CONTROLLER_HELP = (f"the module program: {', '.join(registry.BUNDLED)}, module:Class (from the "
                   f"installed packages or the current folder), path/to/file.py:Class, or a "
                   f"name registered under the entry-point group '{registry.ENTRY_POINT_GROUP}' "
                   f"(world key 'controller', default {registry.DEFAULT_CONTROLLER})")


#: The exit statuses of every subcommand (the reference lists them from here).
DONE, REGRESSED, BAD_INPUT, VIOLATION = 0, 1, 2, 3
#: A command stopped by a signal exits with this plus the signal's number, as a shell shows it.
SIGNALLED = 128
EXIT_STATUSES = {
    DONE: "done",
    REGRESSED: "`regress check` found a regression (or, with `--same-seeds`, a difference); a "
               "check of another controller found it worse",
    BAD_INPUT: "bad input, before anything is written: an unknown key, a wrong type, a value out "
               "of range, an unknown world, physics keys the integrator cannot hold, a malformed "
               "claims, suite, rows or baseline file (one line naming the file, entry and key); "
               "or a file that cannot be read or written (one line naming the path: a read-only "
               "or full disk, `--out` under a file, a world file that is not TOML text, a "
               "`metrics.csv` cut short, a closed pipe on standard output, a video that failed)",
    VIOLATION: "an invariant broken under `--check` (the run writes `summary.json`, with "
               "`violation`, and `metrics.csv` up to the last step that held)",
    SIGNALLED: "plus N: stopped by signal N (130 Ctrl-C, SIGINT; 143 SIGTERM; 129 SIGHUP), "
               "after writing what was done",
}


class UsageError(Exception):
    """Bad command-line input: reported in one line, exit status 2."""


class Once(argparse.Action):
    """Stores an option's value, and refuses it a second time: a repeated single-value
    option is a mistake to name, not a choice of the last one."""

    def __call__(self, parser, namespace, values, option_string=None):
        given = namespace.__dict__.setdefault("_options_given", set())
        if self.dest in given:
            raise argparse.ArgumentError(self, "given twice: give it once")
        given.add(self.dest)
        setattr(namespace, self.dest, values)


class Parser(argparse.ArgumentParser):
    """argparse with its errors in one line, like every other bad input here, and every
    single-value option given at most once (`Once`)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")

    def add_argument(self, *names, **kwargs):
        if names and names[0].startswith("-") and kwargs.get("action", "store") == "store":
            kwargs["action"] = Once
        return super().add_argument(*names, **kwargs)


# Option values are checked here rather than by argparse types where they can, so that a bad
# one is reported in one line (UsageError) like every other bad input.

def whole(option: str, minimum: int, most: int | None = None):
    """An argparse type: a whole number >= minimum (and <= `most`), else a one-line
    UsageError naming it."""
    return lambda text: option_int(text, option, minimum, most)


def option_int(text: str, option: str, minimum: int, most: int | None = None) -> int:
    try:
        value = int(text)
    except ValueError:
        raise UsageError(f"{option} '{text}' is not a whole number") from None
    if value < minimum or (most is not None and value > most):
        raise UsageError(f"{option} '{text}' must be >= {minimum}"
                         + ("" if most is None else f" and <= {most}"))
    return value


def option_size(text: str, option: str, even: bool) -> tuple[int, int]:
    width, sep, height = text.lower().partition("x")
    if not (sep and width.isdigit() and height.isdigit()):
        raise UsageError(f"{option} '{text}' is not WIDTHxHEIGHT, e.g. 960x704")
    size = int(width), int(height)
    if not all(32 <= v <= 8192 for v in size) or (even and any(v % 2 for v in size)):
        raise UsageError(f"{option} '{text}' must be {'even ' if even else ''}numbers 32..8192")
    return size


def overrides(args, with_steps: bool = False) -> list[str]:
    """--set overrides, with --controller as the world key it stands for (and --steps, if
    asked, so that it is checked and recorded like every key). A key given twice (by two
    --set, or by --set and the option that stands for it) is a UsageError naming it."""
    given = [worlds.parse_override(text)[0] for text in args.overrides]
    options = {"controller": getattr(args, "controller", None),
               "steps": getattr(args, "steps", None)}
    for key in given:
        if given.count(key) > 1:
            raise UsageError(f"--set {key}=... is given {given.count(key)} times: give it once")
        if options.get(key) is not None:
            raise UsageError(f"--set {key}=... and --{key} both set world key '{key}': give "
                             f"one of them")
    # compare's --controller names several controllers: none of them is the world's key
    chosen = [f"controller={worlds.toml_value(options['controller'])}"] if isinstance(
        options["controller"], str) else []
    steps = [f"steps={args.steps}"] if with_steps and args.steps is not None else []
    return [*args.overrides, *chosen, *steps]


def add_executor_options(parser: argparse.ArgumentParser) -> None:
    from physswarm.batch.store import DEFAULT_STORE

    parser.add_argument("--store", type=Path, default=DEFAULT_STORE,
                        help=f"run store: finished runs are kept and never run again "
                             f"(default {DEFAULT_STORE})")
    parser.add_argument("--workers", type=whole("--workers", 1),
                        help="local worker processes (default: one per core; 1: this process)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on a Dask distributed scheduler, e.g. tcp://host:8786 "
                             "(pip install \"physswarm[cluster]\")")


def executor(args):
    """The run store and executor that --store, --workers and --scheduler ask for."""
    from physswarm.batch.executor import Executor
    from physswarm.batch.store import Store

    if args.scheduler is not None and args.workers:
        raise UsageError("--workers and --scheduler: choose one (the cluster has its own workers)")
    chosen = Executor(workers=args.workers, scheduler=args.scheduler)
    if (problem := chosen.problem()) is not None:
        raise UsageError(problem)
    return Store(args.store), chosen


def out_folder(out: Path) -> None:
    """Refuses, before anything runs, an --out folder that cannot be made: a file is there,
    or above it."""
    _no_file_in_the_way(out, out)


def csv_file(out: Path) -> None:
    """Refuses, before anything runs, an --out CSV file that is a folder or whose folder
    cannot be made."""
    if out.is_dir():
        raise UsageError(f"--out '{out}' is a folder: give a CSV file")
    _no_file_in_the_way(out, out.parent)


def _no_file_in_the_way(out: Path, folder: Path) -> None:
    if (blocker := in_the_way(folder)) is not None:
        raise UsageError(f"--out '{out}': '{blocker}' is a file, not a folder (give another "
                         f"--out)")


def os_error_text(exc: OSError) -> str:
    """An OSError in one line, naming its path(s)."""
    if exc.errno == errno.EPIPE and exc.filename is None:
        return "standard output: the reader closed the pipe"
    if exc.filename is None:
        return str(exc)
    paths = f"'{exc.filename}'" + (f" -> '{exc.filename2}'" if exc.filename2 else "")
    hint = advice(exc)
    return f"{paths}: {exc.strerror or exc}" + (f" ({hint})" if hint else "")
