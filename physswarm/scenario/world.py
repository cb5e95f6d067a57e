"""World files: load a TOML scenario, validate every key once, hand out a typed `World`.

A world is flat TOML (one key = one parameter), so that any key can be overridden from the
command line with ``--set KEY=VALUE``. The simulator's keys are declared in `SIMULATOR_KEYS`,
the controller's by the controller (its ``KEYS``); `schema` joins them and
`physswarm worlds --keys` prints them.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Collection

import numpy as np

from physswarm.hardware import imperfect as hardware
from physswarm.core import registry
from physswarm.substrates.physics import stability
from physswarm.core.bundled import bundled
from physswarm.core.geometry import SQRT3_2, hex_centre
from physswarm.core.keys import Key, any_value, one_of



class WorldError(ValueError):
    """A world file or override that cannot be used; the message is one line naming the key."""


def _int_pair(lo: int, hi: int) -> Callable[[Any], bool]:
    return lambda v: len(v) == 2 and all(isinstance(a, int) and lo <= a <= hi for a in v)


#: The keys the simulator reads (the controller's own keys are declared by the controller).
SIMULATOR_KEYS: dict[str, Key] = {
    "description": Key(str, "", "any text", any_value, "what this world reproduces"),
    "controller": Key(str, registry.DEFAULT_CONTROLLER,
                      f"a bundled controller ({', '.join(registry.BUNDLED)}), module:Class, or "
                      f"an entry point of '{registry.ENTRY_POINT_GROUP}'", any_value,
                      "the module program every module runs"),
    # lattice and start
    "width": Key(int, 100, "even integer 10..1000", lambda v: 10 <= v <= 1000 and v % 2 == 0,
                 "lattice columns (the physics arena is as wide)"),
    "height": Key(int, 100, "even integer 10..1000", lambda v: 10 <= v <= 1000 and v % 2 == 0,
                  "lattice rows (the physics arena is height*sqrt(3)/2 tall)"),
    "R": Key((int, float), 5.0, "0 <= R <= 40", lambda v: 0 <= v <= 40,
             "radius of the initial active disk (R = 2..8 gives 17..235 modules)"),
    "start": Key(list, [80, 50], "[x, y] cell inside the lattice (1-based)", any_value,
                 "centre cell of the initial disk"),
    "q": Key((int, float), 0.0, "0 <= q < 1", lambda v: 0 <= v < 1,
             "probability that an empty cell holds a dormant module at the start"),
    # light
    "light": Key(bool, True, "true or false", any_value, "is there a light source"),
    "light_source": Key(list, [21, 51], "[x, y] cell inside the lattice (1-based)", any_value,
                        "cell of the light source"),
    # wall
    "wall": Key(bool, False, "true or false", any_value, "is there a wall across the whole height"),
    "wall_x": Key(list, [39, 43], "[x0, x1] columns inside the lattice, x0 <= x1", any_value,
                  "first and last wall column (1-based)"),
    "wall_gap": Key(int, 5, "integer 1..height-1", lambda v: v >= 1, "opening, in cells (rows)"),
    "wall_gap_centre": Key(int, 50, "row inside the lattice (1-based)", any_value,
                           "middle row of the opening"),
    # physics substrate (ignored by the lattice); lengths in module diameters, mass 1 per module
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
    # cluster, none with 2 passes or more): found by tests/test_properties.py
    "solver_iterations": Key(int, 20, "integer 2..200", lambda v: 2 <= v <= 200,
                             "Pymunk solver iterations per substep"),
    "bond_stiffness": Key((int, float), 200.0,
                          "0 < value <= 10000, 6 value dt^2 < 2 (1 + exp(-damping dt))",
                          lambda v: 0 < v <= 10000,
                          "spring constant of a magnetic bond (force per diameter of stretch)"),
    "bond_damping": Key((int, float), 10.0, "0 <= value <= 1000", lambda v: 0 <= v <= 1000,
                        "damping of a magnetic bond"),
    "break_force": Key((int, float), 120.0, "0 < value <= 100000", lambda v: 0 < v <= 100000,
                       "a bond whose spring load exceeds this force breaks"),
    "latch_distance": Key((int, float), 1.3, "1 <= value <= 1.5", lambda v: 1 <= v <= 1.5,
                          "active modules this close (centre distance, diameters) latch together"),
    "touch_distance": Key((int, float), 1.05, "1 <= value <= latch_distance",
                          lambda v: 1 <= v <= 1.5,
                          "centre distance within which a module is seen on a face"),
    # imperfect hardware (defaults: perfect); see physswarm.hardware.imperfect
    **hardware.KEYS,
    # lattice substrate: the published program's array-order and sweep-history behaviours
    # (each alone, or all with compat = "program"); the physics substrate refuses them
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
    # run
    # every step keeps its metrics row in memory (~1 KB): a million is a few hundred MB
    "steps": Key(int, 10000, "integer 1..1000000", lambda v: 1 <= v <= 1_000_000,
                 "control steps to run at most"),
    "stop_at_light": Key(bool, True, "true or false", any_value, "stop when the light is reached"),
}


#: The lattice behaviours `compat = "program"` turns on (the controller's are its
#: ``PROGRAM_COMPAT``); none of them has a meaning on disks.
PROGRAM_COMPAT = {"sweep_order": "program", "revisit": True, "revival": "sweep",
                  "revival_ignores_first": True, "potential_on": "cell", "light_frame": "program",
                  "goal_cells": "program"}
LATTICE_ONLY = ("compat", *PROGRAM_COMPAT)


def program_behaviours(controller: str) -> dict:
    """Every behaviour `compat = "program"` turns on, with its program value: the lattice's
    and `controller`'s own (its ``PROGRAM_COMPAT``)."""
    return {**PROGRAM_COMPAT, **getattr(registry.controller_class(controller),
                                        "PROGRAM_COMPAT", {})}


def lattice_only_keys_set(world: "World") -> list[str]:
    """The lattice-only keys `world` sets away from their defaults (refused by the physics)."""
    return [key for key in LATTICE_ONLY if world.params[key] != SIMULATOR_KEYS[key].default]


def schema(controller: str = registry.DEFAULT_CONTROLLER) -> dict[str, Key]:
    """Every key a world running `controller` may set: the simulator's and the controller's."""
    return {**SIMULATOR_KEYS, **_controller_keys(controller)}


@dataclass(frozen=True)
class World:
    """A validated world: `name`, and `params`, every key of its `schema` resolved."""

    name: str
    params: dict

    def __getattr__(self, key: str):
        try:
            return self.params[key]
        except KeyError:
            raise AttributeError(key) from None

    @property
    def opening_rows(self) -> tuple[int, int]:
        """First and last row (1-based) of the wall's opening."""
        first = self.params["wall_gap_centre"] - (self.params["wall_gap"] - 1) // 2
        return first, first + self.params["wall_gap"] - 1

    @property
    def extent(self) -> tuple[float, float]:
        """Width and height of the world in diameters (the lattice's extent)."""
        return float(self.params["width"]), self.params["height"] * SQRT3_2

    @staticmethod
    def cell_centre(x: int, y: int) -> np.ndarray:
        """Plane coordinates of lattice cell (x, y), 1-based."""
        return np.array(hex_centre(x - 1, y - 1))

    def wall_rects(self) -> np.ndarray:
        """(k, 4) the wall as rectangles (x0, y0, x1, y1): wall_x columns thick, the opening
        wall_gap diameters wide, centred on the opening rows; empty when there is no wall."""
        if not self.params["wall"]:
            return np.zeros((0, 4))
        x0, x1 = self.params["wall_x"]
        middle = (x0 + x1) / 2 - 1 + 0.25  # mean centre of the wall cells (odd rows shifted)
        half = (x1 - x0 + 1) / 2
        first, last = self.opening_rows
        gap_mid = ((first + last) / 2 - 1) * SQRT3_2
        gap_half = self.params["wall_gap"] / 2
        _, height = self.extent
        return np.array([[middle - half, -0.5, middle + half, gap_mid - gap_half],
                         [middle - half, gap_mid + gap_half, middle + half, height]])


def describe(path: Path) -> str:
    """The first line of the world's description ("" if it has none)."""
    with open(path, "rb") as fh:
        lines = str(tomllib.load(fh).get("description", "")).strip().splitlines()
    return lines[0] if lines else ""


def resolve_path(name_or_path: str) -> Path:
    """A world given by file path or by bundled name (``light``)."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise WorldError(f"world file '{name_or_path}' does not exist")
        return path
    worlds = bundled("worlds")
    if name_or_path not in worlds:
        raise WorldError(f"unknown world '{name_or_path}': bundled worlds are {', '.join(sorted(worlds))}"
                         " (or give a path to a .toml file)")
    return worlds[name_or_path]


def parse_override(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` with VALUE in TOML syntax (bare words are taken as strings)."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise WorldError(f"--set '{text}' is not KEY=VALUE")
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()
    return key, parsed


def toml_value(value: Any) -> str:
    """A value as TOML text, for a ``KEY=VALUE`` override."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    return repr(value)


def _type_ok(value: Any, kind) -> bool:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if isinstance(value, bool) and bool not in kinds:
        return False  # TOML's true is not a number here
    return isinstance(value, kinds)


def _kind_name(kind) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    names = {int: "integer", float: "number", str: "string", bool: "boolean", list: "list"}
    return " or ".join(dict.fromkeys(names[k] for k in kinds))


def _check_cell(params: dict, key: str) -> None:
    w, h = params["width"], params["height"]
    if not _int_pair(1, max(w, h))(params[key]) or not (
        1 <= params[key][0] <= w and 1 <= params[key][1] <= h
    ):
        raise WorldError(f"world key '{key}' = {params[key]!r} is out of range: "
                         f"must be [x, y] integers with 1 <= x <= {w}, 1 <= y <= {h}")


def _controller_keys(controller: str) -> dict[str, Key]:
    try:
        keys = registry.controller_class(controller).KEYS
    except registry.ControllerError as exc:
        raise WorldError(f"world key 'controller' = {controller!r}: {exc}") from None
    clash = sorted(set(keys) & set(SIMULATOR_KEYS))
    if clash:
        raise WorldError(f"world key 'controller' = {controller!r}: it declares keys the "
                         f"simulator owns ({', '.join(clash)})")
    return keys


def validate(raw: dict, name: str = "world", overridden: Collection[str] = ()) -> World:
    """Check every key of `raw` against the schema of its controller; fill in defaults.

    A key that only another bundled controller declares is checked against that declaration
    and then left out (a world written for one controller runs under another), unless it is in
    `overridden` (given on the command line), which must be the chosen controller's.
    Raises `WorldError`.
    """
    controller = raw.get("controller", registry.DEFAULT_CONTROLLER)
    if not isinstance(controller, str):
        raise WorldError(f"world key 'controller' = {controller!r} has the wrong type: must be "
                         f"string ({SIMULATOR_KEYS['controller'].allowed})")
    keys = {**SIMULATOR_KEYS, **_controller_keys(controller)}
    others = {key: spec for other in registry.BUNDLED if other != controller
              for key, spec in _controller_keys(other).items() if key not in keys}
    for key in raw:
        if key in others and key in overridden:
            raise WorldError(f"world key '{key}' is not read by controller '{controller}' "
                             f"(see 'physswarm worlds --keys --controller {controller}')")
        if key not in keys and key not in others:
            raise WorldError(f"unknown world key '{key}' (see 'physswarm worlds --keys')")
    params = {key: spec.default for key, spec in keys.items()}
    if raw.get("compat") == "program":  # the preset: every behaviour not set on its own
        preset = program_behaviours(controller)
        raw = {**{k: v for k, v in preset.items() if k in keys}, **raw}
    for key, value in raw.items():
        spec = keys.get(key) or others[key]
        if not _type_ok(value, spec.kind):
            raise WorldError(f"world key '{key}' = {value!r} has the wrong type: "
                             f"must be {_kind_name(spec.kind)} ({spec.allowed})")
        if isinstance(value, float) and not math.isfinite(value):
            raise WorldError(f"world key '{key}' = {value!r} is out of range: must be {spec.allowed}")
        if not spec.check(value):
            raise WorldError(f"world key '{key}' = {value!r} is out of range: must be {spec.allowed}")
        if key in keys:
            params[key] = float(value) if spec.kind == (int, float) else value
    _check_cell(params, "start")
    if params["light"] or "light_source" in raw:  # its default, too, is for 100 x 100
        _check_cell(params, "light_source")
    w, h = params["width"], params["height"]
    # the wall's defaults fit the paper's 100 x 100 lattice: checked on a smaller one only when
    # there is a wall, or when they were given
    wall_keys = params["wall"] or not {"wall_x", "wall_gap", "wall_gap_centre"}.isdisjoint(raw)
    x0, x1 = params["wall_x"] if len(params["wall_x"]) == 2 else (0, -1)
    if wall_keys and not (_int_pair(1, w)(params["wall_x"]) and x0 <= x1):
        raise WorldError(f"world key 'wall_x' = {params['wall_x']!r} is out of range: "
                         f"must be [x0, x1] integers with 1 <= x0 <= x1 <= {w}")
    if wall_keys and params["wall_gap"] >= h:
        raise WorldError(f"world key 'wall_gap' = {params['wall_gap']} is out of range: "
                         f"the opening must be narrower than the wall (1..{h - 1} rows)")
    if params["substeps"] % params["move_rounds"]:
        raise WorldError(f"world key 'move_rounds' = {params['move_rounds']} is out of range: "
                         f"it must divide substeps = {params['substeps']}")
    if params["move_timeout"] >= params["substeps"] // params["move_rounds"]:
        raise WorldError(f"world key 'move_timeout' = {params['move_timeout']} is out of range: "
                         f"must be below substeps / move_rounds = "
                         f"{params['substeps'] // params['move_rounds']} (time to drive back)")
    if params["touch_distance"] > params["latch_distance"]:
        raise WorldError(f"world key 'touch_distance' = {params['touch_distance']} is out of range: "
                         f"must be at most latch_distance = {params['latch_distance']}")
    fresh_load = params["bond_stiffness"] * (params["latch_distance"] - 1) * 2 * params["module_radius"]
    if params["break_force"] <= fresh_load:
        raise WorldError(f"world key 'break_force' = {params['break_force']} is out of range: "
                         f"must exceed the load of a bond latched at latch_distance "
                         f"(bond_stiffness x stretch = {fresh_load:g})")
    if (unstable := stability.problem(params)) is not None:
        raise WorldError(unstable)
    world = World(name, params)
    first, last = world.opening_rows
    if wall_keys and (first < 1 or last > h):
        raise WorldError(f"world key 'wall_gap_centre' = {params['wall_gap_centre']} is out of range: "
                         f"the opening rows {first}..{last} must lie in 1..{h}")
    return world


def load(name_or_path: str, overrides: list[str] | tuple = (), file_keys: dict | None = None
         ) -> World:
    """Load a world by bundled name or path, apply ``KEY=VALUE`` overrides, validate.

    `file_keys` are taken as written in the world file (a key only another bundled controller
    reads is left out), as a regression suite's scenarios set them for any controller."""
    path = resolve_path(name_or_path)
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise WorldError(f"world file '{path}' is not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise WorldError(f"world file '{path}' is not a TOML text file (not UTF-8)") from None
    raw.update(file_keys or {})
    overridden = []
    for text in overrides:
        key, value = parse_override(text)
        raw[key] = value
        overridden.append(key)
    return validate(raw, name=path.stem, overridden=overridden)
