"""Kernel caches that processes can share: every process numbers numba's functions from its
own random point (`physswarm.core.jit`), so that kernels cached by different processes never
meet under one symbol name."""

from __future__ import annotations

import os
import subprocess
import sys

from numba.core.bytecode import FunctionIdentity

import physswarm.core.jit  # noqa: F401  (what every module with a kernel imports)

FIRST_NUMBER = ("import physswarm.core.jit; from numba.core.bytecode import FunctionIdentity; "
                "print(next(FunctionIdentity._unique_ids))")


def test_two_processes_number_their_functions_apart():
    numbers = {int(subprocess.run([sys.executable, "-c", FIRST_NUMBER], capture_output=True,
                                  text=True, check=True).stdout) for _ in range(3)}
    assert len(numbers) == 3 and min(numbers) > 1 << 16


def test_a_forked_child_numbers_apart_from_its_parent():
    read, write = os.pipe()
    child = os.fork()
    if child == 0:  # the child: its next number, to the parent
        os.write(write, str(next(FunctionIdentity._unique_ids)).encode())
        os._exit(0)
    os.close(write)
    os.waitpid(child, 0)
    theirs = int(os.read(read, 64))
    mine = next(FunctionIdentity._unique_ids)
    assert abs(theirs - mine) > 1000
