"""physswarm: Ishida's Turing-pattern swarm controller on a hex lattice and on Pymunk disks."""

from pathlib import Path

__version__ = "0.1.0"

# In a checkout, `controllers/` and `worlds/` sit beside this package, and an install maps them
# into it (physswarm.controllers, physswarm.worlds). `python -m physswarm` run from the
# checkout's root imports the package from the checkout, so let it find them there too.
_checkout = Path(__file__).resolve().parent.parent
if (_checkout / "pyproject.toml").is_file() and (_checkout / "worlds" / "__init__.py").is_file():
    __path__.append(str(_checkout))
