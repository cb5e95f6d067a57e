"""The invariants of a disk run, checked after every control step (`physswarm.core.invariants`)."""

from __future__ import annotations

import numpy as np

from physswarm.core.invariants import TOLERANCE, Checker, Violation, first
from physswarm.substrates.physics.neighbours import Grid
from physswarm.substrates.physics.sensing import rect_distance


class PhysicsChecker(Checker):
    """The invariants on Pymunk disks (`physswarm.substrates.physics.PhysicsSubstrate`)."""

    def check(self, step: int) -> None:
        """Raise `Violation` if an invariant fails after control step `step`."""
        sub = self.sub
        pos, vel = sub.positions, sub.velocities
        self.counted_once(step, {"positions": len(pos), "velocities": len(vel),
                                  "states": len(sub.active), "bodies": len(sub.space.bodies)},
                           sub.moves.moving)
        self.finite(step, {"position": pos, "velocity": vel, "potential": sub.potential})
        contact = sub.geo.contact
        x0, y0, x1, y1 = sub.geo.bounds
        outside = (pos[:, 0] < x0) | (pos[:, 0] > x1) | (pos[:, 1] < y0) | (pos[:, 1] > y1)
        if (bad := first(outside)) is not None:
            raise Violation(step, bad, "inside the arena",
                            f"centre {pos[bad].round(3).tolist()} is outside the arena "
                            f"{[x0, y0, x1, y1]}")
        if len(sub.geo.walls) and (bad := first(rect_distance(pos, sub.geo.walls) == 0)) is not None:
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
            if (bad := first(length > limit)) is not None:
                a, b = bonds.pairs[bad]
                raise Violation(step, int(a), "bond length",
                                f"the bond of modules {a} and {b} is {length[bad] / contact:.3g} "
                                f"diameters long, past its break length "
                                f"{limit / contact:.3g}")
