"""physswarm: Ishida's Turing-pattern swarm controller on a hex lattice and on Pymunk disks.

What a user may import from here (each loads on first use, so ``import physswarm`` stays
light)::

    >>> import physswarm
    >>> world = physswarm.load_world("light", ["R=2", "width=30", "height=30", "start=[20,15]",
    ...                                         "light_source=[5,15]"])
    >>> result = physswarm.run(world, substrate="lattice", seed=0, steps=20, progress=False)
    >>> result.summary["steps_run"], result.summary["modules_initial"]
    (20, 17)
    >>> sorted(physswarm.known_substrates())
    ['lattice', 'physics', 'program']

Batches go through a `Store` and an `Executor` (`sweep`, `validate`, `regress_check`,
`compare`); the registries (`controller_class`, `substrate`) find controllers and substrates
by name.
"""

from importlib import import_module
from pathlib import Path

__version__ = "0.1.0"

#: Public name -> (module, attribute).
_PUBLIC = {
    "World": ("physswarm.scenario.world", "World"),
    "WorldError": ("physswarm.scenario.world", "WorldError"),
    "load_world": ("physswarm.scenario.world", "load"),
    "world_schema": ("physswarm.scenario.world", "schema"),
    "run": ("physswarm.runner.run", "run"),
    "RunResult": ("physswarm.runner.run", "RunResult"),
    "controller_class": ("physswarm.core.registry", "controller_class"),
    "substrate": ("physswarm.core.registry", "substrate"),
    "known_substrates": ("physswarm.core.registry", "known_substrates"),
    "Backend": ("physswarm.core.registry", "Backend"),
    "Key": ("physswarm.core.keys", "Key"),
    "FaceView": ("physswarm.core.view", "FaceView"),
    "Store": ("physswarm.batch.store", "Store"),
    "RunKey": ("physswarm.batch.store", "RunKey"),
    "Executor": ("physswarm.batch.executor", "Executor"),
    "execute": ("physswarm.batch.executor", "execute"),
    "sweep": ("physswarm.batch.sweep", "sweep"),
    "plan": ("physswarm.batch.sweep", "plan"),
    "Battery": ("physswarm.analysis.validate", "Battery"),
    "validate": ("physswarm.analysis.validate", "run_battery"),
    "evaluate": ("physswarm.analysis.validate", "evaluate"),
    "regress_record": ("physswarm.analysis.regress", "record"),
    "regress_check": ("physswarm.analysis.regress", "check"),
    "compare": ("physswarm.analysis.compare", "compare"),
}
__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    if name not in _PUBLIC:
        raise AttributeError(f"module 'physswarm' has no attribute '{name}'")
    module, attribute = _PUBLIC[name]
    return getattr(import_module(module), attribute)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


# In a checkout, `controllers/` and `worlds/` sit beside this package, and an install maps them
# into it (physswarm.controllers, physswarm.worlds). `python -m physswarm` run from the
# checkout's root imports the package from the checkout, so let it find them there too.
_checkout = Path(__file__).resolve().parent.parent
if (_checkout / "pyproject.toml").is_file() and (_checkout / "worlds" / "__init__.py").is_file():
    __path__.append(str(_checkout))
