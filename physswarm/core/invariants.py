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


def _first(bad: np.ndarray) -> int | None:
    """Index of the first True in `bad`, None if there is none."""
    hits = np.flatnonzero(bad)
    return int(hits[0]) if hits.size else None


def checker(substrate) -> "PhysicsChecker | LatticeChecker":
    """The checker for `substrate` (as built at the start of a run)."""
    return (PhysicsChecker if substrate.name == "physics" else LatticeChecker)(substrate)


class _Checker:
    def __init__(self, substrate):
        self.sub = substrate
        self.n_modules = substrate.n_modules
        self.failed_before = substrate.hardware.failed.copy()

    def _counted_once(self, step: int, sizes: dict[str, int], moving: np.ndarray | None) -> None:
        active = self.sub.active
        for what, size in sizes.items():
            if size != self.n_modules:
                raise Violation(step, min(size, self.n_modules), "counted once",
                                f"{size} {what} for the {self.n_modules} modules of the start")
        if moving is not None and (bad := _first(moving & ~active)) is not None:
            raise Violation(step, bad, "counted once", "dormant and moving at once")
        failed = self.sub.hardware.failed
        if (bad := _first(failed & active)) is not None:
            raise Violation(step, bad, "counted once", "failed and active at once")
        if (bad := _first(self.failed_before & ~failed)) is not None:
            raise Violation(step, bad, "failed for good", "a failed module works again")
        self.failed_before = failed.copy()

    def _finite(self, step: int, arrays: dict[str, np.ndarray]) -> None:
        for what, values in arrays.items():
            rows = values.reshape(len(values), -1)
            if (bad := _first(~np.isfinite(rows).all(axis=1))) is not None:
                raise Violation(step, bad, "finite state", f"{what} {rows[bad].tolist()}")


class PhysicsChecker(_Checker):
    """The invariants on Pymunk disks (`physswarm.substrates.physics.PhysicsSubstrate`)."""

    def check(self, step: int) -> None:
        """Raise `Violation` if an invariant fails after control step `step`."""
        from physswarm.substrates.physics.neighbours import Grid
        from physswarm.substrates.physics.sensing import rect_distance

        sub = self.sub
        pos, vel = sub.positions, sub.velocities
        self._counted_once(step, {"positions": len(pos), "velocities": len(vel),
                                  "states": len(sub.active), "bodies": len(sub.space.bodies)},
                           sub.moves.moving)
        self._finite(step, {"position": pos, "velocity": vel, "potential": sub.potential})
        contact = sub.geo.contact
        x0, y0, x1, y1 = sub.geo.bounds
        outside = (pos[:, 0] < x0) | (pos[:, 0] > x1) | (pos[:, 1] < y0) | (pos[:, 1] > y1)
        if (bad := _first(outside)) is not None:
            raise Violation(step, bad, "inside the arena",
                            f"centre {pos[bad].round(3).tolist()} is outside the arena "
                            f"{[x0, y0, x1, y1]}")
        if len(sub.geo.walls) and (bad := _first(rect_distance(pos, sub.geo.walls) == 0)) is not None:
            raise Violation(step, bad, "outside the walls",
                            f"centre {pos[bad].round(3).tolist()} is inside a wall")
        pairs, squared = Grid.build(pos, contact).pairs_within(contact)
        if pairs.size:
            deepest = int(np.argmin(squared))
            depth = (contact - np.sqrt(squared[deepest])) / contact
            if depth > TOLERANCE:
                a, b = pairs[deepest]
                raise Violation(step, int(a), "overlap",
                                f"modules {a} and {b} overlap by {depth:.3g} diameters "
                                f"(at most {TOLERANCE:g} allowed)")
        bonds = sub.bonds
        if bonds.pairs.size:
            length = np.linalg.norm(pos[bonds.pairs[:, 0]] - pos[bonds.pairs[:, 1]], axis=1)
            limit = bonds.rest + bonds.break_force / bonds.stiffness
            if (bad := _first(length > limit)) is not None:
                a, b = bonds.pairs[bad]
                raise Violation(step, int(a), "bond length",
                                f"the bond of modules {a} and {b} is {length[bad] / contact:.3g} "
                                f"diameters long, past its break length "
                                f"{limit / contact:.3g}")


class LatticeChecker(_Checker):
    """The invariants on the hex lattice (`physswarm.substrates.lattice.substrate.LatticeSubstrate`)."""

    def __init__(self, substrate):
        super().__init__(substrate)
        self.cell_before = substrate.cell.copy()

    def check(self, step: int) -> None:
        """Raise `Violation` if an invariant fails after control step `step`."""
        sub = self.sub
        cell = sub.cell
        if (bad := _first(self.failed_before & (cell != self.cell_before))) is not None:
            raise Violation(step, bad, "failed for good",
                            f"failed in cell {self.cell_before[bad]}, now in cell {cell[bad]}")
        self.cell_before = cell.copy()
        self._counted_once(step, {"cells": len(cell), "states": len(sub.active)}, None)
        self._finite(step, {"potential": sub.potential})
        if (bad := _first((cell < 0) | (cell >= sub.grid.size))) is not None:
            raise Violation(step, bad, "inside the arena", f"cell {cell[bad]} is not on the grid")
        if (bad := _first(sub.wall[cell])) is not None:
            raise Violation(step, bad, "outside the walls", f"on wall cell {cell[bad]}")
        if (bad := _first(sub.occupant[cell] != np.arange(cell.size))) is not None:
            raise Violation(step, bad, "overlap",
                            f"cell {cell[bad]} is held by module {sub.occupant[cell[bad]]}")
        held = np.flatnonzero(sub.occupant >= 0)
        if held.size != cell.size:
            stale = held[~np.isin(held, cell)][0]
            module = int(sub.occupant[stale])
            raise Violation(step, module, "counted once",
                            f"cell {stale} still holds it, which is at cell {cell[module]}")
