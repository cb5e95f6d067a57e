"""Substeps with no Python between them: Chipmunk's step and pymunk's batched body reads and
force writes, called from compiled code.

Every substep reads the bodies, runs the motors, checks the bonds and steps the space: four
calls from Python, each of which costs more than Chipmunk's own work on a small group. Most
substeps change nothing that needs Python (no mover arrives, no bond breaks), so `run` loops
over them in one compiled call, and returns at the first substep that does: the substrate
finishes that one in Python, where bonds (Pymunk objects) are made and removed. The compiled
loop makes the very calls `pymunk.Space.step` and `pymunk.batch` make (``cpSpaceStep``,
``cpSpaceEachBody`` with pymunk's batched iterators), on the same data in the same order, so
a run gives the same bytes either way.

pymunk's C functions are reached through their addresses in its cffi library (ctypes
prototypes, which compiled code can call); the layout of its batch arrays is read from the
library's own declarations, never assumed.
"""

from __future__ import annotations

import ctypes
import time
from typing import NamedTuple

import numba
import numpy as np
import pymunk
import pymunk._chipmunk as chipmunk
import pymunk.batch as batch
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from physswarm.core.jit import njit
from physswarm.substrates.physics.joints import stretched_beyond
from physswarm.substrates.physics.motion import Moves, _advance

_ffi, _lib = chipmunk.ffi, chipmunk.lib
_STEP = ctypes.CFUNCTYPE(None, ctypes.c_size_t, ctypes.c_double)
CLOCK_MONOTONIC = getattr(time, "CLOCK_MONOTONIC", 1)
_EACH = ctypes.CFUNCTYPE(None, ctypes.c_size_t, ctypes.c_size_t, ctypes.c_size_t)


def _address(pointer) -> int:
    return int(_ffi.cast("uintptr_t", pointer))


def _function(name: str, prototype):
    return prototype(_address(_ffi.addressof(_lib, name)))


#: cpSpaceStep(space, dt) and cpSpaceEachBody(space, function, data), callable when compiled
space_step = _function("cpSpaceStep", _STEP)
each_body = _function("cpSpaceEachBody", _EACH)


_CLOCK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_int, ctypes.c_size_t)


def _monotonic_clock():
    """(clock_gettime(CLOCK_MONOTONIC, timespec) from the C library, callable when compiled,
    whether there is one): the benchmark's clock for Chipmunk's own steps. Where the C
    library has none, a stand-in that is never called (the steps are not timed)."""
    try:
        address = ctypes.cast(ctypes.CDLL(None).clock_gettime, ctypes.c_void_p).value
    except (OSError, AttributeError):
        return _CLOCK(lambda clock, stamp: 0), False
    return _CLOCK(address), True


_clock, CAN_TIME = _monotonic_clock()


#: The loop reads pymunk's batch arrays as {int num; int max; double *arr} with 8-byte pointers,
#: and needs numba's compiler: elsewhere (or with NUMBA_DISABLE_JIT) every substep runs in Python.
AVAILABLE = (_ffi.sizeof("void *") == 8 and _ffi.sizeof("int") == 4
             and [(name, field.type.cname) for name, field in _ffi.typeof("pmFloatArray").fields]
             == [("num", "int"), ("max", "int"), ("arr", "double *")]
             and not numba.config.DISABLE_JIT)


class Handles(NamedTuple):
    """Addresses and layout the compiled loop needs, as integers."""

    space: int
    get_records: int  # pymunk's iterator that appends a body's fields to a batch array
    set_records: int  # ... and the one that sets them from it
    read_data: int  # pmBatchedData: position and velocity, into `read_floats`
    read_floats: int  # pmFloatArray {num, max, arr}
    force_data: int  # pmBatchedData: force, from `force_floats` (the records of `force`)
    force_floats: int
    num_at: int  # byte offsets in a pmFloatArray
    arr_at: int
    first: int  # the modules' first record
    stride: int  # floats per read record
    position_at: int  # column of x in a read record
    velocity_at: int


class NativeBodies:
    """What `run` needs of a space's bodies: the handles, and the objects behind them kept
    alive (cffi frees what nothing references)."""

    _MOTION = batch.BodyFields.POSITION | batch.BodyFields.VELOCITY

    def __init__(self, space: pymunk.Space, first_record: int, force_buffer: batch.Buffer):
        #: seconds spent in Chipmunk's steps of the compiled loop, counted while `timed` (and
        #: `CAN_TIME`)
        self.stepping = np.zeros(1)
        self.timed = False
        self._stamp = np.zeros(2, dtype=np.int64)  # a timespec the clock writes
        self._read = batch.Buffer()
        self._data = []
        read = self._batched(self._MOTION, self._read)
        force = self._batched(batch.BodyFields.FORCE, force_buffer)
        layout = batch.get_body_layout(self._MOTION)
        self.handles = Handles(
            space=_address(space._space),
            get_records=_address(_ffi.addressof(_lib, "pmSpaceBodyGetIteratorFuncBatched")),
            set_records=_address(_ffi.addressof(_lib, "pmSpaceBodySetIteratorFuncBatched")),
            read_data=read, read_floats=_address(self._read._float_arr),
            force_data=force, force_floats=_address(force_buffer._float_arr),
            num_at=_ffi.offsetof("pmFloatArray", "num"),
            arr_at=_ffi.offsetof("pmFloatArray", "arr"),
            first=first_record, stride=layout.float_stride,
            position_at=layout[batch.BodyFields.POSITION][0],
            velocity_at=layout[batch.BodyFields.VELOCITY][0])
        self.space = space  # its cpSpace lives as long as this

    def _batched(self, fields, buffer: batch.Buffer) -> int:
        data = _ffi.new("pmBatchedData *")
        data.fields = fields.value
        data.floatArray, data.intArray = buffer._float_arr, buffer._int_arr
        self._data.append((data, buffer))
        return _address(data)


@intrinsic
def _pointer(typingctx, address):
    """The integer `address` as a void pointer (for `numba.carray`)."""
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)
    return types.voidptr(address), codegen


@njit(cache=True)
def _int32_at(address):
    return numba.carray(_pointer(address), 1, np.int32)


@njit(cache=True)
def _read_records(each, h):
    """Every body's position and velocity records, as pymunk.batch.get_space_bodies reads
    them (a view of the batch array, valid until the next read)."""
    _int32_at(h.read_floats + h.num_at)[0] = 0
    each(h.space, h.get_records, h.read_data)
    num = _int32_at(h.read_floats + h.num_at)[0]
    arr = numba.carray(_pointer(h.read_floats + h.arr_at), 1, np.uint64)[0]
    return numba.carray(_pointer(arr), num, np.float64).reshape((num // h.stride, h.stride))


@njit(cache=True)
def _write_forces(each, h):
    """pymunk.batch.set_space_bodies of the force records."""
    num = _int32_at(h.force_floats + h.num_at)
    kept = num[0]
    num[0] = 0
    each(h.space, h.set_records, h.force_data)
    num[0] = kept


@njit(cache=True)
def _seconds(clock, stamp):
    clock(CLOCK_MONOTONIC, stamp.ctypes.data)
    return stamp[0] + 1e-9 * stamp[1]


@njit(cache=True)
def _timed_step(step, h, dt, clock, stamp, stepping):
    """Chipmunk's step, its time added to stepping[0] (when a clock is given)."""
    start = _seconds(clock, stamp)
    step(h.space, dt)
    stepping[0] += _seconds(clock, stamp) - start


@njit(cache=True)
def _run(count, step, each, h, dt, moving, anchor, flank, between, goal, home, returning,
         elapsed, walkers, walk_pivot, walk_target, force, module_force, thrust, contact,
         timeout, pairs, squared_limit, clock, timed, stamp, stepping):
    """`run`, compiled: (substeps done, and of the next one: arrived, thrusting, positions),
    and the moves completed and abandoned."""
    completed = abandoned = 0
    n = moving.size
    for k in range(count):
        records = _read_records(each, h)[h.first:h.first + n]
        pos = records[:, h.position_at:h.position_at + 2]
        vel = records[:, h.velocity_at:h.velocity_at + 2]
        there, done, gave_up, thrusting = _advance(
            moving, anchor, flank, between, goal, home, returning, elapsed, pos, vel, walkers,
            walk_pivot, walk_target, force, thrust, contact, timeout)
        completed += done
        abandoned += gave_up
        if there.size or stretched_beyond(pairs, pos, squared_limit).any():
            return k, there, thrusting, pos.copy(), completed, abandoned
        if thrusting:
            module_force[:] = force
            _write_forces(each, h)
        if timed:
            _timed_step(step, h, dt, clock, stamp, stepping)
        else:
            step(h.space, dt)
    return count, np.zeros(0, np.int64), False, np.zeros((0, 2)), completed, abandoned


def run(native: NativeBodies, count: int, dt: float, moves: Moves, walkers: np.ndarray,
        walk_pivot: np.ndarray, walk_target: np.ndarray, force: np.ndarray,
        module_force: np.ndarray, pairs: np.ndarray, squared_limit: float):
    """Up to `count` substeps of the moves in progress (`Moves.advance`) with `force` (n, 2)
    given as it is (perfect motors) through `module_force`, its rows of the force records;
    stops at the first substep in which a mover arrives or a bond in `pairs` is stretched
    beyond the square root of `squared_limit`, after its motors have run and before anything
    else. Returns (substeps done, arrived, thrusting, positions): the last three of the
    substep not done, if one is left."""
    drive = moves.drive
    done, there, thrusting, pos, completed, abandoned = _run(
        count, space_step, each_body, native.handles, dt, moves.moving, moves.anchor,
        moves.flank, moves.between, moves.goal, moves.home, moves.returning, moves.elapsed,
        walkers, walk_pivot, walk_target, force, module_force, drive.thrust, drive.contact,
        moves.timeout, pairs, squared_limit, _clock, native.timed and CAN_TIME, native._stamp,
        native.stepping)
    moves.completed += completed
    moves.abandoned += abandoned
    return done, there, thrusting, pos
