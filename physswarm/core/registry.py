"""Controllers are chosen by name, not imported: bundled ones, ``module:Class``, entry points.

A world's ``controller`` key (and ``--controller``) names the module program. Another package
can offer one under the entry-point group ``physswarm.controllers``::

    [project.entry-points."physswarm.controllers"]
    mine = "mypackage.mycontroller:MyController"
"""

from __future__ import annotations

import importlib
from functools import lru_cache
from importlib.metadata import entry_points

from physswarm.core.contract import Controller, ControllerError
from physswarm.core.keys import Key

DEFAULT_CONTROLLER = "turing"
ENTRY_POINT_GROUP = "physswarm.controllers"
#: Controllers shipped with physswarm, by name.
BUNDLED = {
    "turing": "physswarm.controllers.turing:TuringController",
    "baseline": "physswarm.controllers.baseline:LightBaseline",
}
#: What a controller class must offer (`physswarm.core.contract.Controller`).
REQUIRED = ("dormant_steps", "potentials", "revives", "moves", "goes_dormant", "draw_uniform",
            "draw_move_noise")


@lru_cache(maxsize=None)
def controller_class(name: str) -> type[Controller]:
    """The controller class `name` stands for, checked against the contract."""
    path = BUNDLED.get(name)
    if path is None and ":" in name:
        path = name
    if path is None:
        found = {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}
        if name not in found:
            raise ControllerError(
                f"unknown controller: bundled are {', '.join(BUNDLED)}; give module:Class, or a "
                f"name registered under the entry-point group '{ENTRY_POINT_GROUP}'"
                + (f" ({', '.join(sorted(found))})" if found else ""))
        path = found[name].value
    module_name, _, class_name = path.partition(":")
    try:
        cls = getattr(importlib.import_module(module_name), class_name)
    except (ImportError, AttributeError) as exc:
        raise ControllerError(f"cannot load '{path}': {exc}") from None
    _check(cls, path)
    return cls


def _check(cls, path: str) -> None:
    missing = [method for method in REQUIRED if not callable(getattr(cls, method, None))]
    if missing:
        raise ControllerError(f"'{path}' is not a controller: it lacks {', '.join(missing)}")
    keys = getattr(cls, "KEYS", None)
    if not isinstance(keys, dict) or not all(isinstance(k, Key) for k in keys.values()):
        raise ControllerError(f"'{path}' does not declare its world keys (a KEYS dict of Key)")
