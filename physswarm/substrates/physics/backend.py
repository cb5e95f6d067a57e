"""The disks as a registered substrate: their world keys, the checks on them, how a run is built.

Lengths are in module diameters, mass 1 per module. The lattice ignores these keys.
"""

from __future__ import annotations

from physswarm.core.keys import Key
from physswarm.core.registry import Backend
from physswarm.substrates.physics import stability

#: The world keys the disks read.
KEYS: dict[str, Key] = {
    "module_radius": Key((int, float), 0.5, "0.3 <= value <= 0.5, >= 1 / (2 latch_distance)",
                         lambda v: 0.3 <= v <= 0.5,
                         "radius of a disk module (0.5: neighbours touch at one cell's spacing)"),
    "damping": Key((int, float), 4.0, "0.01 <= value <= 50, top speed x dt < module_radius",
                   lambda v: 0.01 <= v <= 50,
                   "floor friction: linear velocity damping rate, per unit time"),
    "thrust": Key((int, float), 16.0, "0 < value <= 100", lambda v: 0 < v <= 100,
                  "largest thrust a module's motor exerts (module mass 1)"),
    "dt": Key((int, float), 0.04, "0.001 <= value <= 0.1", lambda v: 0.001 <= v <= 0.1,
              "length of one Pymunk substep"),
    "substeps": Key(int, 60, "integer 1..2000, a multiple of move_rounds",
                    lambda v: 1 <= v <= 2000, "Pymunk substeps per control step"),
    "move_rounds": Key(int, 2, "integer 1..50 dividing substeps", lambda v: 1 <= v <= 50,
                       "move rounds per control step (movers in a round are 2 faces apart)"),
    "move_timeout": Key(int, 22, "integer 1..2000, below substeps / move_rounds",
                        lambda v: 1 <= v <= 2000,
                        "substeps a move may take to arrive; then it drives back until the round ends"),
    # with one solver pass a bonded pair in contact (two constraints on one line) was found
    # overlapping beyond the invariants' 5% at the end of a step (2 of 12 seeds of a small
    # cluster, none with 2 passes or more): found by tests/test_properties.py. The results
    # need no more than a few (docs/explanation/physics-settings.md measures 3 to 20), and each
    # pass costs a share of Pymunk's step, so the default is twice the least that holds
    "solver_iterations": Key(int, 4, "integer 2..200", lambda v: 2 <= v <= 200,
                             "Pymunk solver iterations per substep"),
    "bond_stiffness": Key((int, float), 200.0,
                          "0 < value <= 10000, 6 value dt^2 < 2 (1 + exp(-damping dt))",
                          lambda v: 0 < v <= 10000,
                          "spring constant of a magnetic bond (force per diameter of stretch)"),
    "bond_damping": Key((int, float), 10.0, "0 <= value <= 1000", lambda v: 0 <= v <= 1000,
                        "damping of a magnetic bond"),
    "break_force": Key((int, float), 120.0, "0 < value <= 100000", lambda v: 0 < v <= 100000,
                       "a bond whose spring load exceeds this force breaks"),
    "latch_distance": Key((int, float), 1.3, "1 <= value < sqrt(2) x 0.95 = 1.3435",
                          lambda v: 1 <= v <= 1.5,
                          "active modules this close (centre distance, diameters) latch together"),
    "touch_distance": Key((int, float), 1.05, "1 <= value <= latch_distance",
                          lambda v: 1 <= v <= 1.5,
                          "centre distance within which a module is seen on a face"),
}


def problem(params: dict) -> str | None:
    """The first of the physics keys' cross-checks that `params` break, in one line naming
    the key; None if none: the time a round has, the sensing and latching distances, a bond's
    fresh load, then the integrator's limits (`stability`)."""
    p = params
    if p["substeps"] % p["move_rounds"]:
        return (f"world key 'move_rounds' = {p['move_rounds']} is out of range: "
                f"it must divide substeps = {p['substeps']}")
    if p["move_timeout"] >= p["substeps"] // p["move_rounds"]:
        return (f"world key 'move_timeout' = {p['move_timeout']} is out of range: "
                f"must be below substeps / move_rounds = "
                f"{p['substeps'] // p['move_rounds']} (time to drive back)")
    if p["touch_distance"] > p["latch_distance"]:
        return (f"world key 'touch_distance' = {p['touch_distance']} is out of range: "
                f"must be at most latch_distance = {p['latch_distance']}")
    fresh_load = p["bond_stiffness"] * (p["latch_distance"] - 1) * 2 * p["module_radius"]
    if p["break_force"] <= fresh_load:
        return (f"world key 'break_force' = {p['break_force']} is out of range: "
                f"must exceed the load of a bond latched at latch_distance "
                f"(bond_stiffness x stretch = {fresh_load:g})")
    return stability.problem(p)


def build(world, controller, rng):
    """The disks of `world`, driven by `controller`."""
    from physswarm.substrates.physics.substrate import PhysicsSubstrate

    return PhysicsSubstrate(world, controller, rng)


def checker(substrate):
    """The invariants of a disk run (`physswarm.substrates.physics.checker`)."""
    from physswarm.substrates.physics.checker import PhysicsChecker

    return PhysicsChecker(substrate)


# disks cost about ten lattice modules a step (a guess that orders a batch's runs)
BACKEND = Backend(name="physics", keys=KEYS, problem=problem, build=build, checker=checker,
                  films=True, cost=10.0)
