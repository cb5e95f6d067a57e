"""The invariants of a lattice run, checked after every control step (`physswarm.core.invariants`)."""

from __future__ import annotations

import numpy as np

from physswarm.core.invariants import Checker, Violation, first


class LatticeChecker(Checker):
    """The invariants on the hex lattice (`physswarm.substrates.lattice.substrate.LatticeSubstrate`)."""

    def __init__(self, substrate):
        super().__init__(substrate)
        self.cell_before = substrate.cell.copy()

    def check(self, step: int) -> None:
        """Raise `Violation` if an invariant fails after control step `step`."""
        sub = self.sub
        cell = sub.cell
        if (bad := first(self.failed_before & (cell != self.cell_before))) is not None:
            raise Violation(step, bad, "failed for good",
                            f"failed in cell {self.cell_before[bad]}, now in cell {cell[bad]}")
        self.cell_before = cell.copy()
        self.counted_once(step, {"cells": len(cell), "states": len(sub.active)}, None)
        self.finite(step, {"potential": sub.potential})
        if (bad := first((cell < 0) | (cell >= sub.grid.size))) is not None:
            raise Violation(step, bad, "inside the arena", f"cell {cell[bad]} is not on the grid")
        if (bad := first(sub.wall[cell])) is not None:
            raise Violation(step, bad, "outside the walls", f"on wall cell {cell[bad]}")
        if (bad := first(sub.occupant[cell] != np.arange(cell.size))) is not None:
            raise Violation(step, bad, "overlap",
                            f"cell {cell[bad]} is held by module {sub.occupant[cell[bad]]}")
        held = np.flatnonzero(sub.occupant >= 0)
        if held.size != cell.size:
            stale = held[~np.isin(held, cell)][0]
            module = int(sub.occupant[stale])
            raise Violation(step, module, "counted once",
                            f"cell {stale} still holds it, which is at cell {cell[module]}")
