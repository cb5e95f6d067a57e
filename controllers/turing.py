"""Ishida's neighbour-only Turing-pattern controller, vectorised over modules.

Every function here is one piece of the module program of the paper (described in the
documentation's explanation page, docs/explanation/discrete-model.md). Each reads only a
`FaceView` (what is on the module's six faces, its light sensing) and the module's own state,
and draws its randomness from the numpy `Generator` it is handed. The same code drives the
hex lattice and the Pymunk disks.

No module has a name or number here: every per-module array (token counts, potentials,
draws) is one row per row of the view handed in, in its order. What a neighbour sends arrives
by face, through the `MessageChannel` the substrate hands in: ``channel.exchange`` for the
tokens read in each exchange round, ``channel.read`` for the potentials the move force
compares.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property, lru_cache
from typing import NamedTuple

import numpy as np

from physswarm.core.contract import MessageChannel
from physswarm.core.geometry import NEXT_FACE
from physswarm.core.jit import njit
from physswarm.core.keys import Key, one_of
from physswarm.core.view import FACE_DIRECTIONS, FACES, LIGHT_LIT, LIGHT_SHADOWED, FaceView

#: Weight of a neighbour on face k for a move through face d, by (k - d) mod 6: neighbours
#: beside the target pull (+0.866), those behind hold back (-0.866, -1). (k = d is empty.)
DIRECTION_WEIGHT = np.array([0.0, 0.866, -0.866, -1.0, -0.866, 0.866])
#: WEIGHT_TABLE[d, k]: weight of face k for a move through face d.
WEIGHT_TABLE = DIRECTION_WEIGHT[(np.arange(FACES)[None, :] - np.arange(FACES)[:, None]) % FACES]
#: The column order that puts face k-1 in column k (`NEXT_FACE` is the one for face k+1).
PREVIOUS = (np.arange(FACES) - 1) % FACES
#: By (d - f) mod 6: is face d the brightest face f or one beside it?
_ON_OR_BESIDE = np.array([True, True, False, False, False, True])


_number = (int, float)

#: The controller's world keys, the same on every module.
KEYS: dict[str, Key] = {
    "p": Key(_number, 8.0, "0 <= p <= 1000", lambda v: 0 <= v <= 1000, "potential attraction"),
    "l": Key(_number, 10.0, "0.001 <= l <= 1000", lambda v: 0.001 <= v <= 1000,
             "light attraction"),  # the term is divided by l: 1e-310 overflowed
    "r": Key(_number, 1.0, "0 <= r <= 1000", lambda v: 0 <= v <= 1000, "random force"),
    "w": Key(_number, 0.2, "0 < w < 1", lambda v: 0 < v < 1, "weight of all tokens in P"),
    "X": Key(int, 20, "even integer 2..64", lambda v: 2 <= v <= 64 and v % 2 == 0,
             "largest token value"),
    "rounds": Key(int, 20, "integer 1..200", lambda v: 1 <= v <= 200,
                  "token-exchange rounds per step"),
    "exchange": Key(str, "clean", "'clean' or 'program'", one_of("clean", "program"),
                    "token exchange: clean simultaneous rule, or the published program's"),
    # The guard at every neighbour count is the default: on the lattice it allows exactly the
    # moves the program's guard (2-3 neighbours) allows, because neighbours on adjacent cells
    # always touch there (tests/test_lattice.py shows identical runs); between disks the
    # program's guard lets a module leave a spot that only it held together, and groups split.
    "guard": Key(str, "every", "'every', 'program' or 'program_scan'",
                 one_of("every", "program", "program_scan"),
                 "link-aware connectivity guard at every neighbour count, or only at 2-3 "
                 "(program), or at 2-3 as the program's scan sees it: at 2 neighbours only faces "
                 "+0,+1,+3,+4 from a random face, a move refused when the scan sees no allowed "
                 "pattern (program_scan)"),
    # The published program's own versions of three pieces of the rule (each alone, or all
    # with the world key compat = "program"): what its cellMove4 does, read off its text.
    "candidate": Key(str, "uniform", "'uniform' or 'program'", one_of("uniform", "program"),
                     "target face: uniform among the candidates, or the program's scan (from a "
                     "random face, faces +0,+1,+3,+0,+4,+3; at each occupied one a coin picks "
                     "the face before or after it, kept if empty; the last kept wins)"),
    "force_division": Key(str, "positive", "'positive' or 'program'",
                          one_of("positive", "program"),
                          "only modules with P > 0 compute a force (positive), or every module "
                          "divides by its own P whatever its sign, P = -0 giving an infinite or "
                          "undefined force (program)"),
    "dormancy": Key(str, "fixed", "'fixed' or 'random'", one_of("fixed", "random"),
                    "dormant when P < 0 (fixed) or P < t, t uniform in dormancy_range (random)"),
    "dormancy_range": Key(list, [-7, 1], "[lo, hi] integers, -1000 <= lo <= hi <= 1000",
                          lambda v: len(v) == 2 and all(isinstance(a, int) for a in v)
                          and -1000 <= v[0] <= v[1] <= 1000,
                          "integer range of the random dormancy threshold"),
    "shadow_transmission": Key(_number, 1.0, "0 <= value <= 1", lambda v: 0 <= v <= 1,
                               "fraction of the light term felt in another module's shadow"),
}


@dataclass(frozen=True)
class TuringParams:
    """The controller's parameters (its `KEYS`, with their defaults)."""

    p: float = KEYS["p"].default
    l: float = KEYS["l"].default
    r: float = KEYS["r"].default
    w: float = KEYS["w"].default
    X: int = KEYS["X"].default
    rounds: int = KEYS["rounds"].default
    exchange: str = KEYS["exchange"].default
    guard: str = KEYS["guard"].default
    candidate: str = KEYS["candidate"].default
    force_division: str = KEYS["force_division"].default
    dormancy: str = KEYS["dormancy"].default
    dormancy_range: tuple[int, int] = tuple(KEYS["dormancy_range"].default)
    shadow_transmission: float = KEYS["shadow_transmission"].default

    @classmethod
    def from_world(cls, params: dict) -> "TuringParams":
        values = {f.name: params[f.name] for f in fields(cls)}
        return cls(**{**values, "dormancy_range": tuple(values["dormancy_range"])})


# --- step 3: potential by token exchange --------------------------------------------------


def exchange_tokens(view: FaceView, channel: MessageChannel, params: TuringParams,
                    rng: np.random.Generator) -> np.ndarray:
    """Token counts after `params.rounds` exchange rounds among the view's modules.

    Returns (n, X) counts, one row per row of the view; column v-1 counts tokens of value v.
    Every round each module picks one face uniformly at random and, if a message arrives from
    an active module there, adds what that neighbour held at the start of the round, one value
    older. With the program's exchange (exchange = "program") the counts accumulate into a
    buffer that is never cleared and then replace the counts, so the module's own first token
    is gone after round one; and a neighbour read by several modules in a round gives only to
    the first in the program's sweep (the channel's ``first_reader_only``).
    """
    n, X = len(view), params.X
    picks = rng.integers(0, FACES, size=(n, params.rounds))
    program = params.exchange == "program"
    exchange = channel.exchange(view, picks, first_reader_only=program)
    counts = np.zeros((n, X))
    counts[:, 0] = 1.0
    received = np.zeros((n, X)) if program else counts  # the clean rule adds to the counts
    for t in range(params.rounds):
        tokens, _ = exchange.round(t, counts)  # read before the add: the round's start
        received[:, 1:] += tokens[:, :-1]
        if program:
            counts = received.copy()
    return counts


def potential(counts: np.ndarray, w: float, negative_zero: bool = False) -> np.ndarray:
    """P = (tokens of value 1..X/2) - w * (tokens of value 1..X): > 0 inside a spot.

    With `negative_zero`, P is computed as the program does, -(w * all - half), which is the
    same number except that a balanced count gives -0: its force divides by P."""
    half = counts.shape[1] // 2
    if negative_zero:
        return (w * counts.sum(axis=1) - counts[:, :half].sum(axis=1)) * -1.0
    return counts[:, :half].sum(axis=1) - w * counts.sum(axis=1)


# --- step 4: revival; step 6: dormancy; dormant random walk --------------------------------


def revives(view: FaceView) -> np.ndarray:
    """A dormant module with an active module on any face becomes active."""
    return view.occupied.any(axis=1)


def goes_dormant(own_potential: np.ndarray, params: TuringParams, rng: np.random.Generator
                 ) -> np.ndarray:
    """An active module whose potential is below the threshold goes dormant."""
    if params.dormancy == "random":
        lo, hi = params.dormancy_range
        return own_potential < rng.integers(lo, hi + 1, size=own_potential.size)
    return own_potential < 0.0


def dormant_steps(view: FaceView, pick: np.ndarray) -> np.ndarray:
    """A dormant module walks to a uniformly chosen empty face (-1: none, stays).

    `pick` is one uniform draw in [0, 1) per module (see `draw_uniform`).
    """
    return choose_face(face_bits(view.empty), pick)


def draw_uniform(rng: np.random.Generator, n: int) -> np.ndarray:
    """One uniform draw in [0, 1) per module, to be handed to a decision."""
    return rng.random(n)


def draw_move_noise(rng: np.random.Generator, n: int, params: TuringParams | None = None
                    ) -> np.ndarray:
    """Per module: [uniform draw for the candidate, random-force draw u in {-1, 0, 1}]; with
    the program's scans (`SCAN_COLUMNS`), also their start faces and coins."""
    noise = [rng.random(n), rng.integers(-1, 2, size=n).astype(float)]
    if params is not None and (params.candidate == "program" or params.guard == "program_scan"):
        noise += list(rng.integers(0, FACES, size=(2, n)).astype(float))
        noise += list(rng.integers(0, 2, size=(FACES, n)).astype(float))
    return np.stack(noise, axis=1)


#: Columns of `draw_move_noise` used by the program's scans: candidate scan start, guard scan
#: start, one coin per visit of the candidate scan.
SCAN_CANDIDATE_START, SCAN_GUARD_START, SCAN_COINS = 2, 3, 4
SCAN_COLUMNS = {"candidate_start": SCAN_CANDIDATE_START, "guard_start": SCAN_GUARD_START,
                "coins": slice(SCAN_COINS, SCAN_COINS + FACES)}
#: The faces the program's scans visit, by offset from their start face: its loop adds the
#: loop counter to the face (kk = kk + kn), so it visits +0, +1, +3, +0, +4, +3.
PROGRAM_SCAN = np.cumsum(np.arange(FACES)) % FACES
#: With three neighbours the program's loop adds a counter left at 6 by its previous loop:
#: faces in its own order, which starts at our face 5.
PROGRAM_ORDER = (np.arange(FACES) - 1) % FACES


def face_bits(faces: np.ndarray) -> np.ndarray:
    """(n, 6) booleans as (n,) integers 0..63, bit k set for face k."""
    return np.packbits(faces, axis=1, bitorder="little")[:, 0].astype(np.intp)


def faces_of(bits: np.ndarray) -> np.ndarray:
    """(n,) face bits (`face_bits`) as (n, 6) booleans."""
    return (np.asarray(bits)[:, None] >> np.arange(FACES)) & 1 == 1


def _tabulate_face_choice() -> tuple[np.ndarray, np.ndarray]:
    """For each 6-bit face set: its size, and its faces in order (-1 padded)."""
    sets = faces_of(np.arange(64))
    nth = np.full((64, FACES), -1, dtype=np.int64)
    for bits, faces in enumerate(sets):
        listed = np.flatnonzero(faces)
        nth[bits, : listed.size] = listed
    return sets.sum(axis=1), nth


_SET_SIZE, _NTH_FACE = _tabulate_face_choice()


def choose_face(allowed_bits: np.ndarray, pick: np.ndarray) -> np.ndarray:
    """The face chosen uniformly from each set (face_bits) with draw `pick`; -1 for an empty set."""
    size = _SET_SIZE[allowed_bits]
    nth = np.minimum((pick * size).astype(np.intp), np.maximum(size - 1, 0))
    return _NTH_FACE[allowed_bits, nth]


# --- step 5: the decision to move ----------------------------------------------------------


def guard_rule(occ: np.ndarray, empty: np.ndarray, linked: np.ndarray, guard: str = "every"
               ) -> np.ndarray:
    """(n, 6) faces a module may move into: candidates left by the connectivity guard.

    A candidate is an empty face next to an occupied one. The guard (at 2 or 3 occupied faces,
    or at every count with guard="every") lets a module move only if its neighbours form one
    contiguous run, or two runs with a single empty face between them on one side, which is
    then the only allowed target. Neighbours on adjacent faces count as one run only if they
    touch each other (`linked`: faces k and k+1), which on the lattice they always do.
    """
    left, right = occ[:, PREVIOUS], occ[:, NEXT_FACE]
    candidates = empty & (left | right)
    n_occ = occ.sum(axis=1)
    joined_to_previous = linked[:, PREVIOUS]  # faces k-1 and k touch
    runs = (occ & ~joined_to_previous).sum(axis=1)
    runs = np.where((runs == 0) & (n_occ > 0), 1, runs)  # a closed ring is one run
    gap_fillers = empty & left & right
    guarded = (n_occ >= 2) & (n_occ <= 3) if guard == "program" else np.ones_like(n_occ, bool)
    allowed = np.where(guarded[:, None] & (runs == 2)[:, None], gap_fillers, candidates)
    return allowed & ~(guarded & (runs >= 3))[:, None]


@lru_cache(maxsize=None)
def _guard_table(guard: str) -> np.ndarray:
    """`guard_rule` for every (occupied, empty, linked) face pattern, as allowed-face bits.

    A module's rule reads only these 18 bits, so it is evaluated once for all 2**18 patterns
    and looked up: the same answers as the rule, at a fraction of the cost per move round.
    """
    code = np.arange(1 << 18)
    bits = (code[:, None] >> np.arange(18)) & 1 == 1
    occ, empty, linked = bits[:, 0:6], bits[:, 6:12], bits[:, 12:18]
    return face_bits(guard_rule(occ, empty & ~occ, linked & occ & occ[:, NEXT_FACE], guard))


def allowed_targets(view: FaceView, guard: str = "every") -> np.ndarray:
    """The faces each module of the view may move into, as face_bits (see `guard_rule`)."""
    code = face_bits(view.occupied) | face_bits(view.empty) << 6 | face_bits(view.linked) << 12
    return _guard_table(guard)[code]


#: `program_guard` codes besides a face: stay, or choose among all the candidates.
REFUSED, ANY_CANDIDATE = -2, -1


def _tabulate_program_guard() -> np.ndarray:
    """[occupied face bits, scan start]: what the program's 2-3 guard allows (`program_guard`).

    Its scan at 2 neighbours visits PROGRAM_SCAN from the start face, at 3 every face in
    PROGRAM_ORDER; at each visited face f it matches its patterns on f, f-1, f-2 (f-3), the
    last match winning: two runs with one empty face between them make that face the only
    target, one run allows any candidate; no match, no move. Other counts are not guarded.
    """
    table = np.full((64, FACES), ANY_CANDIDATE, dtype=np.int64)
    for bits in range(64):
        occ = [(bits >> k) & 1 for k in range(FACES)]
        count = sum(occ)
        if count not in (2, 3):
            continue
        for start in range(FACES):
            visits = (start + PROGRAM_SCAN) % FACES if count == 2 else PROGRAM_ORDER
            code = REFUSED
            for f in visits:
                at = [occ[(f - d) % FACES] for d in range(4)]
                if count == 2:
                    if at[0] and not at[1] and at[2]:
                        code = (f - 1) % FACES
                    if at[0] and at[1]:
                        code = ANY_CANDIDATE
                else:
                    if at[0] and at[1] and not at[2] and at[3]:
                        code = (f - 2) % FACES
                    if at[0] and not at[1] and at[2] and at[3]:
                        code = (f - 1) % FACES
                    if at[0] and at[1] and at[2]:
                        code = ANY_CANDIDATE
            table[bits, start] = code
    return table


_PROGRAM_GUARD = _tabulate_program_guard()


def program_guard(occ: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Per module: REFUSED, ANY_CANDIDATE or the only face allowed, by the program's guard
    scan from face `start` (see `_tabulate_program_guard`)."""
    return _PROGRAM_GUARD[face_bits(occ), start]


def _program_candidate_scan(occ: np.ndarray, empty: np.ndarray, start: np.ndarray,
                            coins: np.ndarray) -> np.ndarray:
    """The program's candidate scan itself (see `program_candidate`)."""
    rows = np.arange(occ.shape[0])
    target = np.full(occ.shape[0], -1)
    for visit, offset in enumerate(PROGRAM_SCAN):
        f = (start + offset) % FACES
        side = np.where(coins[:, visit] == 1, f - 1, f + 1) % FACES
        kept = occ[rows, f] & empty[rows, side]
        target = np.where(kept, side, target)
    return target


@lru_cache(maxsize=None)
def _program_candidate_table() -> np.ndarray:
    """`_program_candidate_scan` for every (occupied, empty, start, coins) pattern, indexed
    [occupied bits | empty bits << 6, start, coin bits]: looked up, not scanned, per round."""
    faces, start, coins = np.meshgrid(np.arange(1 << 12), np.arange(FACES), np.arange(1 << FACES),
                                      indexing="ij")
    faces, start, coins = faces.ravel(), start.ravel(), coins.ravel()
    bits = (faces[:, None] >> np.arange(12)) & 1 == 1
    coin = (coins[:, None] >> np.arange(FACES)) & 1
    target = _program_candidate_scan(bits[:, :6], bits[:, 6:], start, coin)
    return target.astype(np.int8).reshape(1 << 12, FACES, 1 << FACES)


def program_candidate(occ: np.ndarray, empty: np.ndarray, start: np.ndarray, coins: np.ndarray
                      ) -> np.ndarray:
    """The program's target face (-1: none): it visits PROGRAM_SCAN from `start`; at each
    occupied face f the visit's coin picks f - 1 (coin 1) or f + 1, kept if empty; the last
    kept wins."""
    coin_bits = (coins.astype(np.intp) << np.arange(FACES)).sum(axis=1)
    faces = face_bits(occ) | face_bits(empty) << 6
    return _program_candidate_table()[faces, start, coin_bits].astype(np.int64)


def light_exposure(params: TuringParams) -> np.ndarray:
    """The fraction of the light term a module feels, by its LIGHT_* code."""
    exposure = np.zeros(3)
    exposure[LIGHT_SHADOWED], exposure[LIGHT_LIT] = params.shadow_transmission, 1.0
    return exposure


def light_term(view: FaceView, target: np.ndarray, params: TuringParams) -> np.ndarray:
    """Light's contribution to the force towards face `target` (0 in a wall shadow / no light).

    v_max is the largest positive dot product of the light direction with the six faces, at
    face f: a target on f or beside it gains v_max * l, any other loses v_max / l. The dot
    products are the view's `light_dots` when the substrate gives them.
    """
    dots = view.light_dir @ FACE_DIRECTIONS.T if view.light_dots is None else view.light_dots
    best = dots.argmax(axis=1)
    v_max = np.maximum(np.take_along_axis(dots, best[:, None], axis=1)[:, 0], 0.0)
    term = np.where(_ON_OR_BESIDE[(target - best) % FACES], v_max * params.l, -v_max / params.l)
    return term * light_exposure(params)[view.light]


def move_force(view: FaceView, own_potential: np.ndarray, neighbour_potential: np.ndarray,
               heard: np.ndarray, target: np.ndarray, random_u: np.ndarray, params: TuringParams
               ) -> np.ndarray:
    """Total force towards face `target`: potential attraction + light + random.

    Potential term: sum over the faces k whose neighbour's potential P_k was heard of
    c(k - d) * (1 + p * (P_k - P_i) / P_i). Only meaningful where own_potential > 0 (others
    never move), unless force_division = "program": then it is computed as the program does,
    (P_k - P_i) / P_i * p, whatever P_i is.
    """
    weight = WEIGHT_TABLE[target]
    if params.force_division == "program":
        own = own_potential[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            pull = weight * (1.0 + (neighbour_potential - own) / own * params.p)
    else:
        safe_own = np.where(own_potential > 0, own_potential, 1.0)[:, None]
        pull = weight * (1.0 + params.p * (neighbour_potential - safe_own) / safe_own)
    with np.errstate(invalid="ignore"):
        attraction = np.where(heard, pull, 0.0).sum(axis=1)
        return attraction + light_term(view, target, params) + params.r * random_u


def choose_target(view: FaceView, noise: np.ndarray, params: TuringParams) -> np.ndarray:
    """The face each module of the view would move through (-1: none), by its guard and its
    candidate rule."""
    if params.guard == "program_scan":
        rule = program_guard(view.occupied, noise[:, SCAN_COLUMNS["guard_start"]].astype(np.intp))
        candidates = face_bits(view.empty & (view.occupied[:, PREVIOUS] | view.occupied[:, NEXT_FACE]))
        gap = (1 << np.maximum(rule, 0)) & face_bits(view.empty)
        allowed = np.where(rule == ANY_CANDIDATE, candidates, np.where(rule >= 0, gap, 0))
        forced = rule >= 0
    else:
        allowed = allowed_targets(view, params.guard)
        forced = np.zeros(len(view), dtype=bool)
    if params.candidate == "program":
        scanned = program_candidate(view.occupied, view.empty,
                                    noise[:, SCAN_COLUMNS["candidate_start"]].astype(np.intp),
                                    noise[:, SCAN_COLUMNS["coins"]])
        chosen = np.where(forced, choose_face(allowed, noise[:, 0]), scanned)
    else:
        chosen = choose_face(allowed, noise[:, 0])
    inside = (allowed >> np.maximum(chosen, 0)) & 1 == 1
    return np.where((chosen >= 0) & inside, chosen, -1)


def choose_moves(view: FaceView, channel: MessageChannel, own: np.ndarray, noise: np.ndarray,
                 params: TuringParams, target: np.ndarray | None = None) -> np.ndarray:
    """The face each module of the view moves through this step, -1 if it stays.

    `own` is each row's own potential (the neighbours' arrive by face through `channel`);
    `noise` is `draw_move_noise` for the view's rows. `target`: the faces the modules would
    move through (-1: none), when a rule chose them otherwise than `choose_target`.
    """
    target = choose_target(view, noise, params) if target is None else target
    has_target = target >= 0
    neighbour_potential, heard = channel.read(view)
    force = move_force(view, own, neighbour_potential, heard, np.maximum(target, 0),
                       noise[:, 1], params)
    may_move = has_target if params.force_division == "program" else has_target & (own > 0)
    return np.where(may_move & (force > 0), target, -1)


class CompiledMoves(NamedTuple):
    """`choose_moves` for one module at a time, compiled: for a substrate whose modules act one
    after another (the lattice), to call from its own compiled loop. ``kernel(occupied, empty,
    linked, own, neighbour_potential, heard, dots, light, noise, rule)`` reads one module's
    faces (face bits), its own potential, what it heard from each face ((6,) values and
    flags), its light (the (6,) dot products of `light_term`, and its exposure code) and its
    `draw_move_noise` row, and returns its face, -1 to stay; `rule` holds the parameters and
    tables it decides by."""

    kernel: object
    rule: tuple


@njit(cache=True, error_model="numpy")
def move_face(occupied, empty, linked, own, neighbour_potential, heard, dots, light, noise, rule):
    """One module's `choose_moves`, with the same arithmetic in the same order (so the same
    answer, to the bit): its guard and candidate rule by table, then the force."""
    (guard_scan, candidate_program, force_program, p, l, r, exposure, guard_table,
     program_guard_table, candidate_table, set_size, nth_face, weight_table, on_or_beside) = rule
    if guard_scan:
        code = program_guard_table[occupied, int(noise[SCAN_GUARD_START])]
        if code == ANY_CANDIDATE:
            allowed = empty & ((occupied << 1 | occupied >> 5 | occupied >> 1 | occupied << 5) & 63)
        elif code >= 0:
            allowed = (1 << code) & empty
        else:
            allowed = 0
        forced = code >= 0
    else:
        allowed = guard_table[occupied | empty << 6 | linked << 12]
        forced = False
    if candidate_program and not forced:
        coins = 0
        for k in range(FACES):
            coins |= int(noise[SCAN_COINS + k]) << k
        chosen = np.int64(candidate_table[occupied | empty << 6, int(noise[SCAN_CANDIDATE_START]),
                                          coins])
    else:
        size = set_size[allowed]
        chosen = nth_face[allowed, min(int(noise[0] * size), max(size - 1, 0))]
    if chosen < 0 or (allowed >> chosen) & 1 == 0 or not (force_program or own > 0):
        return -1
    weight = weight_table[chosen]
    attraction = 0.0
    for k in range(FACES):
        if force_program:
            pull = weight[k] * (1.0 + (neighbour_potential[k] - own) / own * p)
        else:
            pull = weight[k] * (1.0 + p * (neighbour_potential[k] - own) / own)
        attraction += pull if heard[k] else 0.0
    best = 0
    for k in range(1, FACES):
        if dots[k] > dots[best]:
            best = k
    v_max = max(dots[best], 0.0)
    term = v_max * l if on_or_beside[(chosen - best) % FACES] else -v_max / l
    force = attraction + term * exposure[light] + r * noise[1]
    return chosen if force > 0 else -1


class TuringController:
    """The module program as one object a substrate drives through the phases of a step
    (a `physswarm.core.contract.Controller`)."""

    name = "turing"
    KEYS = KEYS
    #: The published program's versions of the rule, turned on by compat = "program".
    PROGRAM_COMPAT = {"exchange": "program", "guard": "program_scan", "candidate": "program",
                      "force_division": "program"}

    def __init__(self, params: dict):
        self.params = TuringParams.from_world(params)
        # The potential of a module outside the exchange: its P of no tokens (-0 by the
        # program's arithmetic, whose force divides by it).
        self.idle_potential = float(potential(np.zeros((1, self.params.X)), self.params.w,
                                              self.params.force_division == "program")[0])

    def potentials(self, view: FaceView, channel: MessageChannel, rng: np.random.Generator
                   ) -> np.ndarray:
        """Step 3: each module's potential, one per row."""
        counts = exchange_tokens(view, channel, self.params, rng)
        return potential(counts, self.params.w, self.params.force_division == "program")

    revives = staticmethod(revives)
    dormant_steps = staticmethod(dormant_steps)
    draw_uniform = staticmethod(draw_uniform)

    def draw_move_noise(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return draw_move_noise(rng, n, self.params)

    def moves(self, view: FaceView, channel: MessageChannel, own_potential: np.ndarray,
              noise: np.ndarray) -> np.ndarray:
        """Step 5: the face each module of the view moves through, -1 to stay."""
        return choose_moves(view, channel, own_potential, noise, self.params)

    @cached_property
    def _compiled_moves(self) -> CompiledMoves:
        prm = self.params
        unused = np.zeros(1, dtype=np.intp)
        rule = (prm.guard == "program_scan", prm.candidate == "program",
                prm.force_division == "program", float(prm.p), float(prm.l), float(prm.r),
                light_exposure(prm),
                unused if prm.guard == "program_scan" else _guard_table(prm.guard),
                _PROGRAM_GUARD,
                _program_candidate_table() if prm.candidate == "program"
                else np.zeros((1, 1, 1), dtype=np.int8),
                _SET_SIZE, _NTH_FACE, WEIGHT_TABLE, _ON_OR_BESIDE)
        return CompiledMoves(move_face, rule)

    def compiled_moves(self) -> CompiledMoves:
        """Step 5 for one module at a time, compiled (see `CompiledMoves`); built once."""
        return self._compiled_moves

    def goes_dormant(self, own_potential: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Step 6."""
        return goes_dormant(own_potential, self.params, rng)


#: The class the registry finds this module's controller by.
CONTROLLER = TuringController
