"""The lattice as a registered substrate: its world keys, how a run is built and checked.

Its keys are the published program's array-order and sweep-history behaviours, each alone or
all with ``compat = "program"``; they have no meaning on disks, which refuse a world that sets
one.
"""

from __future__ import annotations

from physswarm.core.keys import Key, any_value, one_of
from physswarm.core.registry import Backend

#: The world keys only the lattice reads.
KEYS: dict[str, Key] = {
    "compat": Key(str, "none", "'none' or 'program'", one_of("none", "program"),
                  "program: every behaviour of the published program below and in the "
                  "controller's keys, each unless set on its own (lattice only)"),
    "sweep_order": Key(str, "random", "'random' or 'program'", one_of("random", "program"),
                       "modules act one at a time in a fresh random order, or in the program's "
                       "raster sweep: by columns then rows, its four directions by step number "
                       "mod 4 (also the exchange's first-reader order)"),
    "revisit": Key(bool, False, "true or false", any_value,
                   "a module that moves ahead of the sweep acts again when the sweep reaches "
                   "its new cell, as in the program's in-place sweep"),
    "revival": Key(str, "simultaneous", "'simultaneous' or 'sweep'",
                   one_of("simultaneous", "sweep"),
                   "dormant modules revive all at once, or in one in-place sweep in which a "
                   "module revived earlier revives the next (program)"),
    "revival_ignores_first": Key(bool, False, "true or false", any_value,
                                 "module number 1 of the program (the first start cell by "
                                 "columns) does not count as an active neighbour in revival"),
    "potential_on": Key(str, "module", "'module' or 'cell'", one_of("module", "cell"),
                        "a module's potential goes with it, or stays on the cell it was "
                        "computed on (program): a mover reads, and falls dormant by, its new "
                        "cell's value; cells empty at the exchange hold -0"),
    "light_frame": Key(str, "plane", "'plane' or 'program'", one_of("plane", "program"),
                       "light direction in the plane, or in cell-index coordinates with the "
                       "program's face vectors (its west face half length on even rows, its "
                       "east face on odd rows)"),
    "goal_cells": Key(str, "hex", "'hex' or 'program'", one_of("hex", "program"),
                      "the light is reached on the source's cell or any of the six around it "
                      "(hex), or only on the 5 the program's goal test counts: the source's, "
                      "east, west, and straight above and below in cell-index terms (program)"),
}

#: The lattice behaviours `compat = "program"` turns on (the controller's are its
#: ``PROGRAM_COMPAT``).
PROGRAM_COMPAT = {"sweep_order": "program", "revisit": True, "revival": "sweep",
                  "revival_ignores_first": True, "potential_on": "cell", "light_frame": "program",
                  "goal_cells": "program"}


def build(world, controller, rng):
    """The lattice of `world`, its modules driven by `controller`."""
    from physswarm.substrates.lattice.substrate import LatticeSubstrate

    return LatticeSubstrate(world, controller, rng)


def checker(substrate):
    """The invariants of a lattice run (`physswarm.substrates.lattice.checker`)."""
    from physswarm.substrates.lattice.checker import LatticeChecker

    return LatticeChecker(substrate)


BACKEND = Backend(name="lattice", keys=KEYS, exclusive=tuple(KEYS), build=build,
                  checker=checker, films=True, preset=("compat", "program", PROGRAM_COMPAT))
