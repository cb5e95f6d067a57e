"""Compiled kernels: `njit`, numba's, with caches that processes can share safely.

numba names each function it compiles after its qualified name, its argument types and a
number from a counter that every process starts at 1. A process that loads kernels cached by
two other processes, or caches its own beside ones another process cached, can then meet two
different functions under one name, and calls get bound to the wrong one (numba issue 10486:
seen here as a corrupted bond table, a KeyError in `Bonds.remove`, after the sensing kernels
changed while the bond kernels' caches stayed). So every process, and every child forked from
one, starts its counter at a random point of a wide range, and no two share names. The numbers
are in symbol names only: no result depends on them.
"""

from __future__ import annotations

import itertools
import os
import secrets

import numba
from numba.core.bytecode import FunctionIdentity

njit = numba.njit


def _fresh_counter() -> None:
    FunctionIdentity._unique_ids = itertools.count((secrets.randbits(40) << 16) + 1)


_fresh_counter()
os.register_at_fork(after_in_child=_fresh_counter)
