"""What a disk module senses: the per-face view from contacts, and the light.

Faces are fixed in each body's frame: face k points at body angle + 60k degrees and covers the
60-degree sector around it. A module within the touch distance (or bonded to it) is seen on the
face whose sector holds its bearing. Two modules can fall in one sector of a deformed packing;
the one nearer the face's middle keeps it and the other moves to its second-nearest face if that
is free (else it is not seen this round, as a real sector sensor would see only one).

A face with no module on it offers a *slot*: the place one diameter from the module that also
touches the neighbour(s) beside the face: for a face with one occupied side face, the point
touching the module and that pivot neighbour; for a flanked face (both sides occupied), the
point touching both flankers, which is the module's mirror image across them (one diameter away
on the lattice, where flankers are always 120 degrees apart; nearer on disks, where they may be
up to 180 degrees apart). A slot overlapped by another module (the module itself excepted: it
leaves its place), a wall or the arena edge "does not fit": the face is `blocked`, so the
controller never picks it.

One exception, a property of disks: a flanked slot that does not fit because of another module
(the hole of a ring of four or five disks, which no disk fits in and which the lattice cannot
have) offers an active module a *gap-closing* slot instead: the point on the way to it where
the mover first touches that module. The flankers, bonded to the mover, yield as it squeezes
in, and the ring gains a contact across it. The slot is held relative to the module it
touches (`anchor`). A dormant module has no bonds to squeeze with: for it the face stays
blocked.
A slot nearer the module than a mover's arrival distance is where it already is: no move.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physswarm.core import light as lightlib
from physswarm.core.geometry import NEXT_FACE, SQRT3_2
from physswarm.core.jit import njit
from physswarm.substrates.physics.joints import sorted_has
from physswarm.substrates.physics.motion import ARRIVAL
from physswarm.substrates.physics.neighbours import Grid, _any_within, _first_contact
from physswarm.core.view import (FACES, LIGHT_LIT, LIGHT_NONE, LIGHT_SHADOWED, FaceView, Memory,
                                  memory_rows, routed_view)

SECTOR = np.pi / 3.0
#: A slot fits if no other module centre is closer than this fraction of a contact distance.
SLOT_CLEARANCE = 0.9


@dataclass(frozen=True)
class Geometry:
    """Sizes the sensors work with, in world units."""

    contact: float  # centre distance of touching modules (one diameter)
    touch: float  # a module this close is seen on a face
    latch: float  # active modules this close latch together
    exclusion: float  # "within two faces": a mover blocks module starts this close
    radius: float
    walls: np.ndarray  # (k, 4) wall rectangles
    bounds: tuple[float, float, float, float]  # closed arena (x0, y0, x1, y1)


@dataclass(frozen=True)
class Sensed:
    """One reading of the whole swarm: the view of every module and what the substrate needs
    to act on it (slot positions, touching pairs, the two-face neighbourhood)."""

    view: FaceView  # rows = all modules
    slots: np.ndarray  # (n, 6, 2) world position of each face's slot
    seen: np.ndarray  # (E, 2) active pairs i < j that see each other (touching or bonded)
    latchable: np.ndarray  # (L, 2) active pairs within latch distance, i < j
    near: np.ndarray  # (K, 2) pairs within the exclusion distance, i < j (`Grid` order)
    pivot: np.ndarray  # (n, 6) active neighbour on a face beside each face (face k-1 first; -1)
    flank: np.ndarray  # (n, 6) the one on face k+1 where both beside face k are occupied (-1)
    anchor: np.ndarray  # (n, 6) module each slot is held relative to: the pivot, or for a
    # gap-closing slot the module it touches (-1: none)


@njit(cache=True)
def see_each_other(neighbour, seen_keys, n):
    """(n, 6): do the neighbours on faces k and k + 1 see each other (their pair key
    i * n + j, i < j, is among the sorted `seen_keys`)?"""
    linked = np.zeros(neighbour.shape, dtype=np.bool_)
    for i in range(neighbour.shape[0]):
        for k in range(6):
            a, b = neighbour[i, k], neighbour[i, NEXT_FACE[k]]
            if a >= 0 and b >= 0:
                linked[i, k] = sorted_has(seen_keys, min(a, b) * n + max(a, b))
    return linked


@njit(cache=True)
def place_on_faces(observer, other, bearing, n):
    """(n, 6) module seen on each face (-1: none) from directed contacts (`bearing` in the
    observer's frame). Each contact goes to the face whose sector holds its bearing; of two on
    one face the one nearer the face's middle keeps it (the first listed on a tie), and the
    other takes its second-nearest face if no contact holds that one."""
    on_face = np.full((n, 6), -1, dtype=np.int64)
    miss_of = np.full((n, 6), np.inf)
    face = np.empty(observer.size, dtype=np.int64)
    miss = np.empty(observer.size)
    for k in range(observer.size):
        face[k] = np.int64(np.round(bearing[k] / SECTOR)) % 6
        miss[k] = (bearing[k] - face[k] * SECTOR + np.pi) % (2 * np.pi) - np.pi
        i = observer[k]
        if abs(miss[k]) < miss_of[i, face[k]]:
            miss_of[i, face[k]] = abs(miss[k])
            on_face[i, face[k]] = other[k]
    taken = on_face >= 0
    second_of = np.full((n, 6), np.inf)
    for k in range(observer.size):
        i = observer[k]
        if on_face[i, face[k]] == other[k]:
            continue
        second = (face[k] + (1 if miss[k] >= 0 else -1)) % 6
        off = SECTOR - abs(miss[k])
        if not taken[i, second] and off < second_of[i, second]:
            second_of[i, second] = off
            on_face[i, second] = other[k]
    return on_face


@njit(cache=True, inline="always")
def _rect_gap(x, y, rect):
    """Distance from the point (x, y) to the rectangle (x0, y0, x1, y1) (0 inside it)."""
    dx = max(max(rect[0] - x, 0.0), x - rect[2])
    dy = max(max(rect[1] - y, 0.0), y - rect[3])
    return np.hypot(dx, dy)


@njit(cache=True)
def rect_distance(points, rects):
    """(n,) distance from each point to the nearest rectangle (inf if there are none)."""
    out = np.full(points.shape[0], np.inf)
    for i in range(points.shape[0]):
        for w in range(rects.shape[0]):
            out[i] = min(out[i], _rect_gap(points[i, 0], points[i, 1], rects[w]))
    return out


@njit(cache=True)
def far_intersection(ax, ay, bx, by, awayx, awayy, c):
    """Point at distance c from both a and b (on the side away from `away`); where a and b are
    more than 2c apart, the nearest such point: their midpoint."""
    midx, midy = 0.5 * (ax + bx), 0.5 * (ay + by)
    abx, aby = bx - ax, by - ay
    half = 0.5 * np.sqrt(abx * abx + aby * aby)
    length = max(2 * half, 1e-12)
    normalx, normaly = -aby / length, abx / length
    height = np.sqrt(max(c * c - half * half, 0.0))
    side = np.sign((midx - awayx) * normalx + (midy - awayy) * normaly)
    if side == 0:
        side = 1.0
    return midx + side * height * normalx, midy + side * height * normaly


@njit(cache=True)
def empty_face_slots(positions, face_dir, neighbour, contact):
    """The slots of the empty faces (see the module's docstring), one row per empty face in
    row-major order: (module, face, slot (m, 2), pivot, flanker), with every face's pivot (the
    neighbour on face k-1, else on face k+1; -1) and flanker (the one on face k+1 when both
    are occupied; -1). `face_dir` (n, 6, 2) are the faces' directions. One compiled
    pass: a sensing builds these for every module."""
    n = neighbour.shape[0]
    pivot = np.full((n, 6), -1, dtype=np.int64)
    flank = np.full((n, 6), -1, dtype=np.int64)
    m = 0
    for i in range(n):
        for k in range(6):
            left, right = neighbour[i, (k + 5) % 6], neighbour[i, (k + 1) % 6]
            pivot[i, k] = left if left >= 0 else right
            if left >= 0 and right >= 0:
                flank[i, k] = right
            m += neighbour[i, k] < 0
    mod, face = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    piv, flk = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    out = np.empty((m, 2))
    q = 0
    for i in range(n):
        x, y = positions[i, 0], positions[i, 1]
        for k in range(6):
            if neighbour[i, k] >= 0:
                continue
            a, b = pivot[i, k], flank[i, k]
            mod[q], face[q], piv[q], flk[q] = i, k, a, b
            if b >= 0:  # touching both flankers, on the side away from the module
                out[q, 0], out[q, 1] = far_intersection(positions[a, 0], positions[a, 1],
                                                        positions[b, 0], positions[b, 1],
                                                        x, y, contact)
            elif a >= 0:  # touching the module and its pivot, on the face's side
                back = 2 * contact
                out[q, 0], out[q, 1] = far_intersection(
                    x, y, positions[a, 0], positions[a, 1], x - back * face_dir[i, k, 0],
                    y - back * face_dir[i, k, 1], contact)
            else:  # no neighbour beside the face: straight out
                out[q, 0] = x + contact * face_dir[i, k, 0]
                out[q, 1] = y + contact * face_dir[i, k, 1]
            q += 1
    return mod, face, out, piv, flk, pivot, flank


class FaceDirections:
    """The faces' unit vectors (n, 6, 2) for the modules' angles, worked out again only when
    the angles change: module rotation is locked, so in a run they never do."""

    def __init__(self):
        self._angles: np.ndarray | None = None
        self._directions = np.zeros((0, FACES, 2))

    def __call__(self, angles: np.ndarray) -> np.ndarray:
        if self._angles is None or not np.array_equal(angles, self._angles):
            face_angle = angles[:, None] + np.arange(FACES)[None, :] * SECTOR
            self._directions = np.stack([np.cos(face_angle), np.sin(face_angle)], axis=-1)
            self._angles = angles.copy()
        return self._directions


def sense(positions: np.ndarray, angles: np.ndarray, active: np.ndarray, bonds, geo: Geometry,
          moving: np.ndarray | None = None, faces: FaceDirections | None = None) -> Sensed:
    """The face view of every module from the current body state (`bonds`: a `Bonds`;
    `moving` modules do not latch until their move ends; `faces`: the substrate's face
    directions, kept between sensings)."""
    n = len(positions)
    grid = Grid.build(positions, geo.exclusion)
    near, squared = grid.pairs_within(geo.exclusion)
    free = np.ones(n, bool) if moving is None else ~moving
    close, seen_mask, contact_mask, latchable = classify_pairs(
        near, squared, geo.latch ** 2, geo.touch ** 2, active, bonds.keys, free, n)
    obs, oth, dy, dx, own_angle = contact_bearings(close[contact_mask], positions, angles)
    on_face = place_on_faces(obs, oth, np.arctan2(dy, dx) - own_angle, n)  # any state
    face_dir = (faces or FaceDirections())(angles)
    seen = close[seen_mask]
    clearance = geo.contact * SLOT_CLEARANCE
    x0, y0, x1, y1 = geo.bounds
    wall_clearance = geo.radius * SLOT_CLEARANCE
    neighbour, slots, pivot, flank, anchor, blocked, wall, linked = face_slots(
        positions, face_dir, on_face, active, seen[:, 0] * n + seen[:, 1], geo.contact,
        clearance * clearance, ARRIVAL * geo.contact, grid.origin, grid.cell, grid.shape[0],
        grid.shape[1], grid.members, grid.starts, geo.walls,
        x0 + wall_clearance, y0 + wall_clearance, x1 - wall_clearance, y1 - wall_clearance,
        wall_clearance)
    view = routed_view(np.arange(n), neighbour, _scan_rank(positions, geo), blocked=blocked,
                       wall=wall, linked=linked, light_dir=np.zeros((n, 2)),
                       light=np.zeros(n, np.int8))
    return Sensed(view=view, slots=slots, seen=seen, latchable=latchable, near=near,
                  pivot=pivot, flank=flank, anchor=anchor)


@njit(cache=True)
def classify_pairs(near, squared, latch2, touch2, active, bond_keys, free, n):
    """Of the pairs within the exclusion distance (`near`, i < j, with their `squared`
    distances): those within latching distance, sorted by pair (`close`), with which of them
    see each other (both active, touching or bonded), which are contacts (seen, or touching:
    dormant modules are seen as obstacles when touching), and the pairs free to latch (both
    active and `free`, not bonded). `bond_keys`: the bonds' sorted pair keys i * n + j."""
    within = np.flatnonzero(squared <= latch2)
    keys = near[within, 0] * n + near[within, 1]
    order = np.argsort(keys)  # the keys are distinct: any sort gives this order
    m = within.size
    close = np.empty((m, 2), dtype=np.int64)
    seen = np.empty(m, dtype=np.bool_)
    contact = np.empty(m, dtype=np.bool_)
    latch = np.empty(m, dtype=np.bool_)
    for q in range(m):
        k, key = within[order[q]], keys[order[q]]
        i, j = near[k, 0], near[k, 1]
        close[q, 0], close[q, 1] = i, j
        touching = squared[k] <= touch2
        both_active = active[i] and active[j]
        bonded = sorted_has(bond_keys, key)
        seen[q] = both_active and (touching or bonded)
        contact[q] = seen[q] or touching
        latch[q] = both_active and not bonded and free[i] and free[j]
    return close, seen, contact, close[np.flatnonzero(latch)]


@njit(cache=True)
def contact_bearings(pairs, positions, angles):
    """The contacts `pairs` taken both ways: (observer, other, dy, dx, the observer's angle),
    the bearing in the observer's frame being arctan2(dy, dx) - angle."""
    m = pairs.shape[0]
    obs, oth = np.empty(2 * m, dtype=np.int64), np.empty(2 * m, dtype=np.int64)
    dy, dx, angle = np.empty(2 * m), np.empty(2 * m), np.empty(2 * m)
    for q in range(2 * m):
        a, b = (pairs[q, 0], pairs[q, 1]) if q < m else (pairs[q - m, 1], pairs[q - m, 0])
        obs[q], oth[q] = a, b
        dx[q] = positions[b, 0] - positions[a, 0]
        dy[q] = positions[b, 1] - positions[a, 1]
        angle[q] = angles[a]
    return obs, oth, dy, dx, angle


@njit(cache=True)
def face_slots(positions, face_dir, on_face, active, seen_keys, contact, clearance2, arrival,
               origin, cell, nx, ny, members, starts, walls, left, bottom, right, top,
               wall_clearance):
    """Each face's active neighbour, slot, pivot, flanker and anchor (see the module's
    docstring), which faces are blocked (a dormant module on it, or an empty face whose slot
    is in a wall (`wall`) or too crowded to fit) and which neighbours side by side see each
    other (their pair key among the sorted `seen_keys`). An occupied face's slot is its
    neighbour's place one diameter out. The grid of the centres (`origin` ... `starts`, a
    `Grid` of cells `cell` wide) answers which slots fit; a slot fits within the arena's
    inner bounds (`left` ... `top`) and `wall_clearance` of every wall rectangle."""
    n = positions.shape[0]
    neighbour = on_face.copy()
    blocked = np.zeros((n, 6), dtype=np.bool_)  # a dormant module there, to begin with
    for i in range(n):
        for k in range(6):
            if on_face[i, k] >= 0 and not active[on_face[i, k]]:
                neighbour[i, k] = -1
                blocked[i, k] = True
    slots = np.empty((n, 6, 2))
    for i in range(n):
        for k in range(6):
            for d in range(2):
                slots[i, k, d] = positions[i, d] + contact * face_dir[i, k, d]
    mod, fc, empty, piv, flk, pivot, flank = empty_face_slots(positions, face_dir, neighbour,
                                                              contact)
    assert clearance2 <= cell * cell
    fits = ~_any_within(empty, positions, origin, cell, nx, ny, members, starts, clearance2,
                        mod)
    anchor = pivot.copy()
    for q in range(mod.size):
        i = mod[q]
        if flk[q] >= 0 and not fits[q] and active[i]:
            # crowded, flanked, an active mover: the gap-closing slot where it first touches
            ignore = np.array([[i, piv[q], flk[q]]])
            start, end = positions[i:i + 1], empty[q:q + 1]
            half = 0.5 * np.sqrt((end[0, 0] - start[0, 0]) ** 2 + (end[0, 1] - start[0, 1]) ** 2)
            assert half + contact <= cell
            part, met = _first_contact(start, end, positions, origin, cell, nx, ny, members,
                                       starts, contact, ignore)
            for d in range(2):
                empty[q, d] = positions[i, d] + part[0] * (empty[q, d] - positions[i, d])
            fits[q] = met[0] >= 0
            anchor[i, fc[q]] = met[0]
        ox, oy = empty[q, 0] - positions[i, 0], empty[q, 1] - positions[i, 1]
        fits[q] = fits[q] and np.sqrt(ox * ox + oy * oy) >= arrival
    wall = np.zeros((n, 6), dtype=np.bool_)
    for q in range(mod.size):
        i, k = mod[q], fc[q]
        slots[i, k, 0], slots[i, k, 1] = empty[q, 0], empty[q, 1]
        wall[i, k] = _in_wall(empty[q, 0], empty[q, 1], walls, left, bottom, right, top,
                              wall_clearance)
        blocked[i, k] |= wall[i, k] or not fits[q]
    return (neighbour, slots, pivot, flank, anchor, blocked, wall,
            see_each_other(neighbour, seen_keys, n))


@njit(cache=True)
def _in_wall(x, y, walls, left, bottom, right, top, clearance):
    """Would a module centred at (x, y) overlap a wall or the arena edge?"""
    if x < left or x > right or y < bottom or y > top:
        return True
    for w in range(walls.shape[0]):
        if _rect_gap(x, y, walls[w]) < clearance:
            return True
    return False


def _scan_rank(positions: np.ndarray, geo: Geometry) -> np.ndarray:
    """Each module's place in the lattice's scan order: rows bottom to top, left to right
    within a row."""
    rank = np.empty(len(positions), dtype=np.int64)
    row = np.round(positions[:, 1] / (geo.contact * SQRT3_2))
    rank[np.lexsort((positions[:, 0], row))] = np.arange(len(positions))
    return rank


def sense_light(source, positions: np.ndarray, angles: np.ndarray, rows: np.ndarray,
                geo: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """Light direction in each body's frame and the exposure code, for modules `rows`.

    Lit unless the segment from the source to the centre passes within a radius of another
    module's centre (module shadow) or crosses a wall (wall shadow), as in `physswarm.core.light`.
    """
    n = len(positions)
    direction, code = np.zeros((n, 2)), np.full(n, LIGHT_NONE, dtype=np.int8)
    if source is None or rows.size == 0:
        return direction, code
    world = lightlib.directions(source, positions[rows])
    c, s = np.cos(-angles[rows]), np.sin(-angles[rows])
    direction[rows] = np.stack([c * world[:, 0] - s * world[:, 1],
                                s * world[:, 0] + c * world[:, 1]], axis=1)
    module_shadow = lightlib.shadowed_by_points(source, positions[rows], positions, geo.radius,
                                                exclude=rows)
    wall_shadow = lightlib.shadowed_by_rects(source, positions[rows], geo.walls)
    code[rows] = np.where(wall_shadow, LIGHT_NONE,
                          np.where(module_shadow, LIGHT_SHADOWED, LIGHT_LIT))
    return direction, code


def subview(view: FaceView, rows: np.ndarray, light_dir: np.ndarray, light: np.ndarray,
            broadcast: np.ndarray, memory: Memory | None = None) -> FaceView:
    """The rows `rows` of a whole-swarm view (rows are module indices), with the light as
    sensed (`light_dir`, `light`: every module's), what the modules `broadcast` and their
    `memory`."""
    return FaceView(occupied=view.occupied[rows], blocked=view.blocked[rows],
                    wall=view.wall[rows], linked=view.linked[rows], light_dir=light_dir[rows],
                    light=light[rows], memory=memory_rows(memory, rows),
                    _routing=view._routing.take(rows, broadcast))
