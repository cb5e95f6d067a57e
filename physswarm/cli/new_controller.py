"""``physswarm new-controller NAME``: a controller to start from, its tests and its baseline.

It writes, into the chosen folder, ``NAME.py`` (a subclass of the bundled Turing rule with one
world key of its own), ``test_NAME.py`` (its pytest file, with `physswarm.testing`) and
``NAME-baseline.json`` (the regression baseline that file checks against, recorded here: the
suite's runs of the new controller, through the run store and the executor). Their text is
one template, ``templates/new_controller.j2``.
"""

from __future__ import annotations

import contextlib
import importlib.util
import keyword
import re
from pathlib import Path

from physswarm.cli.common import UsageError, add_executor_options, executor, out_folder
from physswarm.cli.regress import DEFAULT_SUITE
from physswarm.core import registry

TEMPLATE = "new_controller.j2"
#: The line before each file's text in the template.
FILE_MARK = re.compile(r"^## file: (\S+)\n", re.MULTILINE)


def add_parser(subparsers) -> None:
    p_new = subparsers.add_parser(
        "new-controller", help="write a controller to start from (the bundled rule with a "
                               "key of its own), its pytest file and its regression baseline")
    p_new.add_argument("name", help="the controller's module name: lower case letters, digits "
                                    "and _, e.g. my_rule (its class: MyRule)")
    p_new.add_argument("--out", type=Path, default=Path("."),
                       help="folder to write NAME.py, test_NAME.py and NAME-baseline.json "
                            "into (default: the current folder)")
    p_new.add_argument("--suite", default=DEFAULT_SUITE, metavar="quick|full|FILE",
                       help=f"the regression suite its baseline records (default "
                            f"{DEFAULT_SUITE})")
    p_new.add_argument("--substrate", default="lattice", metavar="NAME[,NAME]",
                       help="substrate(s) the baseline records (default lattice)")
    add_executor_options(p_new)
    p_new.set_defaults(handler=cmd_new_controller)


def class_name(name: str) -> str:
    """The class of controller module `name`: my_rule -> MyRule."""
    return "".join(part[:1].upper() + part[1:] for part in name.split("_"))


def _check_name(name: str) -> None:
    if not re.fullmatch(r"[a-z][a-z0-9_]*", name) or keyword.iskeyword(name):
        raise UsageError(f"controller name '{name}' must be a module name: lower case letters, "
                         f"digits and _, starting with a letter, e.g. my_rule")
    if name.startswith("test") or name in registry.BUNDLED or class_name(name) == \
            "TuringController":
        raise UsageError(f"controller name '{name}' is taken (by pytest's test files, a bundled "
                         f"controller or the parent class); choose another")
    found = importlib.util.find_spec(name)
    if found is not None:
        raise UsageError(f"controller name '{name}' is the name of the module "
                         f"{found.origin or name}, which it would shadow; choose another")


def render(name: str, record: str) -> dict[str, str]:
    """File name -> text of the files the template makes for controller module `name`."""
    from jinja2 import Environment, PackageLoader, StrictUndefined

    env = Environment(loader=PackageLoader("physswarm.cli", "templates"),
                      keep_trailing_newline=True, undefined=StrictUndefined)
    text = env.get_template(TEMPLATE).render(name=name, cls=class_name(name),
                                             baseline=f"{name}-baseline.json", record=record)
    _, *parts = FILE_MARK.split(text)
    return dict(zip(parts[::2], parts[1::2]))


def cmd_new_controller(args) -> int:
    from physswarm.analysis import regress
    from physswarm.analysis import suite as suites
    from physswarm.batch import sweep as batch
    from physswarm.core.files import write_atomic

    _check_name(args.name)
    substrates = batch.parse_substrates(args.substrate)
    out_folder(args.out)
    suite_name = args.suite if args.suite in suites.BUNDLED_SUITES else \
        str(Path(args.suite).resolve())
    suite = suites.load(suite_name)  # a malformed suite fails before anything is written
    controller, baseline = f"{args.name}:{class_name(args.name)}", f"{args.name}-baseline.json"
    record = regress.record_command(controller, suite_name, suite.seeds, substrates, baseline)
    files = render(args.name, record)
    there = [args.out / f for f in (*files, baseline) if (args.out / f).exists()]
    if there:
        raise UsageError(f"'{there[0]}' exists: new-controller writes only new files")
    args.store = args.store.resolve()  # the baseline is recorded from the controller's folder
    store, runner = executor(args)
    args.out.mkdir(parents=True, exist_ok=True)
    module = args.out / f"{args.name}.py"
    write_atomic(module, files[module.name])
    try:
        registry.controller_class(f"{module}:{class_name(args.name)}")  # loads as it will run
        with contextlib.chdir(args.out):  # where the baseline's controller and command are found
            regress.record(suite_name, Path(baseline), controller=controller,
                           substrates=substrates, store=store, executor=runner)
    except BaseException:  # a controller without its baseline is not what was asked for
        module.unlink()
        raise
    tests = args.out / f"test_{args.name}.py"
    write_atomic(tests, files[tests.name])
    print(f"wrote {module} (controller {controller}: the bundled rule, where a module with "
          f"more than max_neighbours neighbours stays put), {tests} and {args.out / baseline} "
          f"(the suite '{suite.name}' on {', '.join(substrates)}, seeds 0-{suite.seeds - 1})\n"
          f"in {args.out}: physswarm run light --substrate lattice --controller {controller}, "
          f"and pytest {tests.name}")
    return 0
