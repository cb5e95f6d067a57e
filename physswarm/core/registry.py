"""Controllers and substrates are chosen by name, not imported: bundled ones, ``module:Name``
(from the installed packages or the current folder), entry points; a controller also as
``path/to/file.py:Class``.

A world's ``controller`` key (and ``--controller``) names the module program; ``--substrate``
names where the modules live. Another package can offer either under an entry-point group::

    [project.entry-points."physswarm.controllers"]
    mine = "mypackage.mycontroller:MyController"

    [project.entry-points."physswarm.substrates"]
    mine = "mypackage.mysubstrate:BACKEND"

A substrate is a `Backend` record. The registry imports what a name stands for only when it
is asked for, so the layers below the substrates never import them: they ask here.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import sys
from dataclasses import dataclass, field
from functools import lru_cache
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, Callable

from physswarm.core.contract import Controller, ControllerError
from physswarm.core.keys import Key

DEFAULT_CONTROLLER = "turing"
ENTRY_POINT_GROUP = "physswarm.controllers"


def _bundled(package: str, attribute: str, default: str) -> dict[str, str]:
    """Name -> ``module:attribute`` of every module of `package` (the default first, then by
    name). Found, not listed, so that adding one changes no file another run executes."""
    names = sorted(m.name for m in pkgutil.iter_modules(
        importlib.util.find_spec(package).submodule_search_locations))
    return {name: f"{package}.{name}:{attribute}"
            for name in sorted(names, key=lambda n: (n != default, n))}


#: Controllers shipped with physswarm, by name: each module of `physswarm.controllers` (the
#: repository's controllers/), its controller class named by its ``CONTROLLER``.
BUNDLED = _bundled("physswarm.controllers", "CONTROLLER", DEFAULT_CONTROLLER)
#: What a controller class must offer (`physswarm.core.contract.Controller`).
REQUIRED = ("dormant_steps", "potentials", "revives", "moves", "goes_dormant", "draw_uniform",
            "draw_move_noise")


@lru_cache(maxsize=None)
def controller_class(name: str) -> type[Controller]:
    """The controller class `name` stands for, checked against the contract."""
    path = _path(name, BUNDLED, ENTRY_POINT_GROUP, "controller", ControllerError)
    cls = _load(path, ControllerError, files=True)
    _check(cls, path)
    return cls


def controller_label(name: str) -> str:
    """What runs of controller `name` (a world's ``controller`` value) are labelled by: its
    class's ``name``, unless that is missing or another class's bundled name (a subclass that
    kept its parent's), where `name` itself tells it apart."""
    label = getattr(controller_class(name), "name", None)
    if (not isinstance(label, str) or not label
            or (label in BUNDLED and controller_class(label) is not controller_class(name))):
        return name
    return label


def _path(name: str, bundled: dict[str, str], group: str, what: str, error: type) -> str:
    """The ``module:Name`` that `name` stands for: bundled, given as such, or an entry point."""
    if name in bundled:
        return bundled[name]
    if ":" in name:
        return name
    found = {ep.name: ep for ep in entry_points(group=group)}
    if name not in found:
        raise error(f"unknown {what}: bundled are {', '.join(bundled)}; give module:"
                    f"{'Class' if what == 'controller' else 'NAME'}, or a name registered under "
                    f"the entry-point group '{group}'"
                    + (f" ({', '.join(sorted(found))})" if found else ""))
    return found[name].value


def _load(path: str, error: type, files: bool = False):
    """What ``module:Name`` (or, with `files`, ``path/to/file.py:Name``) names."""
    module_name, _, attribute = path.rpartition(":")
    is_file = files and module_name.endswith(".py")
    if not attribute.isidentifier() or not (
            is_file or all(part.isidentifier() for part in module_name.split("."))):
        raise error(f"cannot load '{path}': give "
                    + ("module:Class or path/to/file.py:Class" if files else "module:NAME"))
    hint = ", or give path/to/file.py:Class" if files else ""
    module = (_from_file(path, module_name, error) if is_file
              else _import(path, module_name, error, hint))
    if not hasattr(module, attribute):
        classes = sorted(k for k, v in vars(module).items()
                         if isinstance(v, type) and v.__module__ == module.__name__)
        raise error(f"cannot load '{path}': module '{module.__name__}' has no '{attribute}'"
                    + (f" (its classes: {', '.join(classes)})" if 0 < len(classes) <= 8 else ""))
    return getattr(module, attribute)


def _on_path(folder: Path) -> None:
    # Deliberate: a plug-in's folder stays on sys.path for the rest of the process, so that
    # its own imports (lazy ones too) and the run key's closure (importlib.util.find_spec)
    # find the helpers beside it; appended last, so it shadows no installed module.
    if str(folder) not in sys.path:
        sys.path.append(str(folder))


def _import(path: str, module_name: str, error: type, hint: str):
    """Import `module_name` from the installed packages or, failing that, the current folder."""
    if importlib.util.find_spec(module_name.partition(".")[0]) is None:  # only then, so that
        _on_path(Path.cwd())  # a bundled controller's or substrate's imports are as they were
    try:
        return importlib.import_module(module_name)
    # the plug-in's own code failed too (sys.exit() included): name it, without a traceback
    except (Exception, SystemExit) as exc:
        missing = getattr(exc, "name", None) if isinstance(exc, ModuleNotFoundError) else None
        if missing and f"{module_name}.".startswith(f"{missing}."):  # it, not one it imports
            raise error(f"cannot load '{path}': no module '{missing}' in the current folder "
                        f"({Path.cwd()}) or the installed packages; check the name{hint}"
                        ) from None
        raise error(f"cannot load '{path}': importing '{module_name}' raised "
                    f"{type(exc).__name__}: {exc}") from None


def _from_file(path: str, file: str, error: type):
    """The module of a .py file, in sys.modules under its file's stem (so that the closure and
    another process find its source by that name) with its folder on sys.path."""
    source = Path(file).resolve()
    if not source.is_file():
        raise error(f"cannot load '{path}': no file {source}")
    name = source.stem
    if not name.isidentifier():
        raise error(f"cannot load '{path}': '{source.name}' is not a module name; rename it")
    loaded = sys.modules.get(name)
    # another module by that name (imported, or installed) must not be shadowed
    other = getattr(loaded, "__spec__", None) if loaded else importlib.util.find_spec(name)
    origin = getattr(other, "origin", None)
    if (loaded or other) and (origin is None or Path(origin).resolve() != source):
        raise error(f"cannot load '{path}': the module name '{name}' is taken by "
                    f"{origin or 'a built-in'}; rename the file")
    if loaded:
        return loaded
    _on_path(source.parent)
    spec = importlib.util.spec_from_file_location(name, source)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    # the plug-in's own code failed (sys.exit() included): name it, without a traceback
    except (Exception, SystemExit) as exc:
        del sys.modules[name]
        raise error(f"cannot load '{path}': importing {source} raised "
                    f"{type(exc).__name__}: {exc}") from None
    return module


def _check(cls, path: str) -> None:
    missing = [method for method in REQUIRED if not callable(getattr(cls, method, None))]
    if missing:
        raise ControllerError(f"'{path}' is not a controller: it lacks {', '.join(missing)}")
    keys = getattr(cls, "KEYS", None)
    if not isinstance(keys, dict) or not all(isinstance(k, Key) for k in keys.values()):
        raise ControllerError(f"'{path}' does not declare its world keys (a KEYS dict of Key)")
    for name, key in keys.items():
        if (problem := _key_problem(key)) is not None:
            raise ControllerError(f"'{path}' declares world key '{name}' {problem}")
    for parent in cls.__mro__[1:]:  # the parent's methods read its keys: a subclass keeps them
        lost = [key for key in getattr(parent, "KEYS", None) or {} if key not in keys]
        if lost:
            raise ControllerError(f"'{path}' declares KEYS without its parent "
                                  f"{parent.__name__}'s ({', '.join(lost)}): merge them, "
                                  f"KEYS = {{**{parent.__name__}.KEYS, ...}}")


def _key_problem(key: Key) -> str | None:
    """What is wrong with a declared key, in a few words: a default of another type than
    its own, or one its own check refuses (or raises on)."""
    kinds = key.kind if isinstance(key.kind, tuple) else (key.kind,)
    if not all(isinstance(kind, type) for kind in kinds) or not callable(key.check):
        return "without a type or a check"
    if not isinstance(key.default, kinds) or (isinstance(key.default, bool)
                                               and bool not in kinds):
        return f"with a default {key.default!r} that is not of its type"
    try:
        accepted = key.check(key.default)
    except Exception as exc:
        return f"whose check raised {type(exc).__name__}: {exc} on its default"
    return None if accepted else f"with a default {key.default!r} its own check refuses"


class SubstrateError(ValueError):
    """A substrate that cannot be found or is not a `Backend`; the message names it."""


DEFAULT_SUBSTRATE = "physics"
SUBSTRATE_GROUP = "physswarm.substrates"
#: Substrates shipped with physswarm, by name: each package of `physswarm.substrates`, its
#: `Backend` the ``BACKEND`` of its ``backend`` module; the default first, then by name (the
#: order in which their keys join the world schema, and so of ``params`` in every summary.json).
BUNDLED_SUBSTRATES = {name: path.replace(":BACKEND", ".backend:BACKEND") for name, path in
                      _bundled("physswarm.substrates", "BACKEND", DEFAULT_SUBSTRATE).items()}


def _no_problem(params: dict) -> str | None:
    return None


@dataclass(frozen=True)
class Backend:
    """A substrate backend: what a registry name stands for.

    A simulated substrate has `build` (``build(world, controller, rng)`` gives a
    `physswarm.core.contract.Substrate`, which `physswarm.runner` steps); one that runs
    elsewhere (the published program, on Node.js) has `execute` (``execute(run_key)`` gives
    what `physswarm.batch.executor.execute_key` does) and, if its runs need a file (the
    program's text, part of their key), `takes_file`.
    """

    name: str
    #: The world keys this substrate reads and no other part does (declared here alone).
    keys: dict[str, Key] = field(default_factory=dict)
    #: Cross-checks of its keys on a world's resolved params: one line naming the keys, or None.
    problem: Callable[[dict], str | None] = _no_problem
    #: Keys only this substrate has a meaning for: another substrate refuses a world that
    #: sets one away from its default.
    exclusive: tuple[str, ...] = ()
    #: (key, value, behaviours): that key at that value turns on these behaviours (and the
    #: controller's ``PROGRAM_COMPAT``), each unless the world sets it on its own.
    preset: tuple[str, Any, dict] | None = None
    build: Callable[..., Any] | None = None
    execute: Callable[..., Any] | None = None
    takes_file: bool = False
    #: ``check_plan(file, [(world, overrides), ...])`` refuses, before anything runs, a batch
    #: it cannot run (a `physswarm.scenario.world.WorldError` naming why).
    check_plan: Callable[..., None] | None = None
    #: ``checker(substrate)`` gives the invariant checker (``.check(step)``) of a built run.
    checker: Callable[[Any], Any] | None = None
    #: Can its runs be filmed (it gives snapshots with positions)?
    films: bool = False
    #: A rough cost per module and step, relative to the lattice's: only the order in which a
    #: batch starts its runs follows from it, never a result.
    cost: float = 1.0
    #: Non-Python files its runs execute (a driver script), for the code in their key.
    data_files: tuple[str, ...] = ()


@lru_cache(maxsize=None)
def substrate(name: str) -> Backend:
    """The substrate backend `name` stands for (bundled, ``module:NAME`` or an entry point)."""
    path = _path(name, BUNDLED_SUBSTRATES, SUBSTRATE_GROUP, "substrate", SubstrateError)
    backend = _load(path, SubstrateError)
    if not isinstance(backend, Backend):
        raise SubstrateError(f"'{path}' is not a substrate (a physswarm.core.registry.Backend)")
    if backend.name != name and name in BUNDLED_SUBSTRATES:
        raise SubstrateError(f"'{path}' names itself '{backend.name}', not '{name}'")
    return backend


@lru_cache(maxsize=None)
def substrate_module(name: str) -> str:
    """The module that defines the backend `name` stands for (its runs' code starts there)."""
    return _path(name, BUNDLED_SUBSTRATES, SUBSTRATE_GROUP, "substrate",
                 SubstrateError).rpartition(":")[0]


@lru_cache(maxsize=None)
def known_substrates() -> tuple[str, ...]:
    """The substrates a world may be run on without naming a module: bundled and entry points."""
    return (*BUNDLED_SUBSTRATES, *sorted(ep.name for ep in entry_points(group=SUBSTRATE_GROUP)
                                         if ep.name not in BUNDLED_SUBSTRATES))


def simulated_substrates() -> tuple[str, ...]:
    """The known substrates that physswarm steps itself (those with `Backend.build`)."""
    return tuple(name for name in known_substrates() if substrate(name).build is not None)


def run_params(params: dict, substrate_name: str) -> dict:
    """`params` without the keys that only other bundled substrates read: what a run on a
    bundled substrate is a function of, and so what its key and summary hold (a change of
    another substrate's defaults leaves its runs in the store). A substrate from outside the
    package may read any key, so its runs keep them all."""
    if substrate_name not in BUNDLED_SUBSTRATES:
        return dict(params)
    foreign = {key for name in BUNDLED_SUBSTRATES if name != substrate_name
               for key in substrate(name).keys}
    return {key: value for key, value in params.items() if key not in foreign}
