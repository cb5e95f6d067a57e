"""World keys: what a world file may set, declared once by the part of physswarm that reads it.

The simulator declares its keys in `physswarm.scenario.world`; each controller declares its own in a
``KEYS`` dict. The world schema, `physswarm worlds --keys` and each key's default come from
these declarations alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable


@dataclass(frozen=True)
class Key:
    """One world key: its type, default, allowed range (as text) and the check that enforces it."""

    kind: type | tuple
    default: Any
    allowed: str
    check: Callable[[Any], bool]
    help: str


def any_value(value: Any) -> bool:
    """The check of a key whose type says all (text, booleans)."""
    return True


def one_of(*choices: str) -> Callable[[Any], bool]:
    """The check of a key that names one of `choices`."""
    return lambda value: value in choices
