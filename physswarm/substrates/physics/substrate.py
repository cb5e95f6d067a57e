"""The continuous substrate: one control step of a module controller on Pymunk disks.

A control step runs the phases of `physswarm.core.contract.control_step`, as the lattice does:
dormant random walk, light, token exchange, revival, moves, dormancy, except that the walk is
physical: it is planned in the walk phase, dormant modules walk during the first move round,
and revival is checked at its end. Moves run in
`move_rounds` rounds of ``substeps / move_rounds`` Pymunk substeps. At the start of a round
every module that has not yet had its chance this step competes for one
(`physswarm.substrates.physics.contention`): a module decides when its fresh random draw is the lowest
among the still-undecided modules within two faces (the exclusion distance) and none within
two faces is moving. A module that decides to stay is done at once; a mover blocks its
two-face neighbourhood until it arrives, and every move (with its drive back, if abandoned)
ends with its round. Decisions are taken on the view as it was at the start of the round,
which no module moving at the time can have changed. No module IDs enter any decision:
contention is settled by the draws alone.

Measured finding: on disks the world's guard should be ``guard = "every"`` (the link-aware
guard at every neighbour count). With the program's guard (2-3 neighbours only) a module with
one or four-plus neighbours may leave a spot that only it held together; the lattice forgives
this because its cells re-touch at once, disks do not, and the group splits.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from physswarm.hardware import imperfect as hardware
from physswarm.core.contract import MessageChannel, PerfectChannel, control_step
from physswarm.scenario.layout import start_positions
from physswarm.substrates.physics.backend import KEYS
from physswarm.substrates.physics.contention import neighbour_lists, take_turns
from physswarm.substrates.physics import native
from physswarm.substrates.physics.joints import Bonds
from physswarm.substrates.physics.motion import Drive, Moves
from physswarm.substrates.physics.neighbours import Grid, pairs_near
from physswarm.substrates.physics.sensing import (FaceDirections, Geometry, Sensed, sense,
                                                  sense_light, subview)
from physswarm.substrates.physics.space import Bodies, arena_bounds, build_space
from physswarm.core.snapshot import Scene, Snapshot
from physswarm.core.view import Memory
from physswarm.substrates.physics.stability import settle_substeps
from physswarm.scenario.world import World

#: "Within two faces", in contact distances: on the hex packing exactly the 18 cells at hex
#: distance 1 or 2 (centre distances 1, 1.73, 2; the next ring starts at 2.65).
EXCLUSION = 2.5
#: No modules (no walkers during a substep).
NO_MODULES = np.zeros(0, dtype=np.int64)
#: A module touching the light source's cell or its neighbours' (centre within ~1.05).
REACH_RADIUS = 1.05


def physics_params(params: dict) -> SimpleNamespace:
    """The physics world keys of a world's `params`, by their key names (`backend.KEYS`)."""
    return SimpleNamespace(**{key: params[key] for key in KEYS})


class PhysicsSubstrate:
    """Disk modules, magnetic bonds and walls of one world; `step` runs one control step.

    A `physswarm.core.contract.Substrate`."""

    name = "physics"
    hardware: hardware.Hardware  # set by hardware.fit
    #: Run quiet substeps in compiled code; False runs each in Python (a test compares the
    #: two paths).
    compiled = True

    def __init__(self, world: World, controller, rng: np.random.Generator,
                 layout: tuple[np.ndarray, np.ndarray] | None = None):
        """`layout` = (positions, active) replaces the world's start (tests place modules)."""
        self.world, self.controller = world, controller
        self.channel: MessageChannel = PerfectChannel()
        self.params = prm = physics_params(world.params)
        positions, active = start_positions(world, rng) if layout is None else layout
        positions = np.asarray(positions, float)
        contact = 2.0 * prm.module_radius
        walls = world.wall_rects()
        self.geo = Geometry(contact=contact, touch=prm.touch_distance * contact, latch=prm.latch_distance * contact,
                            exclusion=EXCLUSION * contact, radius=prm.module_radius, walls=walls,
                            bounds=arena_bounds(world.extent, prm.module_radius))
        self.space, bodies = build_space(positions, prm.module_radius, walls, self.geo.bounds,
                                         prm.damping, prm.solver_iterations)
        self.bodies = Bodies(self.space, bodies)
        self.native = native.NativeBodies(self.space, self.bodies.first_record,
                                          self.bodies.force_buffer)
        self.bonds = Bonds(self.space, bodies, prm.bond_stiffness, prm.bond_damping, prm.break_force,
                           rest=contact)
        n = len(positions)
        self.active = np.asarray(active, bool).copy()
        self.moves = Moves(n, Drive(prm.thrust, contact), prm.move_timeout)
        self.potential = np.zeros(n)
        self.light_dir = np.zeros((n, 2))
        self.light_code = np.zeros(n, dtype=np.int8)
        # dormant walk goal this step (nan: none), relative to the pivot it walks round, so
        # that a free module it nudges on the way does not leave it out of touch
        self.walk_target = np.full((n, 2), np.nan)
        self.walk_pivot = np.full(n, -1, dtype=np.int64)  # -1: a step into the open
        self._force = np.zeros((n, 2))  # a substep's thrust, rewritten by every substep
        self.moved = 0  # moves started this step
        self._completed_before = 0  # moves completed before this step
        self.settle = settle_substeps(world.params)  # substeps without thrust ending a step
        self.memory = Memory.of_controller(controller, n)
        self.source = world.cell_centre(*world.light_source) if world.light else None
        self.face_directions = FaceDirections()
        self.scene = Scene(size=world.extent, walls=walls,
                           light=None if self.source is None else tuple(self.source),
                           reach_radius=REACH_RADIUS * contact, radius=prm.module_radius)
        self.sense_bodies()
        self.bonds.add(self.sensed.latchable)
        self.sense_bodies()
        hardware.fit(self, world.params, rng)

    @property
    def n_modules(self) -> int:
        return self.active.size

    # --- sensing ------------------------------------------------------------------------------

    def sense_bodies(self) -> Sensed:
        """Positions, velocities, angles and the face view, read afresh from the bodies."""
        self.positions, self.velocities, self.angles = self.bodies.state()
        self.sensed = sense(self.positions, self.angles, self.active, self.bonds, self.geo,
                            self.moves.moving, self.face_directions)
        return self.sensed

    def view(self, rows: np.ndarray):
        """The current face view of modules `rows` (with the light as last sensed); its channel
        reads the modules' potentials."""
        return subview(self.sensed.view, np.asarray(rows), self.light_dir, self.light_code,
                       self.potential, self.memory)

    # --- one control step ---------------------------------------------------------------------

    def step(self, rng: np.random.Generator) -> None:
        self._completed_before = self.moves.completed
        control_step(self, rng)

    def sense_light(self) -> None:
        self.light_dir, self.light_code = sense_light(self.source, self.positions, self.angles,
                                                      np.flatnonzero(self.active), self.geo)

    def move(self, noise: np.ndarray, dormant: np.ndarray, rng: np.random.Generator) -> None:
        """`move_rounds` rounds of moves; the planned dormant walk runs in the first, after
        which revival is checked."""
        prm = self.params
        walkers = np.flatnonzero(~np.isnan(self.walk_target[:, 0]))
        waiting = self.active & ~self.moves.moving  # who still has this step's chance to move
        self.moved = 0
        per_round = prm.substeps // prm.move_rounds
        fresh = True  # the view was sensed from the bodies as they are now
        for round_ in range(prm.move_rounds):
            if not fresh:
                self.sense_bodies()
            self.bonds.add(self.sensed.latchable)
            self.moved += self._start_moves(waiting, noise, rng)
            settle = self.settle if round_ == prm.move_rounds - 1 else 0
            self.substeps(per_round - settle, walkers)
            # Every move ends with its round: a return still under way stops where it is, in
            # the last round `settle` substeps before its end, so that a control step ends
            # with no module driving into another and the contacts of its last impacts
            # settled. The dormant walk ends with the first round.
            ending = np.flatnonzero(self.moves.moving)
            self.moves.count_cut_short(ending)
            self._settle(ending, self.bodies.state()[0])
            walkers = NO_MODULES
            self.substeps(settle)
            fresh = False
            if round_ == 0 and dormant.size:
                self._revive(dormant)  # senses afresh
                fresh = True

    def fall_dormant(self, sleepers: np.ndarray) -> None:
        """A module going dormant lets go of its bonds and stops its move."""
        self.bonds.release(sleepers)
        self.moves.stop(sleepers)
        self.sense_bodies()

    def fail(self, modules: np.ndarray, release_bonds: bool) -> None:
        """A failed module stops its move and thrusts no more; it lets go of its bonds (an
        inert obstacle) or keeps them (dead weight)."""
        if release_bonds:
            self.bonds.release(modules)
        self.moves.stop(modules)
        self.sense_bodies()

    def walk_dormant(self, dormant: np.ndarray, rng: np.random.Generator) -> None:
        """Each dormant module's walk this step: the slot of the face its controller picks,
        held relative to the neighbour beside that face (if any)."""
        self.walk_target[:] = np.nan
        self.walk_pivot[:] = -1
        if dormant.size == 0:
            return
        picks = self.controller.draw_uniform(rng, self.n_modules)
        faces = self.controller.dormant_steps(self.view(dormant), picks[dormant])
        walkers, faces = dormant[faces >= 0], faces[faces >= 0]
        pivot = self.sensed.pivot[walkers, faces]
        self.walk_pivot[walkers] = pivot
        self.walk_target[walkers] = (self.sensed.slots[walkers, faces]
                                     - np.where(pivot[:, None] >= 0, self.positions[pivot], 0.0))

    def _revive(self, dormant: np.ndarray) -> None:
        """Revival, once the first round has carried the dormant walk out: the lattice walks,
        then revives what touches an active module, then moves. Checked before the walk, a
        module that has just gone dormant would be revived where it stood, still holding
        together the neck it was in (on disks 86% of revivals were within 0.1 diameters of
        where the module went dormant, 5% on the lattice), and groups would hardly split.
        A revived module took no part in this step's exchange (potential 0: it stays put);
        the next round's decisions see it as active."""
        self.sense_bodies()
        revived = dormant[self.controller.revives(self.view(dormant))]
        if revived.size:
            self.active[revived] = True
            self.sense_bodies()

    def _start_moves(self, waiting: np.ndarray, noise: np.ndarray, rng: np.random.Generator
                     ) -> int:
        """Let waiting modules decide, locally one at a time; start the moves. Returns count.

        Every waiting module with no mover within two faces draws a number; one decides when
        its draw is the lowest of the still-undecided ones within two faces. A decision reads
        only the module's view at the start of the round, so each is computed once here, and
        the passes of that local protocol reduce to one scan in draw order (`take_turns`).
        """
        near = self.sensed.near
        starts, others = neighbour_lists(near, self.n_modules)
        eligible = waiting & ~self.moves.moving
        eligible[near[:, 0][self.moves.moving[near[:, 1]]]] = False
        eligible[near[:, 1][self.moves.moving[near[:, 0]]]] = False
        draw = rng.random(self.n_modules)
        rows = np.flatnonzero(eligible)
        wants = np.full(self.n_modules, -1, dtype=np.int64)
        wants[rows] = self.controller.moves(self.view(rows), self.channel, self.potential[rows],
                                            noise[rows])
        decided = take_turns(np.argsort(draw, kind="stable"), starts, others, eligible,
                             wants >= 0)
        waiting[decided] = False
        movers = decided[wants[decided] >= 0]
        if movers.size:
            self.begin_moves(movers, wants[movers])
        return int(movers.size)

    def begin_moves(self, movers: np.ndarray, faces: np.ndarray) -> None:
        """Start the moves of `movers` through the `faces` chosen (candidates: empty, beside an
        occupied face): keep the pivot (and flanker) bonds, release the rest."""
        pivot, flank = self.sensed.pivot[movers, faces], self.sensed.flank[movers, faces]
        keep = np.stack([pivot, flank], axis=1)
        self.bonds.add(np.concatenate([np.stack([movers, pivot], 1),
                                       np.stack([movers, flank], 1)[flank >= 0]]))
        self.bonds.release(movers, keep_partner=keep)
        anchor = self.sensed.anchor[movers, faces]
        self.moves.start(movers, anchor, flank, (flank >= 0) & (anchor == pivot),
                         self.sensed.slots[movers, faces], self.positions)

    def substeps(self, count: int, walkers: np.ndarray = NO_MODULES) -> None:
        """Advance the physics by `count` substeps with no new decisions; `walkers` (dormant
        modules) walk towards their `walk_target` meanwhile. The view is not sensed again.

        With perfect motors (and `compiled`) the substeps in which nothing arrives and no
        bond breaks run in compiled code (`native.run`); the others, and every substep of
        imperfect motors, finish here. Either way gives the same bytes."""
        while count > 0:
            if self.compiled and native.AVAILABLE and self.hardware.exact_motors:
                done, arrived, thrusting, pos = native.run(
                    self.native, count, self.params.dt, self.moves, walkers, self.walk_pivot,
                    self.walk_target, self._force, self.bodies.module_force, self.bonds.pairs,
                    self.bonds.squared_limit)
                count -= done
                if count == 0:
                    return
            else:
                pos, vel = self.bodies.motion()
                arrived, thrusting = self.moves.advance(pos, vel, walkers, self.walk_pivot,
                                                        self.walk_target, self._force)
            self._finish_substep(arrived, thrusting, pos)
            count -= 1

    def _finish_substep(self, arrived: np.ndarray, thrusting: bool, pos: np.ndarray) -> None:
        """The rest of a substep whose motors have run: latch the movers that `arrived`, give
        the thrust, break overloaded bonds, step the space."""
        self._settle(arrived, pos)
        # Pymunk clears every force after a substep, so with no motor running (the settling
        # substeps, a still group) there is nothing to write
        if thrusting:
            self.bodies.set_forces(self.hardware.actuate(self._force))
        self.bonds.break_overloaded(pos)
        self.space.step(self.params.dt)

    def _settle(self, modules: np.ndarray, pos: np.ndarray) -> None:
        """End the moves of `modules` and latch them to every active, still module within
        latch distance (arrived movers latch on arrival)."""
        if modules.size == 0:
            return
        self.moves.stop(modules)
        modules = modules[self.active[modules]]
        self.bonds.add(pairs_near(modules, pos, self.active & ~self.moves.moving, self.geo.latch))

    def _overlap(self, pos: np.ndarray) -> float:
        """Deepest overlap of two modules, in diameters."""
        _, squared = Grid.build(pos, self.geo.contact).pairs_within(self.geo.contact)
        if squared.size == 0:
            return 0.0
        return float((self.geo.contact - np.sqrt(squared.min())) / self.geo.contact)

    # --- what the outside world sees ----------------------------------------------------------

    def contacts(self) -> np.ndarray:
        """(E, 2) active pairs that are bonded or touching."""
        return self.sensed.seen

    def snapshot(self, step: int) -> Snapshot:
        """Module state at the end of control step `step`."""
        return Snapshot(step=step, positions=self.positions.copy(), angles=self.angles.copy(),
                        active=self.active.copy(), potential=self.potential.copy(),
                        light=self.light_code.copy(), contacts=self.contacts(),
                        moves_started=self.moved,
                        moves_completed=self.moves.completed - self._completed_before,
                        failed=self.hardware.failed.copy(),
                        extra={"overlap": self._overlap(self.positions),
                               "moves_abandoned": self.moves.abandoned,
                               "bonds_broken": self.bonds.broken})
