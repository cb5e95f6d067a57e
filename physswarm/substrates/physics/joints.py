"""Magnetic bonds: springs at contact distance between active modules, made and broken here.

A bond is a Pymunk damped spring of rest length one diameter between two module centres: it
holds touching modules together yet yields (the compliance a flanked move squeezes through).
Pymunk never breaks a constraint, so breaking is done here: a bond whose spring load
(stiffness x stretch) exceeds the breaking force is removed. Bonds are kept as a sorted table
of module pairs (i < j); constraints are added and removed in table order, so the solver sees
the same sequence in every run.
"""

from __future__ import annotations

import numpy as np
import pymunk

from physswarm.core.jit import njit


def member(values: np.ndarray, sorted_keys: np.ndarray) -> np.ndarray:
    """Elementwise: is each value in the sorted key array?"""
    if sorted_keys.size == 0:
        return np.zeros(np.shape(values), dtype=bool)
    at = np.minimum(np.searchsorted(sorted_keys, values), sorted_keys.size - 1)
    return sorted_keys[at] == values


class Bonds:
    """The set of magnetic bonds between modules."""

    def __init__(self, space: pymunk.Space, bodies: list[pymunk.Body], stiffness: float,
                 damping: float, break_force: float, rest: float):
        self.space, self.bodies = space, bodies
        self.stiffness, self.damping = stiffness, damping
        self.break_force, self.rest = break_force, rest
        limit = rest + break_force / stiffness  # a bond's length at the breaking load
        self.squared_limit = limit * limit
        self.n = len(bodies)
        self.pairs = np.zeros((0, 2), dtype=np.int64)
        self.keys = np.zeros(0, dtype=np.int64)  # sorted pair keys i * n + j of the bonds
        self._spring_of: dict[int, pymunk.DampedSpring] = {}  # by key
        self.broken = 0  # bonds broken by load, over the run

    def has(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Elementwise: are modules a and b bonded?"""
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        return member(lo * self.n + hi, self.keys)

    def add(self, pairs: np.ndarray) -> None:
        """Latch the given module pairs (any order; pairs already bonded are skipped)."""
        if len(pairs) == 0:
            return
        keys = _new_keys(np.asarray(pairs, dtype=np.int64), self.n, self.keys)
        if keys.size == 0:
            return
        bodies, n = self.bodies, self.n
        springs = [pymunk.DampedSpring(bodies[key // n], bodies[key % n], (0, 0), (0, 0),
                                       self.rest, self.stiffness, self.damping)
                   for key in keys.tolist()]
        self.space.add(*springs)
        self._spring_of.update(zip(keys.tolist(), springs))
        self.keys, self.pairs = _merged(self.keys, keys, n)

    def remove(self, mask: np.ndarray) -> int:
        """Unlatch the bonds where `mask` (over `pairs`) is True; returns how many."""
        gone = self.keys[mask]
        if gone.size:
            self.space.remove(*[self._spring_of.pop(k) for k in gone.tolist()])
            self.pairs, self.keys = self.pairs[~mask], self.keys[~mask]
        return int(gone.size)

    def release(self, modules: np.ndarray, keep_partner: np.ndarray | None = None) -> int:
        """Unlatch every bond of `modules`, except bonds to their `keep_partner` rows.

        `keep_partner` is (len(modules), k) of partners whose bond stays (-1: none).
        """
        if self.pairs.size == 0 or len(modules) == 0:
            return 0
        involved = np.zeros(self.n, dtype=bool)
        involved[modules] = True
        touches = involved[self.pairs[:, 0]] | involved[self.pairs[:, 1]]
        if keep_partner is not None:
            keep_keys = []
            for col in np.asarray(keep_partner).reshape(len(modules), -1).T:
                ok = col >= 0
                lo = np.minimum(modules[ok], col[ok])
                hi = np.maximum(modules[ok], col[ok])
                keep_keys.append(lo * self.n + hi)
            touches &= ~member(self.keys, np.sort(np.concatenate(keep_keys)))
        return self.remove(touches)

    def break_overloaded(self, positions: np.ndarray) -> int:
        """Remove bonds whose load exceeds the breaking force; returns how many broke."""
        if self.pairs.size == 0:
            return 0
        over = stretched_beyond(self.pairs, positions, self.squared_limit)
        if not over.any():
            return 0
        broke = self.remove(over)
        self.broken += broke
        return broke


@njit(cache=True)
def stretched_beyond(pairs, positions, squared_limit):
    """Which pairs are farther apart than the square root of `squared_limit`. Runs every
    substep over every bond, so it is one compiled loop with no square roots."""
    over = np.zeros(pairs.shape[0], dtype=np.bool_)
    for k in range(pairs.shape[0]):
        dx = positions[pairs[k, 0], 0] - positions[pairs[k, 1], 0]
        dy = positions[pairs[k, 0], 1] - positions[pairs[k, 1], 1]
        over[k] = dx * dx + dy * dy > squared_limit
    return over


@njit(cache=True, inline="always")
def sorted_has(sorted_keys, key):
    """Is `key` among the sorted `sorted_keys`? (`member` for one key, in compiled code.)"""
    at = np.searchsorted(sorted_keys, key)
    return at < sorted_keys.size and sorted_keys[at] == key


@njit(cache=True)
def _new_keys(pairs, n, keys):
    """The sorted, distinct keys min * n + max of `pairs` that the sorted `keys` lack: what
    `Bonds.add` latches (called at every arrival, mostly with nothing new)."""
    found = np.empty(pairs.shape[0], dtype=np.int64)
    count = 0
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        key = min(a, b) * n + max(a, b)
        if sorted_has(keys, key):
            continue
        found[count] = key
        count += 1
    return np.unique(found[:count])


@njit(cache=True)
def _merged(keys, new, n):
    """The sorted `keys` with the sorted `new` ones (none of them among `keys`) merged in, and
    the module pairs (key // n, key % n) of the result: the bond table after `Bonds.add`."""
    merged = np.empty(keys.size + new.size, dtype=np.int64)
    i = j = 0
    for k in range(merged.size):
        if j == new.size or (i < keys.size and keys[i] < new[j]):
            merged[k] = keys[i]
            i += 1
        else:
            merged[k] = new[j]
            j += 1
    pairs = np.empty((merged.size, 2), dtype=np.int64)
    for k in range(merged.size):
        pairs[k, 0], pairs[k, 1] = merged[k] // n, merged[k] % n
    return merged, pairs
