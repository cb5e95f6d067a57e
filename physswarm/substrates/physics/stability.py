"""Which physics keys the substrate can simulate: checked when a world is validated.

Pymunk (Chipmunk) advances every substep of length ``dt`` by symplectic Euler: forces and
impulses change the velocities, damped by the floor's factor ``a = exp(-damping * dt)``, then
the new velocities move the bodies at the start of the next substep (so full thrust gives a
top speed of thrust dt / (1 - a), a little above thrust / damping); a contact is found only
once that move has made two disks overlap, and Pymunk then corrects a fraction
``1 - COLLISION_BIAS**dt`` of the overlap per substep (`physswarm.substrates.physics.space`). Five limits follow (lengths in diameters, module mass 1):

1. Bonds. Chipmunk applies a bond's spring as an explicit impulse. For a mode of angular
   frequency w, the step maps (x, v) by a 2 x 2 matrix of determinant a and trace
   1 + a - (w dt)^2, stable if and only if (w dt)^2 < 2 (1 + a). In a hex cluster of bonded
   modules the fastest mode (neighbours in antiphase) has w^2 = 6 bond_stiffness. The bond's
   own damping only helps (Chipmunk applies it pair by pair, as an exact exponential of the
   pair's motion) and is left out, so the limit holds for any bond_damping.
2. Tunnelling. At its top speed a module must move less than its radius
   in a substep: two disks meeting head on would otherwise be found more than a diameter
   into each other, past the point where the contact pushes them apart, not through.
3. Settling. The moves of a step's last round end `settle_substeps` before it does, so that
   the step ends with its contacts settled. When the thrust stops, two modules may still
   close on each other at twice the top speed, a bond may ring (stretched by a full thrust's
   pull, up to 2 thrust / bond_stiffness, or latched just then at latch_distance; swinging at
   sqrt(2 bond_stiffness) for a pair of unit masses), and a module that pushed a neighbour
   has closed up to thrust * dt^2 on it. A coasting or ringing module can strike in any
   substep after, as deep as its speed carries it in one substep. The coasting speed decays
   by a per substep, the ringing by exp(-(2 bond_damping + damping) dt / 2) (none when that
   rate reaches the swing's), and Pymunk corrects all of an overlap but its slop s, so one of
   start depth d (a substep's travel at the speed the thrust left) is at most
   s + (d - s) max(decay, COLLISION_BIAS^dt)^(k - 1) after k substeps: k must bring each
   within the tolerance of the invariants (`physswarm.core.invariants.TOLERANCE`), and a round
   must be longer than k.
4. The start. Start cells are one unit apart; disks of radius r latch to (and so see) a
   neighbour there only if one unit is within the latch distance, latch_distance * 2r.
5. Loops. A bond pulls its pair to contact, one diameter. Four modules in contact round a
   loop (a rhombus of side one diameter less the overlap the invariants allow, TOLERANCE)
   have diagonals p and q with p^2 + q^2 = 4 (1 - TOLERANCE)^2 diameters^2, so the longer is
   at least sqrt(2) (1 - TOLERANCE), the diagonal of a square; a latch distance below that
   latches at most one diagonal. One that reaches it latches both across a square: the two
   bonds can never rest together, and the loop holds them loaded, pressing its sides into
   overlap, until a nudge snaps it into a rhombus, in any substep, a step's last too (found
   by the light case with latch_distance = 1.5: a square of modules 1, 2, 3 and 6 with both
   diagonals bonded, 0.064 diameters of overlap at the end of step 37 of seed 2; with
   latch_distance 1.35 and 1.4 no run of seeds 0-2 broke an invariant in 200 steps, with
   1.45 two of three did, with 1.5 seven of nine). A larger loop's diagonals are longer.
   The limit holds whatever the stiffness, the damping and the break force (a loaded
   diagonal breaks only once stretched past break_force / bond_stiffness, after its snap).

`problem` names the first limit a world's keys break, in one line naming them and saying how
far they may go. How close the limits are to where runs start to fail is measured by
tests/benchmarks/bench_stability.py (figures in docs/explanation/stability.md).
"""

from __future__ import annotations

import math

#: Largest angular frequency, squared, of a hex cluster of bonds per unit of bond stiffness
#: (the dynamical matrix sum over the 6 neighbours of (1 - cos q.a) a a^T peaks at 6).
HEX_MODE = 6.0


def floor_factor(params: dict) -> float:
    """The fraction of a module's velocity the floor leaves it after one substep."""
    return math.exp(-params["damping"] * params["dt"])


def max_bond_stiffness(params: dict) -> float:
    """Limit 1: the stiffest bond the integrator holds at this dt and damping."""
    return 2 * (1 + floor_factor(params)) / (HEX_MODE * params["dt"] ** 2)


def top_speed(params: dict) -> float:
    """The speed full thrust drives a module to against the floor's friction."""
    return params["thrust"] * params["dt"] / -math.expm1(-params["damping"] * params["dt"])


def max_top_speed(params: dict) -> float:
    """Limit 2: the largest top speed that moves a module less than its radius in a substep."""
    return params["module_radius"] / params["dt"]


def settle_substeps(params: dict) -> int:
    """Limit 3: how many substeps with no thrust end a control step."""
    from physswarm.substrates.physics.space import COLLISION_BIAS

    contact = 2 * params["module_radius"]
    dt, thrust, stiffness = params["dt"], params["thrust"], params["bond_stiffness"]
    corrected = COLLISION_BIAS ** dt
    coast = 2 * top_speed(params) * dt / contact
    settle = max(_substeps_to_decay(coast, max(floor_factor(params), corrected)),
                 _substeps_to_decay(thrust * dt ** 2 / contact, corrected))
    ring_rate = (2 * params["bond_damping"] + params["damping"]) / 2
    swing = math.sqrt(2 * stiffness)
    if ring_rate < swing:
        stretch = max(2 * thrust / stiffness, (params["latch_distance"] - 1) * contact)
        ring = swing * stretch * dt / contact
        settle = max(settle, _substeps_to_decay(ring, max(math.exp(-ring_rate * dt), corrected)))
    return settle


def _substeps_to_decay(start: float, factor: float) -> int:
    """Substeps for a strike `start` deep (diameters), shrinking by `factor` each down to
    Pymunk's slop, to come within the tolerance."""
    from physswarm.core.invariants import TOLERANCE
    from physswarm.substrates.physics.space import COLLISION_SLOP

    slop = COLLISION_SLOP / 2  # in diameters
    if start <= TOLERANCE:
        return 0
    # + 1: the strike's own substep, whose contact Pymunk finds after it has moved the bodies
    return 1 + math.ceil(math.log((TOLERANCE - slop) / (start - slop)) / math.log(factor))


def max_latch_distance() -> float:
    """Limit 5: the latch distances below this latch at most one diagonal of a loop of four."""
    from physswarm.core.invariants import TOLERANCE

    return math.sqrt(2) * (1 - TOLERANCE)


def min_radius(params: dict) -> float:
    """Limit 4: the smallest module radius whose latch distance reaches the next start cell."""
    return 1 / (2 * params["latch_distance"])


def problem(params: dict) -> str | None:
    """The first limit the physics keys of `params` break, in one line; None if none."""
    p = params
    cannot = "cannot be simulated stably"
    if p["module_radius"] < (least := min_radius(p)):
        return (f"world keys 'module_radius' = {p['module_radius']:g} and 'latch_distance' = "
                f"{p['latch_distance']:g} cannot be sensed: start cells one unit apart are "
                f"{1 / (2 * p['module_radius']):.3g} diameters apart, beyond the latch "
                f"distance, so no module would latch to or see a neighbour; module_radius must "
                f"be at least {least:.4g}")
    if p["latch_distance"] >= (most := max_latch_distance()):
        return (f"world key 'latch_distance' = {p['latch_distance']:g} cannot be simulated "
                f"stably: at that distance both diagonals of a square of four modules latch, "
                f"and the two bonds, which cannot rest together, press the modules into each "
                f"other; latch_distance must be below sqrt(2) x (1 - the invariants' overlap "
                f"tolerance) = {most:.5g}")
    if p["bond_stiffness"] > (most := max_bond_stiffness(p)):
        return (f"world keys 'bond_stiffness' = {p['bond_stiffness']:g} and 'dt' = {p['dt']:g} "
                f"{cannot}: a hex cluster's bonds oscillate at sqrt({HEX_MODE:g} x "
                f"bond_stiffness) = {math.sqrt(HEX_MODE * p['bond_stiffness']):.3g} radians per "
                f"unit time, faster than the integrator follows; at dt = {p['dt']:g} and "
                f"damping = {p['damping']:g} bond_stiffness must be at most {most:.4g}")
    if (speed := top_speed(p)) >= (most := max_top_speed(p)):
        return (f"world keys 'thrust' = {p['thrust']:g}, 'damping' = {p['damping']:g} and 'dt' = "
                f"{p['dt']:g} {cannot}: at its top speed, thrust x dt / (1 - exp(-damping x "
                f"dt)) = {speed:.3g}, a module moves more than its radius in a substep and can "
                f"pass through another; at dt = {p['dt']:g} that speed must be below {most:.4g}")
    per_round = p["substeps"] // p["move_rounds"]
    if (settle := settle_substeps(p)) >= per_round:
        return (f"world keys 'substeps' = {p['substeps']} and 'move_rounds' = "
                f"{p['move_rounds']} leave no time to move: with thrust = {p['thrust']:g}, "
                f"damping = {p['damping']:g} and bond_damping = {p['bond_damping']:g} the "
                f"contacts take {settle} substeps to settle at the end of a step, and its last "
                f"round has {per_round}")
    return None
