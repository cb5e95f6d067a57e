"""Benchmark of the physics substrate: milliseconds per control step, and against another checkout.

Two kinds of case. A *world* case is a bundled world as a user runs it (``light``,
``wall_gap5``, ``growth``, ``reticulate``, ``large``): after a few warm-up steps, the time per
control step over the next ones, and Chipmunk's own stepping within them (timed inside the
compiled substeps too). A *cluster* case is a hex cluster of N active disks in an open arena
with no light and r = 3 (modules keep moving): the same, with the overhead (everything that is
not Pymunk's stepping) split by concern in a second, identical run with timers (the same seed:
the same trajectory), and bare Pymunk stepping of the same bodies, bonds and substeps with no
control, interleaved with the control steps of a third.

With ``--against PYTHON`` every case also runs under that interpreter (another checkout's venv,
such as the code before a change), in turns with this one, in a fresh process each, and the
table gives both and their ratio. Not a test: a script.

    python -m physswarm.substrates.physics.benchmark [--worlds light growth] [--sizes 100 1000]
        [--repeats 3] [--against ../old/.venv/bin/python]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from collections import defaultdict

import numpy as np

#: World cases: bundled world -> (warm-up steps, timed steps).
WORLDS = {"light": (20, 60), "wall_gap5": (20, 60), "growth": (5, 15), "reticulate": (3, 8),
          "large": (1, 3)}
#: Timed control steps of a cluster of N.
CLUSTER_STEPS = {100: 100, 1000: 20, 3000: 8, 10000: 3}
#: Overhead buckets of the split: substrate methods whose time goes to each.
BUCKETS = {"view": ("sense_bodies", "sense_light"), "joints": ("add", "release",
                                                            "break_overloaded")}
CONTROLLER_CALLS = ("potentials", "moves", "dormant_steps", "revives", "goes_dormant")


def _timed(owner, name: str, clock: dict, bucket: str) -> None:
    """Wrap owner.name so that its time is added to clock[bucket]."""
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            clock[bucket] += time.perf_counter() - start

    setattr(owner, name, wrapper)


def _time_chipmunk(sub, clock: dict):
    """Time Chipmunk's own steps into clock["pymunk"]: those of the compiled substeps in
    compiled code (`native.NativeBodies.timed`, returned: its count is read at the end), the
    others by having space.step call Chipmunk's step directly, as the compiled loop does
    (pymunk's bookkeeping around it has nothing to do here: no callbacks, nothing added or
    removed during a step). None for code from before the compiled substeps."""
    from pymunk._chipmunk import lib
    handle = sub.space._space

    def step(dt):
        start = time.perf_counter()
        lib.cpSpaceStep(handle, dt)
        clock["pymunk"] += time.perf_counter() - start

    sub.space.step = step
    native = getattr(sub, "native", None)
    if native is not None:
        native.timed = True
    return native


#: Not a world key: ``--set spatial_hash=CELL`` has Chipmunk index the shapes in a spatial hash
#: of that cell size (diameters) instead of its default bounding-box tree.
SPATIAL_HASH = "spatial_hash="


def _substrate(world, layout=None, hash_cell: float | None = None):
    from physswarm.controllers.turing import TuringController
    from physswarm.substrates.physics.substrate import PhysicsSubstrate
    rng = np.random.default_rng(0)
    sub = PhysicsSubstrate(world, TuringController(world.params), rng, layout=layout)
    if hash_cell is not None:
        sub.space.use_spatial_hash(hash_cell, 10 * sub.n_modules)
    return sub, rng


def _time_steps(sub, rng, warm: int, steps: int, clock: dict, bare: bool = False) -> dict:
    """Warm up, then time `steps` control steps, with Chipmunk's own steps within them
    ("pymunk"), and bare stepping between them if `bare`."""
    bare_step = sub.space.step
    native = _time_chipmunk(sub, clock)
    for _ in range(warm):
        sub.step(rng)
    clock.clear()
    if native is not None:
        native.stepping[:] = 0.0
    total = bare_total = 0.0
    for _ in range(steps):
        start = time.perf_counter()
        sub.step(rng)
        total += time.perf_counter() - start
        if bare:  # between the control steps, so that both see the same machine load
            start = time.perf_counter()
            for _ in range(sub.params.substeps):
                bare_step(sub.params.dt)
            bare_total += time.perf_counter() - start
    if native is not None:
        clock["pymunk"] += native.stepping[0]
    result = {k: 1e3 * v / steps for k, v in clock.items()}
    result.update(total=1e3 * total / steps, modules=int(sub.n_modules))
    if bare:
        result["bare"] = 1e3 * bare_total / steps
    return result


def world_case(name: str, sets: list[str]) -> dict:
    """ms per control step (total, pymunk) of a bundled world, with the world keys `sets`."""
    from physswarm.scenario import world as worlds
    warm, steps = WORLDS[name]
    sets, cell = _hash_cell(sets)
    sub, rng = _substrate(worlds.load(name, sets), hash_cell=cell)
    return _time_steps(sub, rng, warm, steps, defaultdict(float))


def cluster_case(n: int, sets: list[str]) -> dict:
    """ms per control step of a hex cluster of n, with the overhead split (in a second run
    with timers: the same seed, the same trajectory) and bare stepping (in a third: bare
    substeps between the control steps change the trajectory)."""
    from physswarm.core.metrics import compact_cells
    from physswarm.scenario import world as worlds
    sets, cell = _hash_cell(sets)
    world = worlds.load("aggregate", ["width=300", "height=300", "r=3", *sets])
    centre = np.array([150.0, 130.0 - 130.0 % (np.sqrt(3) / 2)])
    layout = (compact_cells(n) + centre, np.ones(n, bool))
    steps = CLUSTER_STEPS.get(n, max(2, 20000 // n))
    plain = _time_steps(*_substrate(world, layout, cell), 1, steps, defaultdict(float))
    sub, rng = _substrate(world, layout, cell)
    clock = defaultdict(float)
    for bucket, names in BUCKETS.items():
        for name in names:
            _timed(sub if bucket == "view" else sub.bonds, name, clock, bucket)
    for name in CONTROLLER_CALLS:
        _timed(sub.controller, name, clock, "controller")
    split = _time_steps(sub, rng, 1, steps, clock)
    parts = {k: split.get(k, 0.0) for k in ("view", "controller", "joints")}
    parts["other"] = plain["total"] - plain["pymunk"] - sum(parts.values())
    bare = _time_steps(*_substrate(world, layout, cell), 1, steps, defaultdict(float),
                       bare=True)["bare"]
    return {**plain, **parts, "bare": bare}


def _hash_cell(sets: list[str]) -> tuple[list[str], float | None]:
    """(the world keys of `sets`, the spatial hash's cell if one is asked for)."""
    cells = [float(s[len(SPATIAL_HASH):]) for s in sets if s.startswith(SPATIAL_HASH)]
    return [s for s in sets if not s.startswith(SPATIAL_HASH)], (cells[-1] if cells else None)


def measure(case: str, sets: list[str] = ()) -> dict:
    """One case, by its name (a world's name or a cluster size), with the world keys `sets`."""
    return cluster_case(int(case), list(sets)) if case.isdigit() else world_case(case, list(sets))


def _in(python: str, case: str, sets: list[str]) -> dict:
    """`case` measured in a fresh process of `python`, run from a scratch folder so that the
    checkout the interpreter has installed is the one imported."""
    with tempfile.TemporaryDirectory() as scratch:
        done = subprocess.run([python, "-c", CHILD, __file__, case, *sets], cwd=scratch,
                              capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"{python}, case {case}: {done.stderr.strip().splitlines()[-1]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


#: What a measuring process runs: this file's `measure` (imported by path, so that an older
#: checkout without this module is measured by the same code).
CHILD = ("import json, runpy, sys; "
         "m = runpy.run_path(sys.argv[1]); "
         "print(json.dumps(m['measure'](sys.argv[2], sys.argv[3:])))")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worlds", nargs="*", default=["light", "wall_gap5", "growth",
                                                        "reticulate"], choices=list(WORLDS))
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 1000, 3000, 10000])
    parser.add_argument("--repeats", type=int, default=3, help="fresh processes per case and "
                        "interpreter; the fastest is kept (default 3)")
    parser.add_argument("--against", metavar="PYTHON",
                        help="another interpreter (a venv of another checkout) to compare with")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a world key for every case (both interpreters), e.g. "
                             "solver_iterations=10; spatial_hash=CELL indexes the shapes in "
                             "Chipmunk's spatial hash instead of its tree")
    args = parser.parse_args()
    print(f"{'case':>10} {'modules':>7} {'total':>8} {'pymunk':>8} {'overhead':>8} {'view':>6} "
          f"{'ctrl':>6} {'joints':>6} {'other':>6} {'bare':>8}"
          + (f"  {'before':>8} {'ratio':>6}" if args.against else "") + "  (ms per control step)")
    for case in args.worlds + [str(n) for n in args.sizes]:
        new = old = None
        for _ in range(args.repeats):  # in turns, so that both see the same machine
            if args.against:
                old = _keep(old, _in(args.against, case, args.set))
            new = _keep(new, _in(sys.executable, case, args.set))
        print(_row(case, new, old), flush=True)


def _keep(best: dict | None, run: dict) -> dict:
    return run if best is None or run["total"] < best["total"] else best


def _row(case: str, new: dict, old: dict | None) -> str:
    overhead = 100 * (new["total"] - new["pymunk"]) / new["pymunk"]
    parts = " ".join(f"{new[k]:6.2f}" if k in new else f"{'':6}"
                     for k in ("view", "controller", "joints", "other"))
    bare = f"{new['bare']:8.2f}" if "bare" in new else f"{'':8}"
    row = (f"{case:>10} {new['modules']:7d} {new['total']:8.2f} {new['pymunk']:8.2f} "
           f"{overhead:7.0f}% {parts} {bare}")
    if old is not None:
        row += f"  {old['total']:8.2f} {old['total'] / new['total']:6.2f}"
    return row


if __name__ == "__main__":
    main()
