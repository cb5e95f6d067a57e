"""World files: load a TOML scenario, validate every key once, hand out a typed `World`.

A world is flat TOML (one key = one parameter), so that any key can be overridden from the
command line with ``--set KEY=VALUE``. Each key is declared by the part that reads it: the world's
own here (`WORLD_KEYS`, `RUN_KEYS`), each substrate's in its registered `Backend`, the
hardware's in `physswarm.hardware`, the controller's in its ``KEYS``; `schema` joins them and
`physswarm worlds --keys` prints them.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Collection

import numpy as np

from physswarm.core import registry, specfile
from physswarm.core.bundled import bundled
from physswarm.core.geometry import SQRT3_2, hex_centre
from physswarm.hardware import imperfect as hardware
from physswarm.core.keys import Key, any_value



class WorldError(ValueError):
    """A world file or override that cannot be used; the message is one line naming the key."""


def _int_pair(lo: int, hi: int) -> Callable[[Any], bool]:
    return lambda v: len(v) == 2 and all(isinstance(a, int) and lo <= a <= hi for a in v)


#: The keys of the world itself: the arena, the start, the light and the wall, which every
#: substrate reads (each substrate declares its own keys, the hardware and the controller theirs).
WORLD_KEYS: dict[str, Key] = {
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
    "R": Key((int, float), 5.0, "0 <= R <= 500", lambda v: 0 <= v <= 500,
             "radius of the initial active disk (R = 2..8 gives 17..235 modules, 52.5 about "
             "10,000; cells beyond the lattice stay empty)"),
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
}
#: The keys of the run itself.
RUN_KEYS: dict[str, Key] = {
    # every step keeps its metrics row in memory (~1 KB): a million is a few hundred MB
    "steps": Key(int, 10000, "integer 1..1000000", lambda v: 1 <= v <= 1_000_000,
                 "control steps to run at most"),
    "stop_at_light": Key(bool, True, "true or false", any_value, "stop when the light is reached"),
}


def simulator_keys() -> dict[str, Key]:
    """Every key but the controller's, in the order of ``params`` in every summary.json (part of
    its bytes): the world's, the first bundled substrate's (disks), the hardware's, every other
    substrate's, the run's."""
    first, *others = (registry.substrate(name).keys for name in registry.known_substrates())
    keys = {**WORLD_KEYS, **first, **hardware.KEYS}
    for more in others:
        keys.update(more)
    return {**keys, **RUN_KEYS}


def program_behaviours(controller: str) -> dict:
    """Every behaviour a substrate's preset (the lattice's ``compat = "program"``) turns on, with
    its value: the substrates' and `controller`'s own (its ``PROGRAM_COMPAT``)."""
    behaviours = {}
    for name in registry.known_substrates():
        if (preset := registry.substrate(name).preset) is not None:
            behaviours.update(preset[2])
    return {**behaviours, **getattr(registry.controller_class(controller), "PROGRAM_COMPAT", {})}


def refused_keys(world: "World", substrate: str) -> list[str]:
    """The keys `world` sets away from their defaults that only another substrate reads: a
    world that sets one cannot run on `substrate`. A world rebuilt from a run's key holds
    only the keys its substrate reads (`registry.run_params`): the others are at default."""
    keys = simulator_keys()
    return [key for name in registry.known_substrates() if name != substrate
            for key in registry.substrate(name).exclusive
            if world.params.get(key, keys[key].default) != keys[key].default]


def schema(controller: str = registry.DEFAULT_CONTROLLER) -> dict[str, Key]:
    """Every key a world running `controller` may set: the simulator's and the controller's."""
    return {**simulator_keys(), **_controller_keys(controller)}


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


def _within(spec: Key, key: str, value: Any) -> bool:
    """Does `value` pass the check of `spec` (a plug-in's check that raises is its error)?"""
    try:
        return bool(spec.check(value))
    except Exception as exc:
        raise WorldError(f"world key '{key}' = {value!r}: its check raised "
                         f"{type(exc).__name__}: {exc} (must be {spec.allowed})") from None


def _check_cell(params: dict, key: str) -> None:
    w, h = params["width"], params["height"]
    if not _int_pair(1, max(w, h))(params[key]) or not (
        1 <= params[key][0] <= w and 1 <= params[key][1] <= h
    ):
        raise WorldError(f"world key '{key}' = {params[key]!r} is out of range: "
                         f"must be [x, y] integers with 1 <= x <= {w}, 1 <= y <= {h}")


def _presets() -> list[tuple]:
    return [p for name in registry.known_substrates()
            if (p := registry.substrate(name).preset) is not None]


def _controller_keys(controller: str) -> dict[str, Key]:
    try:
        keys = registry.controller_class(controller).KEYS
    except registry.ControllerError as exc:
        raise WorldError(f"world key 'controller' = {controller!r}: {exc}") from None
    clash = sorted(set(keys) & set(simulator_keys()))
    if clash:
        raise WorldError(f"world key 'controller' = {controller!r}: it declares keys the "
                         f"simulator owns ({', '.join(clash)})")
    return keys


def _refuse_unread(raw: dict, controller: str, keys: dict, others: dict,
                   overridden: Collection[str]) -> None:
    """A key of `raw` that no controller reads, or (given on the command line) another's."""
    listing = f"see 'physswarm worlds --keys --controller {controller}'"
    for key in raw:
        if key in others and key in overridden:
            readers = [o for o in registry.BUNDLED if key in _controller_keys(o)]
            raise WorldError(f"world key '{key}' is not read by controller '{controller}' but "
                             f"by {', '.join(readers)} ({listing})")
        if key not in keys and key not in others:
            raise WorldError(f"unknown world key '{key}': no bundled controller reads it, nor "
                             f"'{controller}' ({listing})")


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
                         f"string ({WORLD_KEYS['controller'].allowed})")
    keys = schema(controller)
    others = {key: spec for other in registry.BUNDLED if other != controller
              for key, spec in _controller_keys(other).items() if key not in keys}
    _refuse_unread(raw, controller, keys, others, overridden)
    params = {key: spec.default for key, spec in keys.items()}
    if any(raw.get(p[0]) == p[1] for p in _presets()):  # every behaviour not set on its own
        preset = program_behaviours(controller)
        raw = {**{k: v for k, v in preset.items() if k in keys}, **raw}
    for key, value in raw.items():
        spec = keys.get(key) or others[key]
        if not _type_ok(value, spec.kind):
            raise WorldError(f"world key '{key}' = {value!r} has the wrong type: "
                             f"must be {_kind_name(spec.kind)} ({spec.allowed})")
        if isinstance(value, float) and not math.isfinite(value):
            raise WorldError(f"world key '{key}' = {value!r} is out of range: must be {spec.allowed}")
        if not _within(spec, key, value):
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
    for substrate in registry.known_substrates():
        if (problem := registry.substrate(substrate).problem(params)) is not None:
            raise WorldError(problem)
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
    spec = specfile.SpecFile("world", str(path), WorldError)
    raw = spec.toml(spec.read(path))
    written = set(raw) - set(file_keys or {})
    raw.update(file_keys or {})
    overridden = []
    for text in overrides:
        key, value = parse_override(text)
        raw[key] = value
        overridden.append(key)
    try:
        return validate(raw, name=path.stem, overridden=overridden)
    except WorldError as exc:
        named = _NAMED_KEY.search(str(exc))
        if named and named[1] in written - set(overridden):  # the file's own value
            raise WorldError(f"world file '{path}': {exc}") from None
        raise


#: The first key a `WorldError` names.
_NAMED_KEY = re.compile(r"world keys? '(\w+)'")
