"""Benchmark of the physics substrate: milliseconds per control step, split by concern.

For clusters of N modules (hex disks, no light, r = 3 so that modules keep moving) it prints the
time per control step spent in Pymunk's own stepping, view building (contacts, faces, slots,
light), the controller, joint bookkeeping (latching, releasing, breaking) and the rest (thrust
control and batched state transfer), then bare Pymunk stepping of the same bodies, joints and
substeps, measured in the same process. Then the standard light case: wall time to the light
and control steps per second. Not a test: a script.

    python tests/benchmarks/bench_physics.py [--sizes 100 1000 3000 10000] [--light-seeds 1 2]
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np

from physswarm import world as worlds
from physswarm.metrics import compact_cells
from physswarm.controllers.turing import TuringController, TuringParams
from physswarm.physics import substrate as physics
from physswarm.run import run

CLOCK = defaultdict(float)


def _timed(owner, name, bucket):
    """Wrap owner.name so that its time is added to CLOCK[bucket]."""
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        t = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            CLOCK[bucket] += time.perf_counter() - t

    setattr(owner, name, wrapper)


def instrument(sub) -> None:
    _timed(sub.space, "step", "pymunk")
    _timed(sub, "_sense", "view")
    for name in ("potentials", "moves", "dormant_steps", "revives", "goes_dormant"):
        _timed(sub.controller, name, "controller")
    for name in ("add", "release", "break_overloaded"):
        _timed(sub.bonds, name, "joints")


_timed(physics, "sense_light", "view")  # the light is sensed through the substrate's import


def hex_disk(n: int, centre: np.ndarray) -> np.ndarray:
    """Centres of the n lattice cells nearest a cell centre."""
    return compact_cells(n) + centre


def cluster(n: int, steps: int) -> dict:
    world = worlds.load("aggregate", ["width=300", "height=300", "r=3"])
    positions = hex_disk(n, np.array([150.0, 130.0 - 130.0 % (np.sqrt(3) / 2)]))
    rng = np.random.default_rng(0)
    sub = physics.PhysicsSubstrate(world, TuringController(TuringParams.from_world(world.params)),
                                   rng, layout=(positions, np.ones(n, bool)))
    bare_step = sub.space.step  # Pymunk's own, before instrumenting
    instrument(sub)
    sub.step(rng)  # warm-up (first-call costs, lookup tables)
    CLOCK.clear()
    started = time.perf_counter()
    moves = 0
    for _ in range(steps):
        sub.step(rng)
        moves += sub.moved
    total = (time.perf_counter() - started) / steps
    split = {k: v / steps for k, v in CLOCK.items()}
    split["other"] = total - sum(split.values())
    # bare stepping: the same space (bodies, joints) for as many substeps, no control at all
    substeps = sub.params.substeps
    t = time.perf_counter()
    for _ in range(steps):
        for _ in range(substeps):
            bare_step(sub.params.dt)
    bare = (time.perf_counter() - t) / steps
    return dict(n=n, total=total, bare=bare, moves=moves / steps, **split)


def light_case(seeds) -> None:
    world = worlds.load("light")
    for seed in seeds:
        result = run(world, "physics", seed=seed, progress=False)
        s = result.summary
        print(f"light seed {seed}: light at {s['steps_to_light']} steps "
              f"in {result.wall_time:.1f} s, "
              f"{s['steps_run'] / result.wall_time:.0f} control steps/s, "
              f"{s['moves_per_step']:.1f} moves started per step, groups {s['groups_final']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 1000, 3000, 10000])
    parser.add_argument("--light-seeds", type=int, nargs="*", default=[1])
    args = parser.parse_args()
    steps_for = {100: 100, 1000: 20, 3000: 8, 10000: 3}
    print(f"{'N':>6} {'total':>8} {'pymunk':>8} {'view':>7} {'ctrl':>7} {'joints':>7} "
          f"{'other':>7} {'bare':>8} {'overhead':>9} {'moves':>6}  (ms per control step)")
    for n in args.sizes:
        r = cluster(n, steps_for.get(n, max(2, 20000 // n)))
        overhead = (r["total"] - r["pymunk"]) / r["bare"]
        print(f"{n:6d} {1e3 * r['total']:8.2f} {1e3 * r['pymunk']:8.2f} {1e3 * r['view']:7.2f} "
              f"{1e3 * r['controller']:7.2f} {1e3 * r['joints']:7.2f} {1e3 * r['other']:7.2f} "
              f"{1e3 * r['bare']:8.2f} {100 * overhead:8.0f}% {r['moves']:6.1f}", flush=True)
    light_case(args.light_seeds)


if __name__ == "__main__":
    main()
