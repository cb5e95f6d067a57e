"""The Pymunk world: one dynamic disk per module, static walls, a closed arena.

Bodies are added once, in module order, and never removed, so Pymunk's native body order (the
order `pymunk.batch` reads and writes) is fixed; `Bodies` maps it to module order once. The
solver runs serially (``space.threads`` stays 1), so a run is bit-identical for a seed.
Module rotation is locked (moment of inertia infinite): a robot on a floor that steers by
thrust has no reason to spin, and faces stay where the view expects them. Faces are still
computed in each body's own frame (its angle), so nothing downstream assumes the lock.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pymunk
import pymunk.batch as batch

#: Collision categories: modules collide with everything, walls with modules.
MODULE_TYPE, WALL_TYPE = 1, 2
#: Fraction of an overlap between shapes that Pymunk leaves uncorrected after one unit of time
#: (its own default, 10% corrected per 1/60): how fast contacts settle (`physswarm.substrates.physics.stability`).
COLLISION_BIAS = (1.0 - 0.1) ** 60
#: Overlap Pymunk leaves alone, in module radii (its default, 0.1 units, is a fifth of a disk).
COLLISION_SLOP = 0.005


def arena_bounds(extent: tuple[float, float], radius: float) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) of the closed arena: the lattice's extent, with room for the cells of
    row 1 and column 1 (centres at 0) to sit inside."""
    width, height = extent
    return -radius, -radius, width, height


def build_space(positions: np.ndarray, radius: float, walls: np.ndarray,
                bounds: tuple[float, float, float, float], damping: float,
                iterations: int) -> tuple[pymunk.Space, list[pymunk.Body]]:
    """A space holding one disk per row of `positions`, the wall rectangles and the arena."""
    space = pymunk.Space()
    space.iterations = iterations
    space.collision_slop = COLLISION_SLOP * radius
    space.collision_bias = COLLISION_BIAS
    space.damping = float(np.exp(-damping))  # fraction of velocity kept per unit time
    space.sleep_time_threshold = float("inf")  # no sleeping: native body order stays fixed
    bodies = []
    for x, y in positions:
        body = pymunk.Body(1.0, float("inf"))
        body.position = float(x), float(y)
        shape = pymunk.Circle(body, radius)
        shape.friction = 0.0  # the floor's friction is the damping; disks slide on each other
        shape.elasticity = 0.0
        shape.collision_type = MODULE_TYPE
        space.add(body, shape)
        bodies.append(body)
    static = space.static_body
    for x0, y0, x1, y1 in walls:
        box = pymunk.Poly(static, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        box.friction, box.collision_type = 0.0, WALL_TYPE
        space.add(box)
    edge_radius = 1.0  # thick enough that nothing tunnels out; its inner side is the bound
    x0, y0, x1, y1 = (bounds[0] - edge_radius, bounds[1] - edge_radius,
                      bounds[2] + edge_radius, bounds[3] + edge_radius)
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    for a, b in zip(corners, corners[1:] + corners[:1]):
        edge = pymunk.Segment(static, a, b, edge_radius)
        edge.friction, edge.collision_type = 0.0, WALL_TYPE
        space.add(edge)
    return space, bodies


@lru_cache(maxsize=None)
def _layout(fields) -> tuple[int, list[tuple[int, int]]]:
    """Record stride and the (start, width) of position, velocity, angle (those in `fields`)."""
    layout = batch.get_body_layout(fields)
    kinds = (batch.BodyFields.POSITION, batch.BodyFields.VELOCITY, batch.BodyFields.ANGLE)
    return layout.float_stride, [layout[kind] for kind in kinds if kind in fields]


class Bodies:
    """Batched access to all module bodies, in module order (vectorised, no loop over bodies).

    Bodies are added in module order and never removed, so Pymunk's native order is module
    order; this is checked once here, and the static body's record is skipped.
    """

    _STATE = batch.BodyFields.POSITION | batch.BodyFields.VELOCITY | batch.BodyFields.ANGLE
    _MOTION = batch.BodyFields.POSITION | batch.BodyFields.VELOCITY
    _FORCE = batch.BodyFields.FORCE

    def __init__(self, space: pymunk.Space, bodies: list[pymunk.Body]):
        self.space, self.n = space, len(bodies)
        ids = batch.Buffer()
        batch.get_space_bodies(space, batch.BodyFields.BODY_ID, ids)
        native = np.frombuffer(ids.int_buf(), dtype=np.uintp)
        module_of = {body.id: i for i, body in enumerate(bodies)}
        # the records also hold the static body (walls); it gets no force
        self._records = native.size
        records = [r for r, b in enumerate(native) if int(b) in module_of]
        # the modules' records are consecutive (bodies added at once, in module order), so
        # module order is a slice of the records: reads and writes need no gather
        if ([module_of[int(native[r])] for r in records] != list(range(self.n))
                or records != list(range(records[0], records[0] + self.n))):
            raise RuntimeError("Pymunk's body order does not match the modules")
        self.first_record = records[0]
        self._order = slice(records[0], records[0] + self.n)
        self._buf = batch.Buffer()
        self._force = np.zeros(2 * self._records)
        self.force_buffer = batch.Buffer()  # the force records, set from `_force`
        self.force_buffer.set_float_buf(self._force)
        self.module_force = self._force.reshape(self._records, 2)[self._order]  # a view

    def _records_of(self, fields) -> tuple[np.ndarray, list[tuple[int, int]]]:
        """The modules' records of the given fields, a view of the read buffer (valid until
        the next read), and each field's columns."""
        self._buf.clear()
        batch.get_space_bodies(self.space, fields, self._buf)
        stride, columns = _layout(fields)
        rec = np.frombuffer(self._buf.float_buf(), dtype=np.float64)
        return rec.reshape(self._records, stride)[self._order], columns

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions (n, 2), velocities (n, 2), angles (n,)) in module order, each a
        contiguous copy of its own."""
        rec, columns = self._records_of(self._STATE)
        positions, velocities, angles = (rec[:, start:start + width].copy()
                                         for start, width in columns)
        return positions, velocities, angles[:, 0]

    def motion(self) -> tuple[np.ndarray, np.ndarray]:
        """(positions, velocities): what the thrust control reads every substep, as views of
        one copy (the kernels that read them take strided arrays)."""
        rec, ((p, pw), (v, vw)) = self._records_of(self._MOTION)
        rec = rec.copy()
        return rec[:, p:p + pw], rec[:, v:v + vw]

    def set_forces(self, force: np.ndarray) -> None:
        """Apply `force` (n, 2, module order) for the next substep (Pymunk clears it after)."""
        self.module_force[:] = force
        batch.set_space_bodies(self.space, self._FORCE, self.force_buffer)
