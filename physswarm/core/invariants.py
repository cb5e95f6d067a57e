"""Invariants of a run, checked after every control step (``physswarm run --check``).

What must hold at the end of every control step, on either substrate:

- finite state: positions, velocities and potentials are finite numbers;
- inside the arena: every module's centre is inside the closed arena (lattice: every module
  on a cell of the grid);
- outside the walls: no centre is inside a wall (lattice: no module on a wall cell);
- overlap: no two disks overlap (lattice: no two modules share a cell);
- bond length: no bond is stretched past its break length (the length at which its spring
  load reaches ``break_force``);
- counted once: every module is in exactly one state (active and still, active and moving,
  dormant, failed), and the swarm has as many modules (and bodies) as it started with;
- failed for good: a failed module never becomes active again (lattice: never leaves its
  cell; disks: never thrusts, though others may push it).

Disks are soft at contact (Pymunk resolves an overlap over a few substeps), so two disks may
overlap by up to `TOLERANCE` of a diameter.
A violation raises `Violation`, whose message is one line naming the step, the module and the
invariant.
"""

from __future__ import annotations

import numpy as np

#: Overlap of two disks allowed at the end of a control step, in diameters.
TOLERANCE = 0.05


class Violation(Exception):
    """An invariant that does not hold at the end of a control step."""

    def __init__(self, step: int, module: int, invariant: str, detail: str):
        self.step, self.module, self.invariant, self.detail = step, module, invariant, detail
        super().__init__(f"invariant '{invariant}' violated at step {step}, module {module}: "
                         f"{detail}")


def first(bad: np.ndarray) -> int | None:
    """Index of the first True in `bad`, None if there is none."""
    hits = np.flatnonzero(bad)
    return int(hits[0]) if hits.size else None


class Checker:
    """What every substrate's checker shares: the counts and the finite state. A substrate's
    own checker (its `physswarm.core.registry.Backend.checker`) adds its geometry's."""


    def __init__(self, substrate):
        self.sub = substrate
        self.n_modules = substrate.n_modules
        self.failed_before = substrate.hardware.failed.copy()

    def counted_once(self, step: int, sizes: dict[str, int], moving: np.ndarray | None) -> None:
        active = self.sub.active
        for what, size in sizes.items():
            if size != self.n_modules:
                raise Violation(step, min(size, self.n_modules), "counted once",
                                f"{size} {what} for the {self.n_modules} modules of the start")
        if moving is not None and (bad := first(moving & ~active)) is not None:
            raise Violation(step, bad, "counted once", "dormant and moving at once")
        failed = self.sub.hardware.failed
        if (bad := first(failed & active)) is not None:
            raise Violation(step, bad, "counted once", "failed and active at once")
        if (bad := first(self.failed_before & ~failed)) is not None:
            raise Violation(step, bad, "failed for good", "a failed module works again")
        self.failed_before = failed.copy()

    def finite(self, step: int, arrays: dict[str, np.ndarray]) -> None:
        for what, values in arrays.items():
            rows = values.reshape(len(values), -1)
            if (bad := first(~np.isfinite(rows).all(axis=1))) is not None:
                raise Violation(step, bad, "finite state", f"{what} {rows[bad].tolist()}")
